// The program the timing-only mode derives from the config (td3/program.h) is, op for op, the one
// the golden agent records as it computes: every topology, format, optimizer and target update,
// on the robots' dimensions, in both kinds of iteration and both kinds of decision.
#include "td3/program.h"

#include <gtest/gtest.h>

#include "td3/random_replay.h"

#include <string>
#include <vector>

#include "numerics/random.h"

namespace td3sim::td3 {
namespace {

struct Case {
  std::string name;
  Td3Config config;
};

numerics::NumberFormat bfp(int mantissa,
                           numerics::Rounding rounding = numerics::Rounding::nearest_even) {
  numerics::NumberFormat f;
  f.kind = numerics::Kind::bfp;
  f.mantissa_bits = mantissa;
  f.rounding = rounding;
  return f;
}

std::vector<Case> cases() {
  Td3Config base;
  base.hidden = {24, 20};
  base.batch_size = 8;
  base.replay_capacity = 64;
  std::vector<Case> all;
  all.push_back({"separate_fp32", base});
  Td3Config c = base;
  c.critic = {Topology::ts, 1, 30, 12};
  all.push_back({"ts1", c});
  c.critic = {Topology::ts, 2, 30, 12};
  all.push_back({"ts2", c});
  c.critic = {Topology::hs, 1, 30, 30};
  all.push_back({"hs1", c});
  c.critic = {Topology::hs, 2, 26, 26};
  all.push_back({"hs2", c});
  c = base;
  c.numerics.forward = bfp(12);
  c.numerics.backward = bfp(10);
  c.numerics.gradient = bfp(16, numerics::Rounding::stochastic);
  c.numerics.accumulator_bits = 40;
  c.critic = {Topology::ts, 1, 30, 16};
  all.push_back({"bfp_mixed_ts1", c});
  c = base;
  c.optimizer.kind = OptimizerKind::adam;
  c.target_update = TargetUpdate::hard;
  c.policy_delay = 3;
  c.hidden = {16, 12, 10};
  all.push_back({"adam_hard_three_layers", c});
  c = Td3Config{};  // the paper's widths and batch
  c.replay_capacity = 512;
  c.numerics.forward = c.numerics.backward = c.numerics.gradient = bfp(12);
  all.push_back({"paper_bfp12", c});
  return all;
}

void fill(Agent& agent, int n, int obs, int act) {
  fill_random(agent, n, obs, act, 3, 9);
}

void expect_same(const Program& derived, const Program& recorded, const std::string& what) {
  ASSERT_EQ(derived.size(), recorded.size()) << what;
  for (size_t i = 0; i < derived.size(); ++i) {
    ASSERT_TRUE(derived[i] == recorded[i])
        << what << ", op " << i << ": derived " << describe(derived[i]) << ", recorded "
        << describe(recorded[i]);
  }
}

// Robots' observation and action dimensions: Hopper, HalfCheetah and Walker2d, Ant.
const int kDims[][2] = {{11, 3}, {17, 6}, {111, 8}};

TEST(Program, TheConfigGivesTheProgramTheAgentRecords) {
  for (const Case& k : cases()) {
    for (const auto& dims : kDims) {
      const int obs = dims[0], act = dims[1];
      const std::string what = k.name + " on " + std::to_string(obs) + "x" + std::to_string(act);
      Agent agent(k.config, obs, act, 1.0f, 5);
      fill(agent, 40, obs, act);
      Recorder rec;
      agent.set_sink(&rec);
      for (int i = 0; i < 2 * k.config.policy_delay; ++i) {
        const bool actor = agent.next_train_updates_actor();
        rec.program.clear();
        agent.train();
        expect_same(training_program(k.config, obs, act, actor), rec.program,
                    what + ", iteration " + std::to_string(i + 1));
      }
      rec.program.clear();
      agent.explore(std::vector<float>(obs, 0.5f));
      expect_same(decision_program(k.config, obs, act, false), rec.program, what + ", decision");
      rec.program.clear();
      agent.random_action();
      expect_same(decision_program(k.config, obs, act, true), rec.program, what + ", random");
      agent.set_sink(nullptr);

      // The weight buffer's networks: every weight and bias of each.
      auto count = [](const std::vector<Dense<float>*>& layers) {
        int64_t n = 0;
        for (const Dense<float>* d : layers) n += d->w.size() + d->b.size();
        return n;
      };
      std::vector<Dense<float>*> actor;
      for (Dense<float>& d : agent.actor().layers()) actor.push_back(&d);
      const std::array<int64_t, kNetCount> params = network_params(k.config, obs, act);
      EXPECT_EQ(params[static_cast<int>(Net::actor)], count(actor)) << what;
      EXPECT_EQ(params[static_cast<int>(Net::critic)], count(agent.critic().layers())) << what;
      EXPECT_EQ(params[static_cast<int>(Net::critic_target)], count(agent.critic_target().layers()))
          << what;
    }
  }
}

// The timing-only datapath follows the policy delay as the agent does and computes nothing.
TEST(Program, TheTimingDatapathStepsThroughThePolicyDelay) {
  Td3Config c = cases()[0].config;
  c.policy_delay = 3;
  TimingDatapath timing(c, 11, 3);
  EXPECT_EQ(timing.replay(), nullptr);
  const Program critic_only = training_program(c, 11, 3, false);
  const Program with_actor = training_program(c, 11, 3, true);
  ASSERT_GT(with_actor.size(), critic_only.size());
  for (int i = 1; i <= 7; ++i) {
    EXPECT_EQ(timing.next_train_updates_actor(), i % 3 == 0);
    const Program& p = timing.train();
    EXPECT_EQ(p.size(), i % 3 == 0 ? with_actor.size() : critic_only.size()) << "iteration " << i;
  }
  std::vector<float> action = {1, 2, 3, 4};
  expect_same(decision_program(c, 11, 3, false), timing.decide({}, false, action), "decision");
  EXPECT_EQ(action, std::vector<float>(3, 0.0f));
}

}  // namespace
}  // namespace td3sim::td3
