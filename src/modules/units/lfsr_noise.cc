#include "modules/units/lfsr_noise.h"

#include <stdexcept>

namespace td3sim::modules {

LfsrNoise::LfsrNoise(const std::string& name, const NoiseConfig& config, const UnitContext&)
    : UnitModel(name), config_(config) {
  if (config.words_per_cycle < 1 || config.words_per_index < 1 || config.words_per_normal < 1) {
    throw std::invalid_argument("lfsr_noise: words_per_cycle, _index and _normal must be >= 1");
  }
}

uint64_t LfsrNoise::cycles(const td3::NoiseOp& op) const {
  const int64_t words =
      op.uniforms + op.indices * config_.words_per_index + op.normals * config_.words_per_normal;
  return static_cast<uint64_t>((words + config_.words_per_cycle - 1) / config_.words_per_cycle);
}

Status LfsrNoise::op(OpRequest& r, uint64_t& cycles) {
  cycles = this->cycles(r.noise);
  stats_.busy(cycles);
  stats_.count(Counter::uniforms, static_cast<uint64_t>(r.noise.uniforms));
  stats_.count(Counter::indices, static_cast<uint64_t>(r.noise.indices));
  stats_.count(Counter::normals, static_cast<uint64_t>(r.noise.normals));
  return Status::ok;
}

}  // namespace td3sim::modules
