#pragma once
// pcie_bridge: the host's end of the PCIe link to the accelerator, a TLM-2.0 initiator. Each
// transfer is charged to the link's model (pcie_link.h: latency + bytes / bandwidth, counted
// there). A write crosses the link before the accelerator acts on it; a read's data cross after
// the accelerator produced them. Link time is in picoseconds (the host's domain); the
// accelerator's own cycles come back in the transaction's delay.

#include <tlm_utils/simple_initiator_socket.h>
#include <cstdint>
#include <systemc>

#include "env_bridge/pcie_link.h"
#include "modules/tracer.h"

namespace td3sim::env {

class PcieBridge : public sc_core::sc_module {
 public:
  tlm_utils::simple_initiator_socket<PcieBridge> socket{"socket"};

  PcieBridge(sc_core::sc_module_name name, PcieLink& link, modules::Tracer* tracer = nullptr,
             int trace_unit = 0, int trace_bytes = 0);

  // Blocking transfers; `delay` is the caller's local time offset, advanced by the link and by
  // the accelerator. Throws std::runtime_error on an error response.
  void write(uint64_t address, const void* data, size_t bytes, sc_core::sc_time& delay);
  void read(uint64_t address, void* data, size_t bytes, sc_core::sc_time& delay);

  PcieLink& link() { return link_; }

 private:
  void cross(size_t bytes, sc_core::sc_time& delay);
  void transport(tlm::tlm_command command, uint64_t address, void* data, size_t bytes,
                 sc_core::sc_time& delay);

  PcieLink& link_;
  modules::Tracer* tracer_;
  int trace_unit_, trace_bytes_;
  tlm::tlm_generic_payload payload_;
};

}  // namespace td3sim::env
