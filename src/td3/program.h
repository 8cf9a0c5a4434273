#pragma once
// The accelerator's program: the ops of one command (a training iteration, a decision) as data,
// in the order the controller issues them (td3/schedule.h has the descriptors). Two sources give
// it, op for op the same (tests/td3/program_test.cc holds them to it on every shipped agent):
//  - Recorder: the golden agent tells what it computes as it computes it (the full model);
//  - training_program / decision_program: derived from the config alone, with no math at all
//    (the timing-only mode). They walk the networks as the agent does: forward layer by layer,
//    the twin heads one after the other, BP from the last layer down, a weight gradient before
//    the delta below it, no delta below a stack's first layer unless its input gradient is
//    wanted, TS node subsets on the critic's BP and weight update only.
// A Datapath is what the controller's commands compute: the agent (AgentDatapath) or nothing
// (TimingDatapath); both answer with the program the controller then times.

#include <array>
#include <cstdint>
#include <string>
#include <variant>
#include <vector>

#include "td3/agent.h"
#include "td3/schedule.h"

namespace td3sim::td3 {

struct LossOp {  // for the loss unit
  FpOp fp;
  bool operator==(const LossOp& o) const { return fp == o.fp; }
};
struct UpdateOp {  // for the WUU
  FpOp fp;
  bool operator==(const UpdateOp& o) const { return fp == o.fp; }
};
// A stage mark (the stages that follow are its ops) or an op.
using Op = std::variant<Stage, GemmOp, LossOp, UpdateOp, NoiseOp, SampleOp>;
using Program = std::vector<Op>;

// "gemm backward critic head 1 256x256x1 bfp12", for messages and tests.
std::string describe(const Op& op);

// An OpSink that writes down what it is told.
class Recorder : public OpSink {
 public:
  Program program;
  void stage(Stage s) override { program.emplace_back(s); }
  void gemm(const GemmOp& g) override { program.emplace_back(g); }
  void loss(const FpOp& f) override { program.emplace_back(LossOp{f}); }
  void update(const FpOp& f) override { program.emplace_back(UpdateOp{f}); }
  void noise(const NoiseOp& n) override { program.emplace_back(n); }
  void sample(const SampleOp& s) override { program.emplace_back(s); }
};

// The ops of one training iteration of an agent of `config` on a robot of these dimensions
// (`updates_actor`: the policy-delay iteration that also steps the actor and the targets).
Program training_program(const Td3Config& config, int obs_dim, int act_dim, bool updates_actor);
// The ops of one decision: π(s) and exploration noise, or (random) a uniform action.
Program decision_program(const Td3Config& config, int obs_dim, int act_dim, bool random);
// The parameters (weights and biases) of each network, by Net: what the weight buffer holds.
std::array<int64_t, kNetCount> network_params(const Td3Config& config, int obs_dim, int act_dim);

// What the accelerator computes for the controller's commands, and the program of each.
class Datapath {
 public:
  virtual ~Datapath() = default;
  virtual const Td3Config& config() const = 0;
  virtual int obs_dim() const = 0;
  virtual int act_dim() const = 0;
  // The replay buffer's storage (the HBM module's), or null when transitions are not kept.
  virtual ReplayBuffer* replay() = 0;
  virtual bool next_train_updates_actor() const = 0;
  // One training iteration; its ops (valid until the next call).
  virtual const Program& train() = 0;
  // The decision on `state` (a uniform action when `random`) into `action`; its ops (valid until
  // the next call).
  virtual const Program& decide(const std::vector<float>& state, bool random,
                                std::vector<float>& action) = 0;
};

// The full model: the golden agent computes each command, and its ops are recorded as it goes.
class AgentDatapath : public Datapath {
 public:
  explicit AgentDatapath(Agent& agent) : agent_(agent) {}
  const Td3Config& config() const override { return agent_.config(); }
  int obs_dim() const override { return agent_.replay().obs_dim(); }
  int act_dim() const override { return agent_.replay().act_dim(); }
  ReplayBuffer* replay() override { return &agent_.replay(); }
  bool next_train_updates_actor() const override { return agent_.next_train_updates_actor(); }
  const Program& train() override;
  const Program& decide(const std::vector<float>& state, bool random,
                        std::vector<float>& action) override;

 private:
  Agent& agent_;
  Recorder train_, decide_;  // separate: a decision may be served while an iteration is timed
};

// The timing-only mode: no math at all. Each command's program comes from the config (computed
// once per kind), the actions are zero and no transition is kept.
class TimingDatapath : public Datapath {
 public:
  TimingDatapath(const Td3Config& config, int obs_dim, int act_dim);
  const Td3Config& config() const override { return config_; }
  int obs_dim() const override { return obs_dim_; }
  int act_dim() const override { return act_dim_; }
  ReplayBuffer* replay() override { return nullptr; }
  bool next_train_updates_actor() const override {
    return (iterations_ + 1) % config_.policy_delay == 0;
  }
  const Program& train() override;
  const Program& decide(const std::vector<float>& state, bool random,
                        std::vector<float>& action) override;

 private:
  Td3Config config_;
  int obs_dim_, act_dim_;
  int64_t iterations_ = 0;
  Program critic_only_, with_actor_, explore_, random_;
};

}  // namespace td3sim::td3
