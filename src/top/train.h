#pragma once
// `td3sim run`: the host loop of Algorithm 1 around the golden agent, with
// evaluation, per-episode metrics, checkpoints and bit-exact resume.
//
// Per environment step t (0-based): a_t is uniform while t < start_steps, else π(s_t) plus
// exploration noise; the env steps; (s, a, r, s', terminated) goes to the replay buffer; when
// t >= start_steps one training iteration runs. Episodes reset on terminated or truncated.
// The deterministic policy is evaluated at step 0 and every eval_every steps, on an env reset
// with seed + 100 each time, so every evaluation sees the same start states.
//
// Run directory: config.yaml, metrics.csv (one row per episode), eval.csv (one row per
// evaluation), summary.json, checkpoint/ (manifest.json + .npy files); with --model systemc
// also cycles.csv (the time of every cycles_every-th training iteration by phase) and the
// accelerator's report in summary.json. metrics.csv and eval.csv
// hold no wall-clock values, so equal runs give equal files.

#include <atomic>
#include <nlohmann/json.hpp>
#include <string>

#include "top/config.h"

namespace td3sim {

struct TrainOptions {
  bool resume = false;                      // continue from run_dir/checkpoint
  const std::atomic<bool>* stop = nullptr;  // set by SIGINT/SIGTERM: checkpoint and return
};

// Refuses (ConfigError) a config whose agent needs more memory than this machine has available
// now (MemAvailable), naming the key to lower. estimate() calls it first; `td3sim run` calls it
// before it creates the run directory.
void check_memory(const Config& config);

// Returns true when the run reached config.run.steps, false when it was stopped.
bool train(const Config& config, const std::string& run_dir, const TrainOptions& options);

struct EstimateOptions {
  int64_t iterations = 20;     // full iterations that train, after
  int64_t fill = 1000;         // random start steps into the replay buffer
  int64_t cpu_iterations = 0;  // > 0: this machine's baseline too (cpu_baseline_fips)
  bool timing_only = false;    // no math and no MuJoCo: the same schedule, timed
};

// `td3sim estimate`: `fill` random steps into the replay buffer, then `iterations` full
// iterations through the SystemC model; returns the accelerator's report over those iterations
// (FIPS, time by phase and by unit, resources, power). In full, the golden agent learns as in a
// run and MuJoCo steps; timing only, the controller times the programs td3/program.h derives
// from the config and the host charges env.host_step_us per step: the same cycles, FIPS,
// resources and power (tests/cli/timing_only_test.cc), with no training math at all. With
// cpu_iterations > 0 it adds this machine's baseline and the modelled speed-up over it. Writes
// nothing except a trace when config.trace asks for one.
nlohmann::json estimate(const Config& config, const EstimateOptions& options);

// This machine's FIPS for the paper's CPU baseline: td3sim's golden agent in fp32 with separate
// critics (TD3-ori), one thread, on the config's robot and batch: `fill` random steps, then
// `iterations` timed full iterations (decide, MuJoCo step, store, train), wall clock.
double cpu_baseline_fips(const Config& config, int64_t fill, int64_t iterations);

// "the design does not fit the <device>: lut 319% of its capacity" for the accelerator's
// resources (its report's "resources") when they do not fit; "" when they do.
std::string design_misfit(const nlohmann::json& resources);

}  // namespace td3sim
