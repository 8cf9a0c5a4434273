// The timeline (modules/timeline.h) against closed forms, with units of fixed costs and no
// SystemC: ops in one stream add up, the twin heads fork and join on the slower head, the
// layerwise weight update steps a layer once BP is done with its weights, and the intermediate
// buffer holds each result until the stage the buffer plan names.
#include "modules/timeline.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <vector>

namespace td3sim::modules {
namespace {

using td3::GemmKind;
using td3::GemmOp;
using td3::Net;
using td3::Stage;

// Costs: a GEMM takes m + k + n cycles, an fp32 op `elements` cycles, the LFSR and HBM nothing,
// memory nothing (so the array decides). One target per unit; they record the WUU's work and the
// buffers' occupancy.
struct FixedCosts {
  struct Wuu {
    uint64_t offset, cycles;
  };
  std::vector<Wuu> wuu;
  std::array<int64_t, kUnitCount> occupancy{};

  struct One : Target {
    FixedCosts* costs = nullptr;
    Unit unit = Unit::systolic_array;
    Status op(OpRequest& r, uint64_t& cycles) override {
      cycles = costs->op(unit, r);
      return Status::ok;
    }
    Status access(const Access& a, uint64_t& cycles) override {
      int64_t& held = costs->occupancy[static_cast<size_t>(index(unit))];
      held = a.occupancy.drain ? 0 : held + a.occupancy.fill - a.occupancy.release;
      cycles = 0;
      return Status::ok;
    }
  };
  std::array<One, kUnitCount> ones;
  Targets targets{};
  Observer none;

  FixedCosts() {
    for (int u = 0; u < kUnitCount; ++u) {
      ones[u].costs = this;
      ones[u].unit = static_cast<Unit>(u);
      targets[u] = &ones[u];
    }
  }
  FixedCosts(const FixedCosts&) = delete;
  FixedCosts& operator=(const FixedCosts&) = delete;

