#pragma once
// The cost tables of the resource and power models (configs/hw/costs/*.yaml; every value's
// source or status in docs/costs.md). Each module reports its own FPGA resources from its
// parameters and these per-operator costs; power is static plus, per module, energy per action
// times the actions it counted, over the simulated time.

#include <cstdint>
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

// What one instance of an operator or unit costs.
struct ResourceCosts {
  int dsp_a_bits = 27;  // DSP48E2 multiplier: signed 27 × 18
  int dsp_b_bits = 18;
  Resources fp32_multiplier{200, 100, 0, 3};  // single-precision multiply, full DSP use
  Resources fp32_adder{350, 250, 0, 2};       // single-precision add, full DSP use
  Resources fp32_special{800, 900, 0, 0};     // divide or square root, LUT-based
  double pe_ff_per_bit = 3;   // a BFP PE's FFs per mantissa bit (weight, input, pipeline)
  double pe_ff_base = 50;     // and per PE (partial sum beyond the DSP, control)
  double pe_lut_per_bit = 6;  // a BFP PE's LUTs per mantissa bit (operand muxing, sign)
  double pe_lut_base = 30;    // and per PE
  double fp32_pe_ff = 96;     // an fp32 PE's registers besides its operators
  double fabric_multiplier_lut_per_bit2 = 1.0;  // a multiplier in LUTs: LUTs per bit-product
  double fabric_multiplier_ff_per_bit2 = 0.5;   // and its pipeline FFs per bit-product
  double converter_ff_per_lane = 70;    // fp32 → BFP per element per cycle: exponent compare,
  double converter_lut_per_lane = 120;  // barrel shift, rounding
  double noise_ff_per_word = 20;        // one 16-bit LFSR and its output register
  double noise_lut_per_word = 10;
  double controller_ff = 6000;  // the schedule's state machine and address generators
  double controller_lut = 9000;
  Resources shell{120000, 90000, 160, 4};  // platform: PCIe/XDMA, HBM controllers, clocking
};

// The FPGA the design must fit (the Alveo U50's XCU50).
struct DeviceConfig {
  std::string name = "Alveo U50";
  Resources capacity{1743360, 871680, 1344, 5952, 640};  // FF, LUT, BRAM36, DSP, URAM288
};

// Energy per action, in picojoules, and the static power.
struct EnergyCosts {
  double static_w = 12.0;             // the card's static and clock-tree power
  double fp32_mac_pj = 18.0;          // one fp32 multiply-accumulate in a PE
  double bfp_mac_pj_per_bit2 = 0.06;  // a BFP MAC: per (mantissa bits + 1)² of its multiplier
  double bfp_mac_pj_base = 0.8;       // and per MAC (accumulate, registers)
  double fp32_multiply_pj = 6.0;      // the loss unit's and the WUU's operators
  double fp32_add_pj = 4.0;
  double fp32_special_pj = 20.0;
  double conversion_pj = 1.0;  // one value fp32 → BFP
  double bram_read_pj_per_byte = 1.2;
  double bram_write_pj_per_byte = 1.5;
  double hbm_pj_per_byte = 30.0;   // HBM2 read or write, controller included
  double pcie_pj_per_byte = 60.0;  // the link's share, both ends
  double lfsr_word_pj = 0.2;
};

}  // namespace td3sim::modules
