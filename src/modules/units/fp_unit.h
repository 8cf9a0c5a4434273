#pragma once
// fp_unit: a pipelined single-precision unit; two instances, `loss_unit` (the paper: one
// multiplier and one adder) and `wuu`, the weight-update unit (two multipliers and an adder,
// plus a divide/square-root unit for RMSprop). Contract: an OpExtension of kind fp asks for
// `elements` values of `multiplies`, `adds` and `specials` operations each; with `lanes` copies
// of the unit working on different elements, it takes
//   latency + ceil(elements / lanes) · max(ceil(mul / multipliers), ceil(add / adders),
//                                          ceil(special / special_units))
// cycles (one element per lane per that many cycles, the pipeline filled once). The op is a
// descriptor: the loss or the optimizer step was computed by the golden agent.

#include <string>

#include "modules/costs.h"
#include "modules/params.h"
#include "modules/unit.h"
#include "modules/unit_model.h"

namespace td3sim::modules {

class FpUnit : public UnitModel {
 public:
  FpUnit(const std::string& name, const FpUnitConfig& config, const UnitContext& = {});
  uint64_t cycles(const td3::FpOp& op) const;
  Resources resources(const Costing& k) const override {  // lanes × its fp32 operators
    const ResourceCosts& c = k.resources;
    Resources lane = c.fp32_multiplier * config_.multipliers;
    lane += c.fp32_adder * config_.adders;
    lane += c.fp32_special * config_.special_units;
    return lane * config_.lanes;
  }
  double energy_pj(const Counts& n, const Costing& k) const override {
    return of(n, Counter::fp32_multiplies) * k.energy.fp32_multiply_pj +
           of(n, Counter::fp32_adds) * k.energy.fp32_add_pj +
           of(n, Counter::fp32_specials) * k.energy.fp32_special_pj;
  }
  const FpUnitConfig& config() const { return config_; }
  Status op(OpRequest& r, uint64_t& cycles) override;  // kind fp

 private:
  FpUnitConfig config_;
};

}  // namespace td3sim::modules
