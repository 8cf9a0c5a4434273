#include "env_bridge/pcie_bridge.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace td3sim::env {

PcieBridge::PcieBridge(sc_core::sc_module_name name, PcieLink& link, modules::Tracer* tracer,
                       int trace_unit, int trace_bytes)
    : sc_module(name),
      link_(link),
      tracer_(tracer),
      trace_unit_(trace_unit),
      trace_bytes_(trace_bytes) {}

void PcieBridge::cross(size_t bytes, sc_core::sc_time& delay) {
  const uint64_t ps = link_.transfer(static_cast<int64_t>(bytes));
  const sc_core::sc_time start = sc_core::sc_time_stamp() + delay;
  delay += sc_core::sc_time::from_value(ps);
  if (tracer_) {
    tracer_->busy(trace_unit_, start, start + sc_core::sc_time::from_value(ps));
    tracer_->value(trace_bytes_, start, bytes);
    tracer_->value(trace_bytes_, start + sc_core::sc_time::from_value(ps), 0);
  }
}

void PcieBridge::transport(tlm::tlm_command command, uint64_t address, void* data, size_t bytes,
                           sc_core::sc_time& delay) {
  payload_.set_command(command);
  payload_.set_address(address);
  payload_.set_data_ptr(static_cast<unsigned char*>(data));
  payload_.set_data_length(static_cast<unsigned int>(bytes));
  payload_.set_streaming_width(static_cast<unsigned int>(bytes));
  payload_.set_byte_enable_ptr(nullptr);
  payload_.set_dmi_allowed(false);
  payload_.set_response_status(tlm::TLM_INCOMPLETE_RESPONSE);
  socket->b_transport(payload_, delay);
  if (payload_.is_response_error()) {
    throw std::runtime_error("pcie: " + payload_.get_response_string() + " at address " +
                             std::to_string(address));
  }
}

void PcieBridge::write(uint64_t address, const void* data, size_t bytes, sc_core::sc_time& delay) {
  cross(bytes, delay);
  transport(tlm::TLM_WRITE_COMMAND, address, const_cast<void*>(data), bytes, delay);
}

void PcieBridge::read(uint64_t address, void* data, size_t bytes, sc_core::sc_time& delay) {
  transport(tlm::TLM_READ_COMMAND, address, data, bytes, delay);
  cross(bytes, delay);
}

}  // namespace td3sim::env
