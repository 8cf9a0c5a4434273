// The plain engine's speed (Google Benchmark): one design's estimate per iteration, as the
// design-space exploration evaluates it: `td3sim estimate --timing-only --engine plain` in
// process (the config composed once, then the timing-only datapath, the units' models, the
// sequencer and the host loop for `fill` random steps and `iterations` training iterations, and
// the report), on Hopper, for the shipped U50 designs. Its `designs/s` counter divides by CPU
// time; bench/README.md gives the figures, beside the SystemC model's (bench/timing_only.sh).
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "config/config.h"
#include "config/dse_spec.h"
#include "experiments/dse_design.h"
#include "run/estimate.h"

namespace {

const char* const kDesigns[] = {"td3_ori", "ts1", "bfp24", "bfp12", "td3lite"};
const char* const kVariants[] = {"td3_ori", "ts1", "bfp24", "bfp12", "bfp12_ts1"};

td3sim::Config design(int d) {
  const std::string root = TD3SIM_CONFIGS;
  td3sim::Includes includes;
  includes.env = root + "/envs/hopper.yaml";
  includes.hw = root + "/hw/u50/" + kDesigns[d] + ".yaml";
  includes.td3 = root + "/td3/" + kVariants[d] + ".yaml";
  return td3sim::load_config(root + "/default.yaml", {}, includes);
}

void BM_PlainEngineEstimate(benchmark::State& state) {
  const td3sim::Config config = design(static_cast<int>(state.range(0)));
  td3sim::EstimateOptions options;
  options.timing_only = true;
  options.engine = "plain";
  options.fill = state.range(1);
  options.iterations = state.range(2);
  double fips = 0;
  for (auto _ : state) {
    const nlohmann::json r = td3sim::estimate(config, options);
    fips = r["fips"].get<double>();
    benchmark::ClobberMemory();  // (benchmark::DoNotOptimize(fips) corrupted it with this GCC)
  }
  state.SetLabel(std::string(kDesigns[state.range(0)]) + " fips=" + std::to_string(fips));
  state.counters["designs/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
// fill 256 (the batch) and 20 training iterations (bench/timing_only.sh's), and the shortest
// steady window: 3 iterations (the pipeline's fill, then one period at policy_delay 2).
BENCHMARK(BM_PlainEngineEstimate)
    ->ArgsProduct({{0, 1, 2, 3, 4}, {256}, {20, 3}})
    ->ArgNames({"design", "fill", "iterations"})
    ->MeasureProcessCPUTime()
    ->Unit(benchmark::kMicrosecond);

// `td3sim dse`'s cost per design, end to end but for the files: the design's config loaded from
// the spec's composed base with its parameters' overrides, checked, timed by the plain engine and
// its quantities taken from the report. The designs cycle through configs/dse/seven.yaml's
// 5,760 (seven parameters of TD3lite's design on Hopper), at `iterations` timed iterations each.
void BM_DseDesign(benchmark::State& state) {
  const std::string root = TD3SIM_CONFIGS;
  td3sim::DseSpec spec = td3sim::load_dse_spec(
      root + "/dse/seven.yaml", {}, td3sim::dse_quantity_names(), td3sim::dse_quantity_names(true));
  spec.iterations = state.range(0);
  const td3sim::LearningResults learning;
  td3sim::Evaluator evaluator(spec, learning);
  const td3sim::DesignSpace space(spec.parameters);
  uint64_t next = 0;
  int64_t valid = 0;
  for (auto _ : state) {
    const td3sim::DesignResult r = evaluator.evaluate(space.at(next));
    next = (next + 997) % space.size();  // a stride prime to the space: every design in turn
    valid += r.valid;
    benchmark::ClobberMemory();
  }
  state.SetLabel("seven.yaml, " + std::to_string(valid) + " valid");
  state.counters["designs/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_DseDesign)
    ->Arg(8)
    ->Arg(20)
    ->ArgName("iterations")
    ->MeasureProcessCPUTime()
    ->Unit(benchmark::kMicrosecond);

}  // namespace

// td3sim_run links SystemC (for the SystemC engine), whose library wants an sc_main; the plain
// engine never starts the kernel.
extern "C" int sc_main(int, char**) {
  return 0;
}

BENCHMARK_MAIN();
