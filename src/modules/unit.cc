#include "modules/unit.h"

#include <stdexcept>

namespace td3sim::modules {

const char* counter_name(Counter c) {
  static const char* const names[kCounterCount] = {
      "macs_fp32",   "macs_bfp",        "gemms",     "bytes_read",    "bytes_written",
      "conversions", "fp32_multiplies", "fp32_adds", "fp32_specials", "uniforms",
      "indices",     "normals",         "bytes",     "transfers"};
  return names[static_cast<int>(c)];
}

std::map<std::string, uint64_t> UnitStats::actions() const {
  std::map<std::string, uint64_t> out;
  for (int c = 0; c < kCounterCount; ++c) {
    if (counted_[c]) out[counter_name(static_cast<Counter>(c))] = counts_[c];
  }
  return out;
}

Counter counter_named(const std::string& name) {
  for (int c = 0; c < kCounterCount; ++c) {
    if (name == counter_name(static_cast<Counter>(c))) return static_cast<Counter>(c);
  }
  throw std::invalid_argument("unknown unit counter '" + name + "'");
}

void UnitStats::restore(uint64_t busy_cycles, const std::map<std::string, uint64_t>& actions) {
  busy_cycles_ = busy_cycles;
  counts_ = {};
  counted_ = {};
  for (const auto& [name, n] : actions) {
    const auto c = static_cast<size_t>(counter_named(name));
    counts_[c] = n;
    counted_[c] = true;
  }
}

}  // namespace td3sim::modules
