#pragma once
// sequencer: what the controller does with each host command, in plain C++ (no SystemC). For a
// decision or a training iteration it asks its Datapath (td3/program.h) for the command's program
// (the golden agent computes it and records its ops, or, timing only, the config gives them) and
// feeds that program to its Timeline (timeline.h), which decides when each op starts; a store
// writes the transition to the HBM replay buffer. Its Targets are how the units are reached: the
// SystemC controller's proxies over its TLM sockets (controller.h), or the models themselves
// (accelerator/engine.h). Two drivers share it, so both give the same cycles:
//  - the SystemC controller, an SC_THREAD fed by the host's PCIe transactions;
//  - the plain engine, which computes the host's and the link's time itself.
//
// A training iteration calls `boundary` before each stage from which td3::policy_settled says the
// actor has its final weights (only when the driver's flow is overlapped): there the driver may
// serve a decision inside the iteration (decide with within_training), which then sees the actor
// it would see after the iteration. The agent computes a command whole when the sequencer takes
// it, so it computes the same numbers, in the same order, in both flows.
//
// Accounted as the `controller`: busy while a stage runs (the cycles of stage_cycles()); its FFs
// and LUTs; no energy of its own (its sequencing is in the static power).

#include <array>
#include <cstdint>
#include <functional>
#include <vector>

#include "modules/costs.h"
#include "modules/params.h"
#include "modules/timeline.h"
#include "modules/unit.h"
#include "td3/program.h"

namespace td3sim::modules {

// The host commands the sequencer carries out.
enum class Command { decide, store, train };

// Who counts the work of each command: told where each one begins and ends. A decision served
// inside a training iteration begins and ends inside that iteration's train command.
class CommandObserver {
 public:
  virtual ~CommandObserver() = default;
  virtual void command_begins(Command c) = 0;
  virtual void command_ends(Command c) = 0;
  virtual void gemm_timed(const GemmTiming& /*t*/) {}  // inside the innermost open command
};

class Sequencer : public Accounted, private Observer {
 public:
  // Called before stage `next` of a training iteration, where a decision may be served.
  using Boundary = std::function<void(td3::Stage next)>;

  // `observer` (may be null): the driver's view of the schedule (timeline.h).
  Sequencer(const Targets& units, Observer* observer, td3::Datapath& datapath, bool parallel_heads,
            Flow flow, WeightUpdate weight_update);

  Flow flow() const { return flow_; }
  // The accounting's view of the commands (the accelerator's; may be null).
  void observe_commands(CommandObserver* observer) { commands_ = observer; }
  td3::Datapath& datapath() { return datapath_; }
  // The decision on `state` (a uniform action when `random`) into `action`. Inside a training
  // iteration its intermediate results stay until the iteration drains them.
  void decide(const std::vector<float>& state, bool random, std::vector<float>& action,
              bool within_training);
  void store(const std::vector<float>& transition);
  // One training iteration; `boundary` (overlapped flow only) where the actor is settled.
  void train(const Boundary& boundary = {});

  uint64_t now() const { return timeline_.now(); }  // cycles of work since the start
  const std::array<uint64_t, td3::kStageCount>& stage_cycles() const {
    return timeline_.stage_cycles();
  }
  void restore_stage_cycles(const std::array<uint64_t, td3::kStageCount>& c) {
    timeline_.restore_stage_cycles(c);
  }

  Resources resources(const Costing& k) const override {
    return {k.resources.controller_ff, k.resources.controller_lut, 0, 0};
  }
  double energy_pj(const Counts&, const Costing&) const override { return 0.0; }
  UnitStats& stats() override { return stats_; }
  const UnitStats& stats() const override { return stats_; }

 private:
  void run(const td3::Program& program, const Boundary& boundary);
  void begins(Command c) {
    if (commands_) commands_->command_begins(c);
  }
  void ends(Command c) {
    if (commands_) commands_->command_ends(c);
  }
  void begin_stage(td3::Stage s);
  void close_stage();

  // Observer: the timeline's view, passed on to the driver's; the busy cycles are counted here.
  void op_begins(OpCode code, uint64_t offset) override {
    if (observer_) observer_->op_begins(code, offset);
  }
  void gemm_timed(const GemmTiming& t) override {
    if (commands_) commands_->gemm_timed(t);
  }
  void advanced(uint64_t cycles, int stage) override {
    if (stage >= 0) stats_.busy(cycles);
    if (observer_) observer_->advanced(cycles, stage);
  }

  Observer* observer_;
  CommandObserver* commands_ = nullptr;
  td3::Datapath& datapath_;
  Flow flow_;
  UnitStats stats_;
  Timeline timeline_;
};

}  // namespace td3sim::modules
