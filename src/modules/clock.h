#pragma once
// A clock domain. Cycles (uint64) are the truth; time in picoseconds (the SystemC kernel's
// resolution, kernel_clock.h) appears only at module boundaries, so the 160 MHz period is exactly
// 6250 ps; a frequency whose period is not a whole number of picoseconds (300 MHz) gets the
// nearest one for that time, while every reported duration is computed from the cycle counts and
// the exact frequency. Plain C++: the plain engine (accelerator/engine.h) keeps time with it too.

#include <cmath>
#include <cstdint>

namespace td3sim::modules {

class ClockDomain {
 public:
  explicit ClockDomain(double mhz = 160.0)
      : mhz_(mhz), period_ps_(static_cast<uint64_t>(std::llround(1e6 / mhz))) {}

  double mhz() const { return mhz_; }
  uint64_t period_ps() const { return period_ps_; }
  uint64_t ps(uint64_t cycles) const { return cycles * period_ps_; }  // at the period above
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

}  // namespace td3sim::modules