  uint64_t op(Unit unit, OpRequest& r) {
    switch (r.kind) {
      case OpRequest::Kind::gemm:
        r.traffic = {r.gemm.m * r.gemm.k, 0};
        return static_cast<uint64_t>(r.gemm.m + r.gemm.k + r.gemm.n);
      case OpRequest::Kind::fp: {
        const uint64_t cycles = static_cast<uint64_t>(r.fp.elements);
        if (unit == Unit::wuu) wuu.push_back({r.offset, cycles});
        return cycles;
      }
      default:
        return 0;
    }
  }
};

GemmOp gemm(GemmKind kind, Net net, int64_t m, int64_t k, int64_t n, int head = -1) {
  return GemmOp{kind, net, m, k, n, {}, head};
}

uint64_t cycles(const GemmOp& g) {
  return static_cast<uint64_t>(g.m + g.k + g.n);
}

uint64_t stage(const Timeline& t, Stage s) {
  return t.stage_cycles()[static_cast<size_t>(s)];
}

TEST(Timeline, TheHeadsForkAndJoinOnTheSlowerHead) {
  const GemmOp shared = gemm(GemmKind::forward, Net::critic, 8, 5, 30);
  const GemmOp q1[] = {gemm(GemmKind::forward, Net::critic, 8, 30, 20, 0),
                       gemm(GemmKind::forward, Net::critic, 8, 20, 1, 0)};
  const GemmOp q2[] = {gemm(GemmKind::forward, Net::critic, 8, 30, 64, 1),
                       gemm(GemmKind::forward, Net::critic, 8, 64, 1, 1)};
  const GemmOp after = gemm(GemmKind::forward, Net::actor, 8, 5, 7);
  for (const bool split : {false, true}) {
    FixedCosts port;
    Timeline t(port.targets, port.none, td3::OptimizerConfig{}, split,
               WeightUpdate::after_backprop);
    t.begin_stage(Stage::critic_fw);
    for (const GemmOp& g : {shared, q1[0], q1[1], q2[0], q2[1], after}) t.gemm(g);
    t.close_stage();
    const uint64_t head1 = cycles(q1[0]) + cycles(q1[1]), head2 = cycles(q2[0]) + cycles(q2[1]);
    const uint64_t heads = split ? std::max(head1, head2) : head1 + head2;
    EXPECT_EQ(stage(t, Stage::critic_fw), cycles(shared) + heads + cycles(after)) << split;
    EXPECT_EQ(t.now(), stage(t, Stage::critic_fw));
  }
}

// BP of a two-layer stack: gradient of layer 2 (g2), the delta below it (d2, the last read of
// layer 2's weights), gradient of layer 1 (g1, no delta below the first layer); then the WU stage.
TEST(Timeline, LayerwiseUpdateStepsEachLayerOnceBpIsDoneWithItsWeights) {
  const int64_t batch = 16;
  const GemmOp g2 = gemm(GemmKind::gradient, Net::actor, 40, batch, 3);  // layer 2: 40 → 3
  const GemmOp d2 = gemm(GemmKind::backward, Net::actor, batch, 3, 40);
  const GemmOp g1 = gemm(GemmKind::gradient, Net::actor, 11, batch, 40);  // layer 1: 11 → 40
  const int64_t p2 = 40 * 3 + 3, p1 = 11 * 40 + 40;
  const td3::OptimizerConfig rmsprop;
  const td3::FpOp all = td3::optimizer_op(rmsprop, Net::actor, p1 + p2);

  FixedCosts after_bp;
  Timeline whole(after_bp.targets, after_bp.none, rmsprop, false, WeightUpdate::after_backprop);
  FixedCosts per_layer;
  Timeline layerwise(per_layer.targets, per_layer.none, rmsprop, false, WeightUpdate::layerwise);
  for (Timeline* t : {&whole, &layerwise}) {
    t->begin_stage(Stage::actor_bp);
    for (const GemmOp& g : {g2, d2, g1}) t->gemm(g);
    t->close_stage();
    t->begin_stage(Stage::actor_wu);
    t->update(all);
    t->close_stage();
  }
  const uint64_t bp = cycles(g2) + cycles(d2) + cycles(g1);
  EXPECT_EQ(stage(whole, Stage::actor_bp), bp);
  EXPECT_EQ(stage(whole, Stage::actor_wu), static_cast<uint64_t>(p1 + p2));  // the WUU after BP
  EXPECT_EQ(stage(layerwise, Stage::actor_bp), bp);
  // Layer 2 goes to the WUU when d2 ends (g2 + d2); layer 1 when BP ends, or when the WUU is
  // done with layer 2, whichever is later; the WU stage waits for what is left.
  ASSERT_EQ(per_layer.wuu.size(), 2u);
  const uint64_t layer2_start = cycles(g2) + cycles(d2);
  const uint64_t layer1_start = std::max(bp, layer2_start + p2);
  EXPECT_EQ(per_layer.wuu[0].cycles, static_cast<uint64_t>(p2));
  EXPECT_EQ(per_layer.wuu[1].cycles, static_cast<uint64_t>(p1));
  EXPECT_EQ(stage(layerwise, Stage::actor_wu), layer1_start + p1 - bp);
  EXPECT_LT(stage(layerwise, Stage::actor_wu), stage(whole, Stage::actor_wu));
  // A WU stage that steps other parameters than the layers the WUU had during BP is refused, not
  // mistimed: here BP gave it layer 2 alone.
  layerwise.begin_stage(Stage::actor_bp);
  layerwise.gemm(g2);
  layerwise.gemm(d2);
  layerwise.close_stage();
  layerwise.begin_stage(Stage::actor_wu);
  EXPECT_THROW(layerwise.update(all), std::logic_error);
}

// results_die_after: the critic step's FW results live until critic_bp ends; the target
// networks' are dead when their own stage ends; the iteration's end drains the rest.
TEST(Timeline, TheIntermediateBufferHoldsEachResultUntilThePlanSaysItIsDead) {
  FixedCosts port;
  Timeline t(port.targets, port.none, td3::OptimizerConfig{}, false, WeightUpdate::after_backprop);
  auto held = [&] { return port.occupancy[static_cast<size_t>(index(Unit::intermediate_buffer))]; };
  const int64_t word = sizeof(float);
  t.begin_stage(Stage::target_critic_fw);
  t.gemm(gemm(GemmKind::forward, Net::critic_target, 8, 14, 32));
  EXPECT_EQ(held(), 8 * 32 * word);
  t.close_stage();
  EXPECT_EQ(held(), 0);  // dead once target_critic_fw ends
  t.begin_stage(Stage::critic_fw);
  t.gemm(gemm(GemmKind::forward, Net::critic, 8, 14, 32));
  t.close_stage();
  EXPECT_EQ(held(), 8 * 32 * word);  // BP needs them
  t.begin_stage(Stage::critic_bp);
  t.gemm(gemm(GemmKind::backward, Net::critic, 8, 1, 32));  // a delta: dead when BP ends
  EXPECT_EQ(held(), 2 * 8 * 32 * word);
  t.close_stage();
  EXPECT_EQ(held(), 0);
  t.begin_stage(Stage::sample);
  t.sample(td3::SampleOp{8, 100});  // the batch lives until the iteration ends
  t.close_stage();
  EXPECT_EQ(held(), 800);
  t.drain();
  EXPECT_EQ(held(), 0);
}

}  // namespace
}  // namespace td3sim::modules
