// The golden agent's iteration: determinism, policy delay, target updates, TS subsets.
#include "td3/agent.h"

#include <gtest/gtest.h>

#include "td3/random_replay.h"

#include <variant>

#include "td3/program.h"

namespace td3sim::td3 {
namespace {

Td3Config small_config() {
  Td3Config c;
  c.hidden = {16, 16};
  c.batch_size = 8;
  c.replay_capacity = 100;
  return c;
}

void fill(Agent& agent, int n, int obs, int act) {
  fill_random(agent, n, obs, act, 11, 7);
}

std::vector<float> weights(Agent& agent) {
  std::vector<float> all;
  for (Dense<float>* d : agent.critic().layers())
    all.insert(all.end(), d->w.data(), d->w.data() + d->w.size());
  for (Dense<float>& d : agent.actor().layers())
    all.insert(all.end(), d.w.data(), d.w.data() + d.w.size());
  return all;
}

TEST(Agent, SameSeedSameWeightsBitForBit) {
  for (RngKind kind : {RngKind::lfsr16, RngKind::software}) {
    Td3Config c = small_config();
    c.rng = kind;
    Agent a(c, 5, 2, 1.0f, 3), b(c, 5, 2, 1.0f, 3), other(c, 5, 2, 1.0f, 4);
    for (Agent* x : {&a, &b, &other}) {
      fill(*x, 50, 5, 2);
      for (int i = 0; i < 20; ++i) x->train();
    }
    EXPECT_EQ(weights(a), weights(b));
    EXPECT_NE(weights(a), weights(other));
  }
}

TEST(Agent, ActorAndTargetsMoveEveryPolicyDelayIterations) {
  Td3Config c = small_config();
  c.policy_delay = 3;
  Agent agent(c, 5, 2, 1.0f, 1);
  fill(agent, 50, 5, 2);
  const Mat<float> w0 = agent.actor().layers()[0].w;
  const Mat<float> t0 = agent.critic_target().layers()[0]->w;
  EXPECT_FALSE(agent.train().actor_updated);
  EXPECT_FALSE(agent.train().actor_updated);
  EXPECT_EQ(agent.actor().layers()[0].w, w0);
  EXPECT_EQ(agent.critic_target().layers()[0]->w, t0);
  EXPECT_TRUE(agent.train().actor_updated);
  EXPECT_NE(agent.actor().layers()[0].w, w0);
  EXPECT_NE(agent.critic_target().layers()[0]->w, t0);
}

TEST(Agent, HardTargetUpdateCopiesTheMainNetworks) {
  Td3Config c = small_config();
  c.target_update = TargetUpdate::hard;
  c.policy_delay = 1;
  Agent agent(c, 5, 2, 1.0f, 1);
  fill(agent, 50, 5, 2);
  agent.train();
  for (size_t l = 0; l < agent.critic().layers().size(); ++l) {
    EXPECT_EQ(agent.critic_target().layers()[l]->w, agent.critic().layers()[l]->w);
  }
  EXPECT_EQ(agent.actor_target().layers()[1].w, agent.actor().layers()[1].w);
}

TEST(Agent, SoftTargetUpdateMovesByTau) {
  Td3Config c = small_config();
  c.policy_delay = 1;
  Agent agent(c, 5, 2, 1.0f, 1);
  fill(agent, 50, 5, 2);
  const Mat<float> before = agent.actor_target().layers()[0].w;
  agent.train();
  const Mat<float> expected = 0.005f * agent.actor().layers()[0].w + 0.995f * before;
  EXPECT_EQ(agent.actor_target().layers()[0].w, expected);
}

TEST(Agent, TopologySharingUpdatesOnlyTheChosenSubset) {
  Td3Config c = small_config();
  c.batch_size = 64;
  c.critic = {Topology::ts, 1, 12, 5};
  Agent agent(c, 5, 2, 1.0f, 2);
  fill(agent, 100, 5, 2);
  const Mat<float> trunk0 = agent.critic().layers()[0]->w;
  const Mat<float> head0 = agent.critic().layers()[1]->w;
  agent.train();
  const Dense<float>& trunk = *agent.critic().layers()[0];
  const Dense<float>& head = *agent.critic().layers()[1];
  ASSERT_EQ(trunk.cols.size(), 12u);
  int chosen = 0, moved = 0;
  for (int j = 0; j < 12; ++j) {
    chosen += trunk.cols[j];
    EXPECT_EQ(head.rows[j], trunk.cols[j]);
    const bool trunk_moved = trunk.w.col(j) != trunk0.col(j);
    const bool head_moved = head.w.row(j) != head0.row(j);
    if (!trunk.cols[j]) {
      EXPECT_FALSE(trunk_moved) << "unselected shared node " << j << " was updated";
      EXPECT_FALSE(head_moved) << "weights from unselected node " << j << " were updated";
      EXPECT_EQ(trunk.w_state1.col(j).norm(), 0.0f) << "optimizer state of node " << j;
    } else {
      moved += trunk_moved;
    }
  }
  EXPECT_EQ(chosen, 5);
  EXPECT_GT(moved, 0);
}

TEST(Agent, CriticLossFallsOnAFixedBatch) {
  Td3Config c = small_config();
  c.policy_delay = 1000;
  Agent agent(c, 5, 2, 1.0f, 2);
  fill(agent, 50, 5, 2);
  Batch batch;
  std::vector<uint32_t> idx = {0, 1, 2, 3, 4, 5, 6, 7};
  agent.replay().gather(idx, batch);
  const Mat<float> no_noise = Mat<float>::Zero(8, 2);
  const float first = agent.train_on(batch, no_noise).critic_loss;
  float last = first;
  for (int i = 0; i < 300; ++i) last = agent.train_on(batch, no_noise).critic_loss;
  EXPECT_LT(last, 0.5f * first);
}

TEST(Agent, ActionsStayInsideTheBox) {
  Td3Config c = small_config();
  c.exploration_noise = 5.0;  // noise far outside the box must be clipped
  Agent agent(c, 5, 2, 3.0f, 2);
  for (int i = 0; i < 100; ++i) {
    for (float v : agent.explore({1, 2, 3, 4, 5})) {
      EXPECT_LE(std::abs(v), 3.0f);
    }
    for (float v : agent.random_action()) EXPECT_LE(std::abs(v), 3.0f);
  }
}

// The agent tells its sink every stage and op (td3/program.h's Recorder writes them down), and
// being told changes nothing it computes.
TEST(Schedule, ASinkIsToldEveryStageAndOpAndChangesNoResult) {
  Td3Config c = small_config();
  c.critic = {Topology::ts, 1, 20, 12};  // trunk 7 → 20 (12 chosen), heads 20 → 16 → 1
  Agent direct(c, 5, 2, 1.0f, 4), recorded(c, 5, 2, 1.0f, 4);
  fill(direct, 50, 5, 2);
  fill(recorded, 50, 5, 2);
  Recorder told;
  recorded.set_sink(&told);
  for (int i = 0; i < 2; ++i) {
    direct.train();
    recorded.train();
  }
  EXPECT_EQ(weights(direct), weights(recorded)) << "the sink must not change the math";
  struct Seen {
    std::vector<Stage> stages;
    std::vector<std::pair<Stage, GemmOp>> gemms;
    std::vector<FpOp> updates;
    int losses = 0;
  } rec;
  for (const Op& op : told.program) {
    if (const Stage* s = std::get_if<Stage>(&op)) rec.stages.push_back(*s);
    if (const GemmOp* g = std::get_if<GemmOp>(&op)) rec.gemms.emplace_back(rec.stages.back(), *g);
    if (const UpdateOp* u = std::get_if<UpdateOp>(&op)) rec.updates.push_back(u->fp);
    rec.losses += std::holds_alternative<LossOp>(op);
  }
  const std::vector<Stage> one = {Stage::sample,    Stage::target_actor_fw, Stage::target_critic_fw,
                                  Stage::critic_fw, Stage::critic_loss,     Stage::critic_bp,
                                  Stage::critic_wu};
  std::vector<Stage> expected = one;
  expected.insert(expected.end(), one.begin(), one.end());
  for (Stage s :
       {Stage::actor_fw, Stage::actor_loss, Stage::actor_bp, Stage::actor_wu, Stage::target_sync}) {
    expected.push_back(s);  // the second iteration updates the actor (policy delay 2)
  }
  EXPECT_EQ(rec.stages, expected);
  EXPECT_EQ(rec.losses, 3);

  // Critic BP on the TS subset: the trunk's gradient has 12 of 20 columns; the head's first
  // layer's gradient has 12 of its 20 rows, and the deltas it sends down 12 of 20 columns.
  bool trunk_grad = false, head_grad = false, into_trunk = false;
  for (const auto& [stage, op] : rec.gemms) {
    if (stage != Stage::critic_bp) continue;
    EXPECT_EQ(op.net, Net::critic);
    if (op.kind == GemmKind::gradient && op.m == 7 && op.n == 12) trunk_grad = true;
    if (op.kind == GemmKind::gradient && op.m == 12 && op.n == 16) head_grad = true;
    if (op.kind == GemmKind::backward && op.k == 16 && op.n == 12) into_trunk = true;
    EXPECT_NE(op.n, 20) << "no critic BP GEMM spans the whole shared layer";
    EXPECT_EQ(op.kind == GemmKind::gradient ? op.k : op.m, 8) << "the batch";
  }
  EXPECT_TRUE(trunk_grad);
  EXPECT_TRUE(head_grad);
  EXPECT_TRUE(into_trunk);
  // The actor's path through Q1 uses every node.
  bool full_width = false;
  for (const auto& [stage, op] : rec.gemms) {
    if (stage == Stage::actor_bp && op.kind == GemmKind::backward && op.n == 20) full_width = true;
  }
  EXPECT_TRUE(full_width);
  // WUU work: critics on the subset, the actor whole, then the target update of everything.
  ASSERT_EQ(rec.updates.size(), 4u);
  const int64_t trunk = 12 * 7 + 12, heads = 2 * (12 * 16 + 16 + 16 * 1 + 1);
  EXPECT_EQ(rec.updates[0].elements, trunk + heads);
  EXPECT_EQ(rec.updates[2].elements, 5 * 16 + 16 + 16 * 16 + 16 + 16 * 2 + 2);
  EXPECT_EQ(rec.updates[3].elements,
            (20 * 7 + 20) + 2 * (20 * 16 + 16 + 17) + rec.updates[2].elements);
}

}  // namespace
}  // namespace td3sim::td3
