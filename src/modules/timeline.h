#pragma once
// timeline: the schedule of the accelerator's ops, in plain C++ (no SystemC). The controller
// feeds it a command's program op by op (td3/program.h); the timeline decides when each op starts
// and when time moves on, and asks a UnitPort how long each transaction takes. Its rules:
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
// tests/modules/timeline_test.cc holds each rule to its closed form with a port of fixed costs.

#include <array>
#include <cstdint>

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

// The units as the timeline sees them: each call is one transaction to a unit, starting `offset`
// cycles after the timeline's present, and returns the unit's cycles. The SystemC controller
// answers with TLM transactions to its modules.
class UnitPort {
 public:
  virtual ~UnitPort() = default;
  // The systolic array; `traffic`: the operand words its dataflow moves.
  virtual uint64_t gemm(const td3::GemmOp& g, uint64_t offset, GemmTraffic& traffic) = 0;
  virtual uint64_t convert(int64_t elements, uint64_t offset) = 0;          // fp32 → BFP
  virtual uint64_t fp(Unit unit, const td3::FpOp& f, uint64_t offset) = 0;  // loss unit, WUU
  virtual uint64_t noise(const td3::NoiseOp& n) = 0;
  virtual uint64_t sample(const td3::SampleOp& s) = 0;  // the batch from HBM
  // A read (write false) or write of `bytes` to a BRAM buffer, and what it does to occupancy.
  virtual uint64_t memory(Unit buffer, bool write, int64_t bytes, uint64_t offset,
                          const Occupancy& occupancy = {}) = 0;
  // Where an op of kind `code` starts, for the trace.
  virtual void op_begins(OpCode /*code*/, uint64_t /*offset*/) {}
  // The present moved on by `cycles` (in a stage when stage >= 0).
  virtual void advanced(uint64_t /*cycles*/, int /*stage*/) {}
};

class Timeline {
 public:
  Timeline(UnitPort& units, const td3::OptimizerConfig& optimizer, bool parallel_heads,
           WeightUpdate weight_update);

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

  UnitPort& units_;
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
