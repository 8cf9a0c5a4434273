#pragma once
// The PCIe link's parameters (configs/hw/*.yaml, key pcie) and its payload bandwidth; plain C++,
// so the config layer needs no SystemC. The link's model is pcie_link.h.

namespace td3sim::env {

struct PcieConfig {
  int generation = 3;        // 1..5 (the U50: Gen3 ×16)
  int lanes = 16;            // 1, 2, 4, 8 or 16
  double efficiency = 0.85;  // payload share of the line rate after TLP/DLLP overheads
  double latency_ns = 1000;  // L0: per-transfer cost (DMA descriptor, doorbell, completion)
};

// Payload bytes per second of the link.
double pcie_bandwidth(const PcieConfig& config);

}  // namespace td3sim::env
