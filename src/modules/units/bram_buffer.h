#pragma once
// bram_buffer: an on-chip buffer of BRAM36 blocks (three instances: weight, intermediate,
// gradient). Contract: a read or write of data_length bytes moves ceil(bytes·8 / word_bits)
// words through `ports` ports, one word per port per cycle, after `latency` cycles; the cycles
// are added to the delay. A buffer stored as pe_format holds its values packed at value_bits
// each, so an access of bytes/4 fp32 values moves them floor(word_bits / value_bits) to a word
// (BFP12's 13-bit values: two to a 32-bit port word; fp32 and BFP24: one), and counts the bytes
// of those words. The data stay in the agent's matrices (the golden state), which the
// buffer holds by reference: it models capacity, placement (named regions), occupancy and port
// traffic, not storage. A region that does not fit is an error at construction. An access's
// occupancy (Access::occupancy) fills, releases or drains the dynamic part; the occupancy is the
// level a trace shows.

#include <algorithm>
#include <string>

#include "modules/costs.h"
#include "modules/params.h"
#include "modules/unit.h"
#include "modules/unit_model.h"

namespace td3sim::modules {

class BramBuffer : public UnitModel {
 public:
  BramBuffer(const std::string& name, const BramConfig& config, const UnitContext& = {});

  // Places a named region of `bytes` (throws std::invalid_argument when it does not fit).
  void reserve(const std::string& region, int64_t bytes);
  uint64_t cycles(int64_t bytes) const;
  int64_t port_words(int64_t bytes) const;  // the port words an access of `bytes` moves
  // capacity_kib 0: the buffer is as large as the peak occupancy the run has reached so far.
  bool sized_to_peak() const { return config_.capacity_kib == 0; }
  int64_t capacity_bytes() const { return sized_to_peak() ? peak_ : config_.capacity_kib * 1024; }
  int64_t reserved_bytes() const { return reserved_; }
  // The dynamic part of the occupancy (the intermediate results of one iteration). The first
  // time it exceeds the capacity, a warning names the buffer (the run goes on; the peak is
  // reported).
  void fill(int64_t bytes);
  void release(int64_t bytes) { dynamic_ -= std::min(bytes, dynamic_); }
  void drain() { dynamic_ = 0; }
  int64_t occupancy_bytes() const { return reserved_ + dynamic_; }
  int64_t peak_bytes() const { return peak_; }
  // BRAM36 blocks: ceil(ports / 2) banks (a BRAM36 has two ports), each ceil(word_bits / 36)
  // wide and ceil(bank depth / 1024) deep (1024 × 36 bits per block); stored as pe_format,
  // ceil(bank depth · value_bits / 36864) blocks per bank.
  int64_t bram36() const;
  // The same blocks counted as URAM288 when the buffer is built of UltraRAM.
  int64_t uram288() const;
  Resources resources(const Costing&) const override;  // its blocks, from its parameters
  double energy_pj(const Counts& n, const Costing& k) const override {
    return of(n, Counter::bytes_read) * k.energy.bram_read_pj_per_byte +
           of(n, Counter::bytes_written) * k.energy.bram_write_pj_per_byte;
  }
  const BramConfig& config() const { return config_; }

  // A read, a write, or occupancy only (no command, no bytes); an op is a command error.
  Status access(const Access& a, uint64_t& cycles) override;
  uint64_t level() const override { return static_cast<uint64_t>(occupancy_bytes()); }

 private:
  // Blocks of `block_bits` bits, `width` bits wide, that hold the buffer's capacity.
  int64_t blocks(int width, int64_t block_bits) const;

  BramConfig config_;
  int64_t reserved_ = 0, dynamic_ = 0, peak_ = 0;
  bool warned_ = false;
};

}  // namespace td3sim::modules
