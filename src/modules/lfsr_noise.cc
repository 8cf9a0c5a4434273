#include "modules/lfsr_noise.h"

#include <stdexcept>

namespace td3sim::modules {

LfsrNoise::LfsrNoise(sc_core::sc_module_name name, const NoiseConfig& config,
                     const ClockDomain& clock)
    : UnitModule(name, clock), config_(config) {
  if (config.words_per_cycle < 1 || config.words_per_index < 1 || config.words_per_normal < 1) {
    throw std::invalid_argument("lfsr_noise: words_per_cycle, _index and _normal must be >= 1");
  }
}

uint64_t LfsrNoise::cycles(const td3::NoiseOp& op) const {
  const int64_t words =
      op.uniforms + op.indices * config_.words_per_index + op.normals * config_.words_per_normal;
  return static_cast<uint64_t>((words + config_.words_per_cycle - 1) / config_.words_per_cycle);
}

void LfsrNoise::transport(tlm::tlm_generic_payload& trans, sc_core::sc_time& delay) {
  OpExtension* op = op_of(trans);
  if (!op) return;
  op->cycles = cycles(op->noise);
  stats_.busy(op->cycles);
  stats_.count(Counter::uniforms, static_cast<uint64_t>(op->noise.uniforms));
  stats_.count(Counter::indices, static_cast<uint64_t>(op->noise.indices));
  stats_.count(Counter::normals, static_cast<uint64_t>(op->noise.normals));
  delay += clock_.time(op->cycles);
  trans.set_response_status(tlm::TLM_OK_RESPONSE);
}

}  // namespace td3sim::modules
