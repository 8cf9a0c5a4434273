#pragma once
// The base of every unit the controller drives: an sc_module with one target socket of the unit
// protocol (unit_protocol.h), the accelerator's clock, and its counters, resources and energy
// (Accounted, unit.h). A unit implements transport() (its b_transport: time the descriptor, count
// its actions, add its cycles to the delay) and, if it holds data the host may read, its debug
// transport. The top builds the units from the one table in units.h and binds them in a loop.

#include <tlm_utils/simple_target_socket.h>
#include <systemc>

#include "modules/clock.h"
#include "modules/unit.h"
#include "modules/unit_protocol.h"

namespace td3sim::modules {

class UnitModule : public sc_core::sc_module, public Accounted {
 public:
  UnitTargetSocket<UnitModule> socket{"socket"};

  UnitStats& stats() override { return stats_; }
  const UnitStats& stats() const override { return stats_; }

 protected:
  UnitModule(sc_core::sc_module_name name, const ClockDomain& clock)
      : sc_module(name), clock_(clock) {
    socket.register_b_transport(this, &UnitModule::transport);
    socket.register_transport_dbg(this, &UnitModule::debug_transport);
  }
  virtual void transport(tlm::tlm_generic_payload& trans, sc_core::sc_time& delay) = 0;
  // Zero-time access to what the unit holds; none by default (an address error).
  virtual unsigned int debug_transport(tlm::tlm_generic_payload& trans) {
    trans.set_response_status(tlm::TLM_ADDRESS_ERROR_RESPONSE);
    return 0;
  }

  ClockDomain clock_;
  UnitStats stats_;
};

}  // namespace td3sim::modules
