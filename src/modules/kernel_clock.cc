#include "modules/kernel_clock.h"

#include <stdexcept>

namespace td3sim::modules {

void check_picosecond_resolution() {
  if (std::abs(sc_core::sc_get_time_resolution().to_seconds() - 1e-12) > 1e-18) {
    throw std::logic_error("td3sim needs SystemC's default time resolution of 1 ps");
  }
}

}  // namespace td3sim::modules
