#pragma once
// A clock domain. Cycles (uint64) are the truth; sc_time appears only at module boundaries. The
// kernel's resolution is 1 ps, so the 160 MHz period is exactly 6250 ps; a frequency whose period
// is not a whole number of picoseconds (300 MHz) gets the nearest one for sc_time, while every
// reported duration is computed from the cycle counts and the exact frequency.

#include <cmath>
#include <cstdint>
#include <systemc>

namespace td3sim::modules {

class ClockDomain {
 public:
  explicit ClockDomain(double mhz = 160.0)
      : mhz_(mhz), period_ps_(static_cast<uint64_t>(std::llround(1e6 / mhz))) {}

  double mhz() const { return mhz_; }
  uint64_t period_ps() const { return period_ps_; }
  sc_core::sc_time period() const { return time(1); }
  sc_core::sc_time time(uint64_t cycles) const {
    return sc_core::sc_time::from_value(cycles * period_ps_);
  }
  // Whole cycles in t (t is a multiple of the period when it was made by time()).
  uint64_t cycles(const sc_core::sc_time& t) const { return t.value() / period_ps_; }
  // The conversions between cycles and seconds (and the host's picoseconds), all here.
  double seconds(uint64_t cycles) const { return static_cast<double>(cycles) / (mhz_ * 1e6); }
  double seconds(double cycles) const { return cycles / (mhz_ * 1e6); }
  double cycles_in(double seconds) const { return seconds * mhz_ * 1e6; }
  double cycles_in_ps(uint64_t ps) const { return static_cast<double>(ps) * mhz_ / 1e6; }
  double hz() const { return mhz_ * 1e6; }

 private:
  double mhz_;
  uint64_t period_ps_;
};

// Throws unless the kernel's time resolution is SystemC's default, 1 ps.
void check_picosecond_resolution();

}  // namespace td3sim::modules
