#pragma once
// lfsr_noise: the random-number unit (td3/random_source.h: the 16-bit LFSR, x^16 + x^14 + x^13
// + x^11 + 1). Contract: an OpExtension of kind noise asks for `uniforms` reals, `indices`
// integers and `normals` Gaussians; with `words_per_cycle` LFSR words per cycle it takes
// ceil((uniforms + indices · words_per_index + normals · words_per_normal) / words_per_cycle)
// cycles.
// The numbers themselves come from the agent's RandomSource, so the two models draw the same.

#include <string>

#include "modules/costs.h"
#include "modules/params.h"
#include "modules/unit.h"
#include "modules/unit_model.h"

namespace td3sim::modules {

class LfsrNoise : public UnitModel {
 public:
  LfsrNoise(const std::string& name, const NoiseConfig& config, const UnitContext& = {});
  uint64_t cycles(const td3::NoiseOp& op) const;
  // LFSR words for these counts of actions (the power model's): uniforms, indices, normals.
  uint64_t words(uint64_t uniforms, uint64_t indices, uint64_t normals) const {
    return uniforms + indices * config_.words_per_index + normals * config_.words_per_normal;
  }
  Resources resources(const Costing& k) const override {
    return Resources{k.resources.noise_ff_per_word, k.resources.noise_lut_per_word, 0, 0} *
           config_.words_per_cycle;
  }
  double energy_pj(const Counts& n, const Costing& k) const override {
    return words(of(n, Counter::uniforms), of(n, Counter::indices), of(n, Counter::normals)) *
           k.energy.lfsr_word_pj;
  }
  Status op(OpRequest& r, uint64_t& cycles) override;  // kind noise

 private:
  NoiseConfig config_;
};

}  // namespace td3sim::modules
