// Full TD3 training iterations per second at batch 256 (Google Benchmark): the golden agent for
// the Hopper (11/3) and Ant (111/8) dimensions, as TD3-ori (fp32), TD3lite (BFP12-TS1) and BFP24,
// on random replay data; and one core's fp32 FMA peak, which the iterations' GEMM rates are
// given as a share of. bench/compare_torch.sh runs it beside the PyTorch peer and prints ratios.
//
// Counters: iterations/s (per CPU second), GFLOP/s (2 per multiply-accumulate of the GEMMs the
// CPU computes, per CPU second), and for BM_CoreFmaPeak the peak in GFLOP/s.
#include <benchmark/benchmark.h>

#include <variant>

#include "td3/agent.h"
#include "td3/program.h"

namespace {

using td3sim::td3::Agent;
using td3sim::td3::Td3Config;

enum Variant { kTd3Ori, kTd3Lite, kBfp24 };

Td3Config variant(int v, int threads) {
  Td3Config c;
  c.replay_capacity = 100000;
  c.threads = threads;
  td3sim::numerics::NumberFormat bfp;
  bfp.kind = td3sim::numerics::Kind::bfp;
  if (v == kTd3Lite) {
    c.critic = {td3sim::td3::Topology::ts, 1, 300, 256};
    bfp.mantissa_bits = 12;
  }
  if (v != kTd3Ori) c.numerics.forward = c.numerics.backward = c.numerics.gradient = bfp;
  return c;
}

void fill_replay(Agent& agent, int obs, int act) {
  td3sim::numerics::Rng rng(2);
  std::vector<float> s(obs), a(act), s2(obs);
  for (int t = 0; t < 10000; ++t) {
    for (float& v : s) v = static_cast<float>(rng.uniform(-1, 1));
    for (float& v : a) v = static_cast<float>(rng.uniform(-1, 1));
    for (float& v : s2) v = static_cast<float>(rng.uniform(-1, 1));
    agent.store(s, a, static_cast<float>(rng.uniform(-1, 1)), s2, t % 50 == 0);
  }
}

// Multiply-accumulates per iteration, averaged over a policy-delay cycle (critic-only iterations
// and one with the actor step). A TS op carries only its active rows and columns (the hardware's
// work), but the CPU computes the full products and zeroes the unselected nodes after, so TS is
// counted as HS of the same shape, whose ops are those full products.
double macs_per_iteration(int v, int obs, int act) {
  Td3Config c = variant(v, 1);
  if (c.critic.topology == td3sim::td3::Topology::ts) c.critic.topology = td3sim::td3::Topology::hs;
  double macs = 0;  // over one policy-delay cycle, from the program (td3/program.h)
  for (int i = 1; i <= c.policy_delay; ++i) {
    for (const td3sim::td3::Op& op :
         td3sim::td3::training_program(c, obs, act, i == c.policy_delay)) {
      if (const auto* g = std::get_if<td3sim::td3::GemmOp>(&op)) {
        macs += static_cast<double>(g->m) * static_cast<double>(g->k) * static_cast<double>(g->n);
      }
    }
  }
  return macs / c.policy_delay;
}

void BM_TrainIteration(benchmark::State& state) {
  const int obs = static_cast<int>(state.range(0)), act = static_cast<int>(state.range(1));
  const int v = static_cast<int>(state.range(2));
  Agent agent(variant(v, static_cast<int>(state.range(3))), obs, act, 1.0f, 1);
  fill_replay(agent, obs, act);
  for (auto _ : state) benchmark::DoNotOptimize(agent.train());
  const auto iterations = static_cast<double>(state.iterations());
  state.counters["iterations/s"] = benchmark::Counter(iterations, benchmark::Counter::kIsRate);
  state.counters["GFLOP/s"] = benchmark::Counter(
      2e-9 * macs_per_iteration(v, obs, act) * iterations, benchmark::Counter::kIsRate);
}

// obs, act, variant (0: TD3-ori fp32, 1: TD3lite BFP12-TS1, 2: BFP24), td3.threads (2: the twin
// critics' heads at once)
BENCHMARK(BM_TrainIteration)
    ->ArgNames({"obs", "act", "variant", "threads"})
    ->ArgsProduct({{11}, {3}, {kTd3Ori, kTd3Lite, kBfp24}, {1, 2}})
    ->ArgsProduct({{111}, {8}, {kTd3Ori, kTd3Lite, kBfp24}, {1, 2}})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->MinTime(3.0);

// One core's fp32 FMA throughput: 12 independent chains of the widest FMA this build has, enough
// to cover its latency on two pipes. 2 flops per FMA lane.
void BM_CoreFmaPeak(benchmark::State& state) {
#if defined(__AVX512F__)
#define TD3SIM_FMA(r) "vfmadd231ps %%zmm14, %%zmm15, %%zmm" #r "\n"
  constexpr double kLanes = 16;
#elif defined(__FMA__)
#define TD3SIM_FMA(r) "vfmadd231ps %%ymm14, %%ymm15, %%ymm" #r "\n"
  constexpr double kLanes = 8;
#endif
#ifdef TD3SIM_FMA
  constexpr int kRepeats = 1000;
  for (auto _ : state) {
    for (int i = 0; i < kRepeats; ++i) {
      __asm__ volatile(TD3SIM_FMA(0) TD3SIM_FMA(1) TD3SIM_FMA(2) TD3SIM_FMA(3) TD3SIM_FMA(4)
                           TD3SIM_FMA(5) TD3SIM_FMA(6) TD3SIM_FMA(7) TD3SIM_FMA(8) TD3SIM_FMA(9)
                               TD3SIM_FMA(10) TD3SIM_FMA(11)
                       :
                       :
                       : "xmm0", "xmm1", "xmm2", "xmm3", "xmm4", "xmm5", "xmm6", "xmm7", "xmm8",
                         "xmm9", "xmm10", "xmm11");
    }
  }
  state.counters["GFLOP/s"] =
      benchmark::Counter(2e-9 * kLanes * 12 * kRepeats * static_cast<double>(state.iterations()),
                         benchmark::Counter::kIsRate);
#undef TD3SIM_FMA
#else
  state.SkipWithError("no FMA in this build");
#endif
}
BENCHMARK(BM_CoreFmaPeak)->MinTime(0.5);

}  // namespace

BENCHMARK_MAIN();
