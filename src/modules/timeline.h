#pragma once
// timeline: the schedule of the accelerator's ops, in plain C++ (no SystemC). The sequencer feeds
// it a command's program op by op (td3/program.h); the timeline decides when each op starts and
// when time moves on, builds each transaction's request (unit_model.h) and sends it to the unit's
// Target, which answers its cycles: the unit's model itself (the plain engine) or the SystemC
// controller's proxy of it. Its rules:
//  - one stream: an op streams through its units (array, converter, each buffer's ports), so it
//    takes as long as the slowest of them; ops and stages follow one another;
//  - heads (parallel_heads: the array split by critic heads): a twin head's GEMMs run beside the
//    other head's, each head's ops one after another from the fork, and the next shared op starts
//    when the slower head is done (the join);
//  - layerwise weight update: a layer's weight gradient opens it; the delta below it reads its
//    weights for the last time, and from its end (or at once, when the stream moves on without
//    that delta) the WUU may step the layer, beside the rest of BP, layer after layer in the order
//    they are freed. The WU stage then waits only for what is left of the WUU's work;
//  - buffer liveness (td3::results_die_after): a GEMM's result fills the intermediate buffer and
//    is released at the end of the stage the plan names; an iteration's end drains it all, and an
//    optimizer step drains the gradient buffer.
// tests/modules/timeline_test.cc holds each rule to its closed form with units of fixed costs.

#include <array>
#include <cstdint>
#include <vector>

#include "modules/params.h"
#include "modules/systolic_array_core.h"
#include "modules/unit_model.h"
#include "modules/units.h"
#include "td3/optimizer.h"
#include "td3/schedule.h"

namespace td3sim::modules {

// The op a trace shows (the `op` signal): none, the three GEMMs, loss, weight update, random
// numbers, replay sample.
enum OpCode : uint64_t { kNone, kForward, kBackward, kGradient, kLoss, kUpdate, kNoise, kSample };

// The unit each Unit role sends to, by index(Unit).
using Targets = std::array<Target*, kUnitCount>;

// One GEMM as the timeline placed it: its cycles (the slowest of the units it streams through),
// each unit's own cycles (0: no part in it) and the buffer bytes it moved. The units that finish
// first wait for the slowest, the bounding unit: the per-GEMM report and the wait counters.
struct GemmTiming {
  td3::GemmOp op;
  int stage = -1;
  uint64_t cycles = 0;
  std::array<uint64_t, kUnitCount> unit_cycles{};
  int64_t bytes = 0;
  Unit bound() const;  // the unit of the most cycles (the first such, in the unit table's order)
};

// What a driver sees of the schedule (a trace, the SystemC controller's local time): where each
// op starts (`offset` cycles after the present), that the present moved on by `cycles` (in a
// stage when stage >= 0), and where stages begin and end; and each GEMM's timing.
class Observer {
 public:
  virtual ~Observer() = default;
  virtual void gemm_timed(const GemmTiming& /*t*/) {}
  virtual void op_begins(OpCode /*code*/, uint64_t /*offset*/) {}
  virtual void advanced(uint64_t /*cycles*/, int /*stage*/) {}
  virtual void stage_begins(td3::Stage /*s*/) {}
  virtual void stage_ends() {}
};

class Timeline {
 public:
  Timeline(const Targets& units, Observer& observer, const td3::OptimizerConfig& optimizer,
           bool parallel_heads, WeightUpdate weight_update);

  // Stages: begin_stage opens one; close_stage ends the current one (the heads join, open layers
  // go to the WUU, the results the buffer plan says are dead are released).
  void begin_stage(td3::Stage s);
  void close_stage();
  int current_stage() const { return stage_; }
  // The ops of a program, each placed after the ones before it.
  void gemm(const td3::GemmOp& g);
  void loss(const td3::FpOp& f);
  void update(const td3::FpOp& f);
  void noise(const td3::NoiseOp& n);
  void sample(const td3::SampleOp& s);
  // An iteration's (or a decision's) intermediate results are all dead.
  void drain();
  // Time the controller spends outside ops (a decision's state write, a store).
  void advance(uint64_t cycles);
  // A read (write false) or write of `bytes` to a BRAM buffer starting `offset` cycles into the
  // present, and what it does to occupancy; its cycles.
  uint64_t memory(Unit buffer, bool write, int64_t bytes, uint64_t offset,
                  const Occupancy& occupancy = {});
  // A packed transition written to the HBM replay buffer; its cycles.
  uint64_t store(const std::vector<float>& transition);

  uint64_t now() const { return cycle_; }  // cycles since the start
  const std::array<uint64_t, td3::kStageCount>& stage_cycles() const { return stage_cycles_; }
  void restore_stage_cycles(const std::array<uint64_t, td3::kStageCount>& c) { stage_cycles_ = c; }

 private:
  void join_heads();     // the heads split: time moves on by the slower head's cycles
  void flush_updates();  // the heads join and every open layer goes to the WUU
  // Layerwise: hands stream `stream`'s open layer to the WUU.
  void issue_update(int stream);
  // The buffer traffic of a WUU op, starting `offset` cycles into the present; its cycles.
  uint64_t update_traffic(const td3::FpOp& f, uint64_t offset);

  // One op to unit `u` (request_ filled in); its cycles. Throws when the unit refuses it.
  uint64_t send(Unit u);
  uint64_t convert(int64_t elements, uint64_t offset);
  uint64_t fp(Unit unit, const td3::FpOp& f, uint64_t offset);

  Targets units_;
  Observer& observer_;
  OpRequest request_;
  td3::OptimizerConfig optimizer_;
  bool parallel_heads_;
  WeightUpdate weight_update_;
  uint64_t cycle_ = 0;
  int stage_ = -1;
  std::array<uint64_t, td3::kStageCount> stage_cycles_{};
  // Intermediate-buffer bytes that die at the end of each stage (td3::results_die_after).
  std::array<int64_t, td3::kStageCount> dying_{};
  std::array<uint64_t, 2> head_cycles_{};  // cycles of each head since the fork

  // Layerwise weight update. A stream is the ops that follow one another: index 0 for all ops,
  // or, with the heads split, 1 + the head for a head's GEMMs beside the other's. A stream's open
  // layer is the last one whose weight gradient it made, until the delta that reads its weights
  // has run (or the stream moves on without one); then the WUU gets it.
  struct OpenUpdate {
    bool open = false;
    td3::Net net = td3::Net::actor;
    int64_t rows = 0, cols = 0;  // the gradient's active shape (weights rows × cols, cols biases)
    uint64_t ready = 0;          // the cycle from which the WUU may step it
  };
  std::array<OpenUpdate, 3> open_updates_{};
  uint64_t wuu_free_ = 0;  // the cycle at which the WUU is done with the layers it was given
  std::array<int64_t, td3::kNetCount> issued_{};  // parameters of each net given to it so far
};

}  // namespace td3sim::modules
