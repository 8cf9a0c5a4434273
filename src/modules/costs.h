#pragma once
// The cost tables of the resource and power models (configs/hw/costs/*.yaml; every value's
// source or status in docs/costs.md). Each module reports its own FPGA resources from its
// parameters and these per-operator costs; power is static plus, per module, energy per action
// times the actions it counted, over the simulated time.

#include <cstdint>
#include <limits>
#include <string>

namespace td3sim::modules {

// FPGA resources of one module or of the whole design.
struct Resources {
  double ff = 0, lut = 0, bram36 = 0, dsp = 0, uram = 0;  // uram: URAM288 blocks
  Resources& operator+=(const Resources& o) {
    ff += o.ff, lut += o.lut, bram36 += o.bram36, dsp += o.dsp, uram += o.uram;
    return *this;
  }
  Resources operator*(double k) const { return {ff * k, lut * k, bram36 * k, dsp * k, uram * k}; }
};

// The tables hold no numbers here: configs/hw/costs/resources.yaml, energy.yaml and hw.device
// give every value (the config loader refuses a table with a key missing), so there is one cost
// table. kFromTable marks a value the table has not given yet.
inline constexpr double kFromTable = std::numeric_limits<double>::quiet_NaN();

// What one instance of an operator or unit costs.
struct ResourceCosts {
  int dsp_a_bits = 0;  // DSP48E2 multiplier operand widths (signed A × B)
  int dsp_b_bits = 0;
  Resources fp32_multiplier;           // single-precision multiply
  Resources fp32_adder;                // single-precision add
  Resources fp32_special;              // divide or square root
  double pe_ff_per_bit = kFromTable;   // FFs per bit of a register in fabric (PE, accumulator)
  double pe_ff_base = kFromTable;      // a PE's control FFs (valid, enable)
  double pe_lut_per_bit = kFromTable;  // LUTs per bit of an integer adder in fabric (carry chain)
  double pe_lut_base = kFromTable;     // a PE's control LUTs
  double fp32_pe_ff = kFromTable;      // an fp32 PE's registers besides its operators
  double fabric_multiplier_lut_per_bit2 = kFromTable;  // a LUT multiplier: LUTs per bit-product
  double fabric_multiplier_ff_per_bit2 = kFromTable;   // and its pipeline FFs per bit-product
  double converter_ff_per_lane = kFromTable;   // fp32 → BFP per element per cycle: exponent
  double converter_lut_per_lane = kFromTable;  // compare, barrel shift, rounding
  double noise_ff_per_word = kFromTable;       // one 16-bit LFSR and its output register
  double noise_lut_per_word = kFromTable;
  double controller_ff = kFromTable;  // the schedule's state machine and address generators
  double controller_lut = kFromTable;
  Resources shell;  // platform: PCIe/XDMA, HBM controllers, clocking
};

// What a device holds: at least one of each resource but URAM288 (which it may lack).
struct DeviceCapacity : Resources {};

// The FPGA the design must fit (hw.device).
struct DeviceConfig {
  std::string name;
  DeviceCapacity capacity;  // FF, LUT, BRAM36, DSP, URAM288
};

// Energy per action, in picojoules, and the static power.
struct EnergyCosts {
  double static_w = kFromTable;             // the card's static and clock-tree power
  double fp32_mac_pj = kFromTable;          // one fp32 multiply-accumulate in a PE
  double bfp_mac_pj_per_bit2 = kFromTable;  // a BFP MAC: per (mantissa bits + 1)² of its multiplier
  double bfp_mac_pj_base = kFromTable;      // and per MAC (accumulate, registers)
  double fp32_multiply_pj = kFromTable;     // the loss unit's and the WUU's operators
  double fp32_add_pj = kFromTable;
  double fp32_special_pj = kFromTable;
  double conversion_pj = kFromTable;  // one value fp32 → BFP
  double bram_read_pj_per_byte = kFromTable;
  double bram_write_pj_per_byte = kFromTable;
  double hbm_pj_per_byte = kFromTable;   // HBM2 read or write, controller included
  double pcie_pj_per_byte = kFromTable;  // the link's share, both ends
  double lfsr_word_pj = kFromTable;
};

}  // namespace td3sim::modules
