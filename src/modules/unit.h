#pragma once
// What every modelled unit reports: the cycles it was busy and how many of each action it did
// (MACs, words, bytes, fp32 operations: the inputs of the power model), under typed keys, so a
// misspelt action does not compile.

#include <array>
#include <cstdint>
#include <map>
#include <string>

#include "modules/costs.h"
#include "numerics/format.h"

namespace td3sim::modules {

enum class Counter {
  macs_fp32,        // systolic array: multiply-accumulates in fp32 PEs
  macs_bfp,         // and in BFP PEs
  gemms,            // GEMMs run
  bytes_read,       // buffers and HBM
  bytes_written,    //
  conversions,      // fp32 → BFP values (converter)
  fp32_multiplies,  // loss unit and WUU
  fp32_adds,        //
  fp32_specials,    // divides and square roots
  uniforms,         // LFSR: uniform reals, integers below n, Gaussians
  indices,          //
  normals,          //
  bytes,            // PCIe payload bytes
  transfers,        // and transfers
};
inline constexpr int kCounterCount = 14;
const char* counter_name(Counter c);
// The counter of that name; throws std::invalid_argument for an unknown one.
Counter counter_named(const std::string& name);

using Counts = std::array<uint64_t, kCounterCount>;  // by Counter

class UnitStats {
 public:
  void busy(uint64_t cycles) { busy_cycles_ += cycles; }
  void count(Counter c, uint64_t n) {
    counts_[static_cast<size_t>(c)] += n;
    counted_[static_cast<size_t>(c)] = true;
  }

  uint64_t busy_cycles() const { return busy_cycles_; }
  uint64_t action(Counter c) const { return counts_[static_cast<size_t>(c)]; }
  const Counts& counts() const { return counts_; }
  // The actions this unit has counted, by name (reports, checkpoints).
  std::map<std::string, uint64_t> actions() const;
  // Checkpoints carry the counters on; throws std::invalid_argument on an unknown name.
  void restore(uint64_t busy_cycles, const std::map<std::string, uint64_t>& actions);

 private:
  uint64_t busy_cycles_ = 0;
  Counts counts_{};
  std::array<bool, kCounterCount> counted_{};
};

// What the resource and power models read: the cost tables and the PEs' number format.
struct Costing {
  const ResourceCosts& resources;
  const EnergyCosts& energy;
  numerics::NumberFormat pe;  // the PEs' format (the widest of the three GEMMs')
};

// What every unit reports, through this one interface: its counters, its FPGA resources, and the
// energy of a window of its counts. The Accelerator (accelerator/accelerator.h) builds the report,
// the resource table and the power from one list of these, in one place.
class Accounted {
 public:
  virtual ~Accounted() = default;
  virtual const UnitStats& stats() const = 0;
  virtual UnitStats& stats() = 0;
  virtual Resources resources(const Costing& k) const = 0;
  virtual double energy_pj(const Counts& n, const Costing& k) const = 0;
};

inline uint64_t of(const Counts& n, Counter c) {
  return n[static_cast<size_t>(c)];
}

}  // namespace td3sim::modules
