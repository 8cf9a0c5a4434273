// The plain engine's overlap with the host, against closed forms. A scripted datapath gives a
// decision of D cycles and a training iteration of three stages of E1, E2, E3 cycles (loss ops on
// a one-multiplier, one-adder loss unit with no latency: one cycle per element); the state write
// takes 3 cycles (12 bytes through one 32-bit port), a store 5 (40 bytes at 8 per cycle). The
// host steps for H, and the link charges each transfer its own closed form (pcie_link.h). In
// steady state each full iteration then takes:
//  - sequential: everything in turn;
//  - overlapped, host-bound: the training iteration up to the first settled boundary its
//    decision request has reached, the decision, then the host's side;
//  - overlapped, when the actor is not settled before that request arrives: the whole iteration,
//    then the decision;
//  - overlapped, accelerator-bound (H = 0, long stages): the controller's work alone.
// tests/cli/engine_test.cc holds the engine to the SystemC model on real designs.
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "accelerator/engine.h"
#include "config/config.h"
#include "env_bridge/pcie_link.h"
#include "td3/program.h"

namespace td3sim {
namespace {

using td3::Stage;

constexpr int kObs = 3, kAct = 2;
constexpr uint64_t kPs = 6250;  // one cycle at 160 MHz
constexpr uint64_t kStateWrite = 3, kStore = 5;

td3::Op loss(int64_t cycles) {
  td3::FpOp f;
  f.elements = cycles;
  f.multiplies = f.adds = 1;
  return td3::LossOp{f};
}

class ScriptedDatapath : public td3::Datapath {
 public:
  ScriptedDatapath(int64_t decision, std::vector<std::pair<Stage, int64_t>> stages,
                   bool updates_actor)
      : updates_actor_(updates_actor) {
    decide_ = {Stage::decision, loss(decision)};
    for (const auto& [stage, cycles] : stages) {
      train_.emplace_back(stage);
      train_.push_back(loss(cycles));
    }
  }
  const td3::Td3Config& config() const override { return config_; }
  int obs_dim() const override { return kObs; }
  int act_dim() const override { return kAct; }
  td3::ReplayBuffer* replay() override { return nullptr; }
  bool next_train_updates_actor() const override { return updates_actor_; }
  const td3::Program& train() override { return train_; }
  const td3::Program& decide(const std::vector<float>&, bool, std::vector<float>& action) override {
    action.assign(kAct, 0.0f);
    return decide_;
  }

 private:
  td3::Td3Config config_;
  bool updates_actor_;
  td3::Program train_, decide_;
};

Config scripted_config(modules::Flow flow, double host_step_us) {
  Config c;
  c.hw.flow = flow;
  c.env.host_step_us = host_step_us;
  c.hw.loss_unit = {1, 1, 1, 1, 0};
  c.hw.intermediate_buffer.ports = 1;
  c.hw.intermediate_buffer.word_bits = 32;
  c.hw.intermediate_buffer.latency = 0;
  c.hw.hbm.latency = 0;
  c.hw.hbm.bytes_per_cycle = 8;
  c.td3.replay_capacity = 1000;
  return c;
}

// The elapsed time of each of `n` full training iterations through the engine.
std::vector<uint64_t> periods(const Config& config, ScriptedDatapath& datapath, int n) {
  Engine engine(config, datapath);
  const std::vector<float> s(kObs, 0.0f), a(kAct, 0.0f);
  std::vector<uint64_t> out;
  for (int k = 0; k < n; ++k) {
    engine.begin_iteration(k);
    engine.decide(s, false);
    engine.host_step(0.0);
    engine.store(s, a, 0.0f, s, false);
    engine.train();
    engine.end_iteration();
    out.push_back(engine.accelerator().last_iteration().elapsed_ps);
  }
  engine.fence();
  return out;
}

struct Link {
  uint64_t state, action, transition, train;
  explicit Link(const Config& c) {
    const env::PcieLink link(c.hw.pcie);
    state = link.transfer_ps(kObs * 4);
    action = link.transfer_ps(kAct * 4);
    transition = link.transfer_ps(4 * td3::transition_words(kObs, kAct));
    train = link.transfer_ps(4);
  }
};

TEST(EngineOverlap, SequentialTakesEveryPhaseInTurn) {
  const Config c = scripted_config(modules::Flow::sequential, 40.0);
  ScriptedDatapath datapath(
      20, {{Stage::sample, 100}, {Stage::critic_fw, 200}, {Stage::critic_loss, 300}}, false);
  const Link l(c);
  const uint64_t expected = l.state + (kStateWrite + 20) * kPs + l.action + 40'000'000 +
                            l.transition + kStore * kPs + l.train + 600 * kPs;
  for (uint64_t p : periods(c, datapath, 6)) EXPECT_EQ(p, expected);
}

TEST(EngineOverlap, HostBoundServesTheDecisionAtTheFirstSettledBoundaryItHasReached) {
  const Config c = scripted_config(modules::Flow::overlapped, 40.0);
  const Link l(c);
  // The request arrives a state transfer after the train request, when the iteration is between
  // 100 and 300 cycles in (the boundaries are at 0, 100 and 300): it is served at 300.
  ASSERT_GT(l.state, 100 * kPs);
  ASSERT_LT(l.state, 300 * kPs);
  ScriptedDatapath datapath(
      20, {{Stage::sample, 100}, {Stage::critic_fw, 200}, {Stage::critic_loss, 300}}, false);
  const uint64_t expected =
      (300 + kStateWrite + 20) * kPs + l.action + 40'000'000 + l.transition + l.train;
  const std::vector<uint64_t> p = periods(c, datapath, 8);
  for (size_t k = 2; k < p.size(); ++k) EXPECT_EQ(p[k], expected) << "iteration " << k;
}

TEST(EngineOverlap, AnUnsettledActorHoldsTheDecisionUntilTheIterationIsDone) {
  const Config c = scripted_config(modules::Flow::overlapped, 40.0);
  const Link l(c);
  // The actor is settled only from target_sync on, at 100 cycles, before the request arrives.
  ASSERT_GT(l.state, 100 * kPs);
  ScriptedDatapath datapath(
      20, {{Stage::sample, 50}, {Stage::critic_fw, 50}, {Stage::target_sync, 300}}, true);
  const uint64_t expected =
      (400 + kStateWrite + 20) * kPs + l.action + 40'000'000 + l.transition + l.train;
  const std::vector<uint64_t> p = periods(c, datapath, 8);
  for (size_t k = 2; k < p.size(); ++k) EXPECT_EQ(p[k], expected) << "iteration " << k;
}

TEST(EngineOverlap, AcceleratorBoundTakesTheControllersWorkAlone) {
  const Config c = scripted_config(modules::Flow::overlapped, 0.0);
  const Link l(c);
  // Each stage outlasts the host's whole side, so the controller never waits for the host.
  ASSERT_GT(2000 * kPs, l.state + l.action + l.transition + l.train);
  ScriptedDatapath datapath(
      20, {{Stage::sample, 2000}, {Stage::critic_fw, 2000}, {Stage::critic_loss, 2000}}, false);
  const uint64_t expected = (6000 + kStateWrite + 20 + kStore) * kPs;
  const std::vector<uint64_t> p = periods(c, datapath, 8);
  for (size_t k = 3; k < p.size(); ++k) EXPECT_EQ(p[k], expected) << "iteration " << k;
}

}  // namespace
}  // namespace td3sim
