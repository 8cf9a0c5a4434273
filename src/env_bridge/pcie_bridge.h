#pragma once
// pcie_bridge: the host's end of the PCIe link to the accelerator, a TLM-2.0 initiator. Each
// transfer of n bytes costs latency_ns + n / bandwidth on the link, bandwidth = lanes · the
// generation's line rate · its encoding (8b/10b up to Gen2, 128b/130b from Gen3) · efficiency.
// A write crosses the link before the accelerator acts on it; a read's data cross after the
// accelerator produced them. Link time is counted in picoseconds (the host's domain); the
// accelerator's own cycles come back in the transaction's delay.

#include <tlm_utils/simple_initiator_socket.h>
#include <cstdint>
#include <systemc>

#include "env_bridge/pcie_config.h"
#include "modules/tracer.h"
#include "modules/unit.h"

namespace td3sim::env {

class PcieBridge : public sc_core::sc_module, public modules::Accounted {
 public:
  tlm_utils::simple_initiator_socket<PcieBridge> socket{"socket"};

  PcieBridge(sc_core::sc_module_name name, const PcieConfig& config,
             modules::Tracer* tracer = nullptr, int trace_unit = 0, int trace_bytes = 0);

  uint64_t transfer_ps(int64_t bytes) const;
  // Blocking transfers; `delay` is the caller's local time offset, advanced by the link and by
  // the accelerator. Throws std::runtime_error on an error response.
  void write(uint64_t address, const void* data, size_t bytes, sc_core::sc_time& delay);
  void read(uint64_t address, void* data, size_t bytes, sc_core::sc_time& delay);

  uint64_t link_ps() const { return link_ps_; }  // total time on the link
  void restore_link_ps(uint64_t ps) { link_ps_ = ps; }
  modules::Resources resources(const modules::Costing&) const override { return {}; }  // shell
  double energy_pj(const modules::Counts& n, const modules::Costing& k) const override {
    return modules::of(n, modules::Counter::bytes) * k.energy.pcie_pj_per_byte;
  }
  modules::UnitStats& stats() override { return stats_; }
  const modules::UnitStats& stats() const override { return stats_; }

 private:
  void cross(size_t bytes, sc_core::sc_time& delay);
  void transport(tlm::tlm_command command, uint64_t address, void* data, size_t bytes,
                 sc_core::sc_time& delay);

  PcieConfig config_;
  double bandwidth_;
  modules::Tracer* tracer_;
  int trace_unit_, trace_bytes_;
  tlm::tlm_generic_payload payload_;
  uint64_t link_ps_ = 0;
  modules::UnitStats stats_;
};

}  // namespace td3sim::env
