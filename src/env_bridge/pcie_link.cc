#include "env_bridge/pcie_link.h"

#include <cmath>
#include <stdexcept>

namespace td3sim::env {

double pcie_bandwidth(const PcieConfig& c) {
  static const double gigatransfers[] = {2.5, 5.0, 8.0, 16.0, 32.0};
  if (c.generation < 1 || c.generation > 5) {
    throw std::invalid_argument("pcie.generation must be 1..5");
  }
  const double encoding = c.generation <= 2 ? 8.0 / 10.0 : 128.0 / 130.0;
  return gigatransfers[c.generation - 1] * 1e9 * encoding / 8.0 * c.lanes * c.efficiency;
}

PcieLink::PcieLink(const PcieConfig& config)
    : config_(config), bandwidth_(pcie_bandwidth(config)) {}

uint64_t PcieLink::transfer_ps(int64_t bytes) const {
  return static_cast<uint64_t>(
      std::llround(config_.latency_ns * 1e3 + static_cast<double>(bytes) * 1e12 / bandwidth_));
}

uint64_t PcieLink::transfer(int64_t bytes) {
  const uint64_t ps = transfer_ps(bytes);
  link_ps_ += ps;
  stats_.busy(ps);
  stats_.count(modules::Counter::bytes, static_cast<uint64_t>(bytes));
  stats_.count(modules::Counter::transfers, 1);
  return ps;
}

}  // namespace td3sim::env
