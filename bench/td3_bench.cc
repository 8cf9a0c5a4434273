// Full TD3 training iterations per second at batch 256 (Google Benchmark): the golden agent for
// the Hopper (11/3) and Ant (111/8) dimensions, fp32 (TD3-ori) and BFP12-TS1 (TD3lite), on
// random replay data. bench/compare_torch.sh runs it beside the PyTorch peer and prints ratios.
#include <benchmark/benchmark.h>

#include "td3/agent.h"

namespace {

using td3sim::td3::Agent;
using td3sim::td3::Td3Config;

Td3Config variant(bool lite, int threads) {
  Td3Config c;
  c.replay_capacity = 100000;
  c.threads = threads;
  if (lite) {
    c.critic = {td3sim::td3::Topology::ts, 1, 300, 256};
    td3sim::numerics::NumberFormat bfp12;
    bfp12.kind = td3sim::numerics::Kind::bfp;
    bfp12.mantissa_bits = 12;
    c.numerics.forward = c.numerics.backward = c.numerics.gradient = bfp12;
  }
  return c;
}

void BM_TrainIteration(benchmark::State& state) {
  const int obs = static_cast<int>(state.range(0)), act = static_cast<int>(state.range(1));
  const bool lite = state.range(2) != 0;
  Agent agent(variant(lite, static_cast<int>(state.range(3))), obs, act, 1.0f, 1);
  td3sim::numerics::Rng rng(2);
  std::vector<float> s(obs), a(act), s2(obs);
  for (int t = 0; t < 10000; ++t) {
    for (float& v : s) v = static_cast<float>(rng.uniform(-1, 1));
    for (float& v : a) v = static_cast<float>(rng.uniform(-1, 1));
    for (float& v : s2) v = static_cast<float>(rng.uniform(-1, 1));
    agent.store(s, a, static_cast<float>(rng.uniform(-1, 1)), s2, t % 50 == 0);
  }
  for (auto _ : state) benchmark::DoNotOptimize(agent.train());
  state.counters["iterations/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

// obs, act, BFP12-TS1, td3.threads (2: the twin critics' heads at once)
BENCHMARK(BM_TrainIteration)
    ->ArgNames({"obs", "act", "td3lite", "threads"})
    ->ArgsProduct({{11}, {3}, {0, 1}, {1, 2}})
    ->ArgsProduct({{111}, {8}, {0, 1}, {1, 2}})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->MinTime(3.0);

}  // namespace

BENCHMARK_MAIN();
