#pragma once
// `td3sim estimate` and this machine's CPU baseline: a short fill and a few full iterations
// through the SystemC model (or the golden agent alone), reported, with no run directory.

#include <atomic>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "config/config.h"

namespace td3sim {

struct EstimateOptions {
  int64_t iterations = 20;     // full iterations that train, after
  int64_t fill = 1000;         // random start steps into the replay buffer
  int64_t cpu_iterations = 0;  // > 0: this machine's baseline too (cpu_baseline)
  bool timing_only = false;    // no math and no MuJoCo: the same schedule, timed
  // systemc: the SystemC model; plain: the same models timed by the plain engine
  // (accelerator/engine.h), with no SystemC kernel and no trace.
  std::string engine = "systemc";
  // Set (by a signal handler): the estimate stops between two steps and throws EstimateStopped.
  const std::atomic<bool>* stop = nullptr;
  // Not empty: the report's stats files go there too (write_stats); the report's `stats_files`
  // lists them.
  std::string stats_dir;
};

// stats.txt, stats.json and gemms.csv of an accelerator report (accelerator/stats.h), and
// hierarchy.json when `hierarchy` is not null (the SystemC model's), into `dir` (made when
// missing); returns the files written.
std::vector<std::string> write_stats(const std::string& dir, const nlohmann::json& report,
                                     const nlohmann::json& hierarchy);

// An estimate stopped by EstimateOptions::stop; it has no result.
class EstimateStopped : public std::runtime_error {
 public:
  EstimateStopped() : std::runtime_error("estimate: stopped") {}
};

// `td3sim estimate`: `fill` random steps into the replay buffer, then `iterations` full
// iterations through the SystemC model; returns the accelerator's report over those iterations
// (FIPS, time by phase and by unit, resources, power). In full, the golden agent learns as in a
// run and MuJoCo steps; timing only, the controller times the programs td3/program.h derives
// from the config and the host charges env.host_step_us per step: the same cycles, FIPS,
// resources and power (tests/cli/timing_only_test.cc), with no training math at all. With
// cpu_iterations > 0 it adds this machine's baseline and the modelled speed-up over it. The plain
// engine gives the same report (tests/cli/engine_test.cc) but for a trace. Writes nothing except
// a trace when config.trace asks for one.
nlohmann::json estimate(const Config& config, const EstimateOptions& options);

// This machine's FIPS for the paper's CPU baseline: td3sim's golden agent in fp32 with separate
// critics (TD3-ori), one thread, on the config's robot and batch: `fill` random steps, then
// `iterations` timed full iterations (decide, MuJoCo step, store, train). The FIPS is per second
// of this thread's CPU time, which the machine's load changes far less than the wall clock; the
// JSON keeps the conditions beside it: {fips, wall_fips, iterations, cpu_seconds, wall_seconds,
// threads, cpu (the processor's model name), load_average (1 minute, at the start),
// measured_at (UTC), what}.
nlohmann::json cpu_baseline(const Config& config, int64_t fill, int64_t iterations);

}  // namespace td3sim
