#pragma once
// The accelerator's clock in the SystemC kernel's time: cycles to sc_time and back, at the
// period of its ClockDomain (clock.h).

#include <cstdint>
#include <systemc>

#include "modules/clock.h"

namespace td3sim::modules {

class KernelClock : public ClockDomain {
 public:
  // Implicit: any clock domain can be given where a kernel clock is wanted.
  KernelClock(const ClockDomain& clock) : ClockDomain(clock) {}  // NOLINT(runtime/explicit)
  sc_core::sc_time period() const { return time(1); }
  sc_core::sc_time time(uint64_t cycles) const { return sc_core::sc_time::from_value(ps(cycles)); }
  // Whole cycles in t (t is a multiple of the period when it was made by time()).
  uint64_t cycles(const sc_core::sc_time& t) const { return t.value() / period_ps(); }
};

// Throws unless the kernel's time resolution is SystemC's default, 1 ps.
void check_picosecond_resolution();

}  // namespace td3sim::modules
