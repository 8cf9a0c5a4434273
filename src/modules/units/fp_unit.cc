#include "modules/units/fp_unit.h"

#include <algorithm>
#include <stdexcept>

#include "modules/ceil_div.h"

namespace td3sim::modules {

FpUnit::FpUnit(const std::string& name, const FpUnitConfig& config, const UnitContext&)
    : UnitModel(name), config_(config) {
  if (config.multipliers < 1 || config.adders < 1 || config.special_units < 1 || config.lanes < 1 ||
      config.latency < 0) {
    throw std::invalid_argument(name +
                                ": multipliers, adders, special_units, lanes >= 1, latency >= 0");
  }
}

uint64_t FpUnit::cycles(const td3::FpOp& op) const {
  if (op.elements <= 0) return 0;
  const int64_t per_element =
      std::max({ceil_div(op.multiplies, config_.multipliers), ceil_div(op.adds, config_.adders),
                ceil_div(op.specials, config_.special_units), int64_t{1}});
  return static_cast<uint64_t>(config_.latency +
                               ceil_div(op.elements, config_.lanes) * per_element);
}

Status FpUnit::op(OpRequest& r, uint64_t& cycles) {
  const td3::FpOp& f = r.fp;
  cycles = this->cycles(f);
  stats_.busy(cycles);
  stats_.count(Counter::fp32_multiplies, static_cast<uint64_t>(f.elements * f.multiplies));
  stats_.count(Counter::fp32_adds, static_cast<uint64_t>(f.elements * f.adds));
  stats_.count(Counter::fp32_specials, static_cast<uint64_t>(f.elements * f.specials));
  return Status::ok;
}

}  // namespace td3sim::modules
