#pragma once
// The SystemC shell of a unit: an sc_module with one target socket of the unit protocol
// (unit_protocol.h) around the unit's behaviour, a UnitModel (unit_model.h, plain C++). Its
// b_transport decodes the payload into the model's request (an OpExtension: an op; otherwise a
// read, write or occupancy-only access with its OccupancyExtension), answers the model's status
// as the response, and adds the model's cycles to the delay at the accelerator's clock; its debug
// transport is the model's. The top builds one per entry of the unit table (units.h) and binds
// them in a loop; a tracer, when given, gets the model's level as value `trace_value` after every
// access that changes occupancy.

#include <tlm_utils/simple_target_socket.h>
#include <systemc>

#include "modules/kernel_clock.h"
#include "modules/tracer.h"
#include "modules/unit_model.h"
#include "modules/unit_protocol.h"

namespace td3sim::modules {

class UnitModule : public sc_core::sc_module {
 public:
  UnitTargetSocket<UnitModule> socket{"socket"};

  UnitModule(sc_core::sc_module_name name, UnitModel& model, const ClockDomain& clock,
             Tracer* tracer = nullptr, int trace_value = -1);
  UnitModel& model() { return model_; }
  const UnitModel& model() const { return model_; }

 private:
  void b_transport(tlm::tlm_generic_payload& trans, sc_core::sc_time& delay);
  unsigned int transport_dbg(tlm::tlm_generic_payload& trans);

  UnitModel& model_;
  KernelClock clock_;
  Tracer* tracer_;
  int trace_value_;
};

}  // namespace td3sim::modules
