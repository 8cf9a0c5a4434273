#pragma once
// pcie_link: the PCIe link's behaviour, in plain C++ (no SystemC): each transfer of n bytes costs
// latency_ns + n / bandwidth on the link, bandwidth = lanes · the generation's line rate · its
// encoding (8b/10b up to Gen2, 128b/130b from Gen3) · efficiency. It counts its time (in
// picoseconds: the host's domain), bytes and transfers, and is accounted as the `pcie_bridge`
// (no resources of its own: the XDMA core is in the shell). The SystemC bridge (pcie_bridge.h)
// and the plain engine (accelerator/engine.h) both charge their transfers to it.

#include <cstdint>
#include <string>

#include "env_bridge/pcie_config.h"
#include "modules/unit.h"

namespace td3sim::env {

class PcieLink : public modules::Accounted {
 public:
  explicit PcieLink(const PcieConfig& config);
  uint64_t transfer_ps(int64_t bytes) const;
  // One transfer of `bytes`: counted; returns its picoseconds.
  uint64_t transfer(int64_t bytes);
  uint64_t link_ps() const { return link_ps_; }  // total time on the link
  void restore_link_ps(uint64_t ps) { link_ps_ = ps; }

  modules::Resources resources(const modules::Costing&) const override { return {}; }  // shell
  double energy_pj(const modules::Counts& n, const modules::Costing& k) const override {
    return modules::of(n, modules::Counter::bytes) * k.energy.pcie_pj_per_byte;
  }
  modules::UnitStats& stats() override { return stats_; }
  const modules::UnitStats& stats() const override { return stats_; }

 private:
  PcieConfig config_;
  double bandwidth_;
  uint64_t link_ps_ = 0;
  modules::UnitStats stats_;
};

}  // namespace td3sim::env
