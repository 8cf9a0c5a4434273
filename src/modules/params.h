#pragma once
// The accelerator modules' parameters: one plain struct per module (configs/hw/*.yaml; the
// config layer reads them, src/config/schema.h), with each default and its meaning. No SystemC
// here, so the config layer and plain tests build without it; the modules include this header.

#include <cstdint>
#include <string>

namespace td3sim::modules {

// ---- fp_bfp_converter ----

struct ConverterConfig {
  int elements_per_cycle = 16;  // values converted per cycle (one array edge's worth)
  int latency = 4;              // pipeline depth in cycles: max search, shift, round
};

// ---- fp_unit ----

struct FpUnitConfig {
  int multipliers = 1;    // fp32 multipliers per lane
  int adders = 1;         // fp32 adders per lane
  int special_units = 1;  // fp32 divide/square-root units per lane
  int lanes = 1;          // copies of the above, each on its own elements
  int latency = 12;       // pipeline depth in cycles
};

// ---- lfsr_noise ----

struct NoiseConfig {
  int words_per_cycle = 16;   // parallel LFSR words per cycle
  int words_per_index = 2;    // below(n) takes two 16-bit words
  int words_per_normal = 12;  // the Irwin-Hall Gaussian sums 12 words
};

// ---- hbm_replay_buffer ----

struct HbmConfig {
  int channels = 32;         // pseudo-channels used (the U50's HBM2 has 32)
  int bytes_per_cycle = 32;  // per channel at the accelerator clock (a 256-bit AXI port)
  int latency = 64;          // cycles from request to first data
  double capacity_gib = 8;   // the U50's 8 GiB
};

// ---- bram_buffer ----

// How the buffer stores its words: word: one port word per BRAM row (1024 × 36 bits per
// block); pe_format: the values in the PEs' number format (BFP: m+1 bits each, the shared
// exponents are negligible), packed densely into the blocks' 36 Kib.
enum class StoredAs { word, pe_format };

// What the buffer is built of: BRAM36 (1024 × 36 bits, two ports) or URAM288 (4096 × 72 bits,
// two ports).
enum class Memory { bram, uram };

struct BramConfig {
  int64_t capacity_kib = 2048;  // usable capacity in KiB, of port words (0: sized to the peak)
  int word_bits = 32;           // width of one port
  int ports = 16;               // words per cycle over all ports (banks × 2 ports per BRAM36)
  int latency = 2;              // read latency in cycles
  StoredAs stored_as = StoredAs::word;
  Memory memory = Memory::bram;
  int value_bits = 32;  // pe_format: bits per stored value (set from the PE format)
};

// ---- tracer ----

struct TraceConfig {
  bool enabled = false;         // write a VCD trace
  int64_t first_iteration = 0;  // the first full iteration (environment step) in the window
  int64_t iterations = 10;      // how many iterations the window holds
  std::string path;             // VCD file; empty: <run directory>/trace.vcd
};

// ---- controller ----

// The controller's flow (docs/accelerator.md): the paper's, where host, PCIe and accelerator take
// turns, or one where the host's step and the PCIe of step t+1 run beside the training of t.
enum class Flow { sequential, overlapped };

// When the WUU steps a network's parameters (docs/accelerator.md): after its whole BP (the
// paper's Fig. 3), or layer by layer, each layer as soon as BP has made its gradient and read its
// old weights for the last time, beside the rest of BP on the array.
enum class WeightUpdate { after_backprop, layerwise };

}  // namespace td3sim::modules
