#include "modules/units/fp_bfp_converter.h"

#include <stdexcept>

namespace td3sim::modules {

FpBfpConverter::FpBfpConverter(const std::string& name, const ConverterConfig& config,
                               const UnitContext&)
    : UnitModel(name), config_(config) {
  if (config.elements_per_cycle < 1 || config.latency < 0) {
    throw std::invalid_argument("fp_bfp_converter: elements_per_cycle >= 1, latency >= 0");
  }
}

uint64_t FpBfpConverter::cycles(int64_t elements) const {
  if (elements <= 0) return 0;
  return static_cast<uint64_t>(config_.latency + (elements + config_.elements_per_cycle - 1) /
                                                     config_.elements_per_cycle);
}

Status FpBfpConverter::op(OpRequest& r, uint64_t& cycles) {
  cycles = this->cycles(r.elements);
  stats_.busy(cycles);
  stats_.count(Counter::conversions, static_cast<uint64_t>(r.elements));
  return Status::ok;
}

}  // namespace td3sim::modules
