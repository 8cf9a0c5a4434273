#include "modules/unit_module.h"

namespace td3sim::modules {

namespace {

tlm::tlm_response_status response(Status s) {
  switch (s) {
    case Status::ok:
      return tlm::TLM_OK_RESPONSE;
    case Status::command_error:
      return tlm::TLM_COMMAND_ERROR_RESPONSE;
    case Status::address_error:
      return tlm::TLM_ADDRESS_ERROR_RESPONSE;
  }
  return tlm::TLM_GENERIC_ERROR_RESPONSE;
}

}  // namespace

UnitModule::UnitModule(sc_core::sc_module_name name, UnitModel& model, const ClockDomain& clock,
                       Tracer* tracer, int trace_value)
    : sc_module(name), model_(model), clock_(clock), tracer_(tracer), trace_value_(trace_value) {
  socket.register_b_transport(this, &UnitModule::b_transport);
  socket.register_transport_dbg(this, &UnitModule::transport_dbg);
}

void UnitModule::b_transport(tlm::tlm_generic_payload& trans, sc_core::sc_time& delay) {
  OpExtension* op = nullptr;
  trans.get_extension(op);
  uint64_t cycles = 0;
  Status status;
  OccupancyExtension* occupancy = nullptr;
  if (op) {
    op->cycles = 0;
    status = model_.op(*op, cycles);
    op->cycles = cycles;
  } else {
    trans.get_extension(occupancy);
    Access a;
    a.command = trans.is_read()    ? Access::Command::read
                : trans.is_write() ? Access::Command::write
                                   : Access::Command::none;
    a.address = trans.get_address();
    a.data = trans.get_data_ptr();
    a.bytes = trans.get_data_length();
    if (occupancy) a.occupancy = *occupancy;
    status = model_.access(a, cycles);
  }
  trans.set_response_status(response(status));
  if (status != Status::ok) return;
  delay += clock_.time(cycles);
  if (occupancy && occupancy->any() && tracer_ && trace_value_ >= 0) {
    tracer_->value(trace_value_, sc_core::sc_time_stamp() + delay, model_.level());
  }
}

unsigned int UnitModule::transport_dbg(tlm::tlm_generic_payload& trans) {
  size_t done = 0;
  const Status s = model_.debug(trans.is_write(), trans.get_address(), trans.get_data_ptr(),
                                trans.get_data_length(), done);
  trans.set_response_status(response(s));
  return static_cast<unsigned int>(done);
}

}  // namespace td3sim::modules
