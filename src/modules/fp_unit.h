#pragma once
// fp_unit: a pipelined single-precision unit; two instances, `loss_unit` (the paper: one
// multiplier and one adder) and `wuu`, the weight-update unit (two multipliers and an adder,
// plus a divide/square-root unit for RMSprop). Contract: an OpExtension of kind fp asks for
// `elements` values of `multiplies`, `adds` and `specials` operations each; with `lanes` copies
// of the unit working on different elements, it takes
//   latency + ceil(elements / lanes) · max(ceil(mul / multipliers), ceil(add / adders),
//                                          ceil(special / special_units))
// cycles (one element per lane per that many cycles, the pipeline filled once). The unit runs
// the op's code (the loss or the optimizer of td3/), so its results are the golden agent's.

#include <tlm_utils/simple_target_socket.h>
#include <systemc>

#include "modules/clock.h"
#include "modules/costs.h"
#include "modules/unit.h"
#include "modules/unit_protocol.h"

namespace td3sim::modules {

struct FpUnitConfig {
  int multipliers = 1;    // fp32 multipliers per lane
  int adders = 1;         // fp32 adders per lane
  int special_units = 1;  // fp32 divide/square-root units per lane
  int lanes = 1;          // copies of the above, each on its own elements
  int latency = 12;       // pipeline depth in cycles
};

class FpUnit : public sc_core::sc_module {
 public:
  UnitTargetSocket<FpUnit> socket{"socket"};

  FpUnit(sc_core::sc_module_name name, const FpUnitConfig& config, const ClockDomain& clock);
  uint64_t cycles(const td3::FpOp& op) const;
  Resources resources(const ResourceCosts& c) const {  // lanes × its fp32 operators
    Resources lane = c.fp32_multiplier * config_.multipliers;
    lane += c.fp32_adder * config_.adders;
    lane += c.fp32_special * config_.special_units;
    return lane * config_.lanes;
  }
  UnitStats& stats() { return stats_; }
  const UnitStats& stats() const { return stats_; }
  const FpUnitConfig& config() const { return config_; }

 private:
  void b_transport(tlm::tlm_generic_payload& trans, sc_core::sc_time& delay);

  FpUnitConfig config_;
  ClockDomain clock_;
  UnitStats stats_;
};

}  // namespace td3sim::modules
