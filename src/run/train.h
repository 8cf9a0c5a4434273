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
// also cycles.csv (every cycles_every-th training iteration's own time by phase), the
// accelerator's report in summary.json, and the same report as stats.txt / stats.json,
// gemms.csv and hierarchy.json (accelerator/stats.h). metrics.csv and eval.csv
// hold no wall-clock values, so equal runs give equal files.

#include <atomic>
#include <string>

#include "config/config.h"

namespace td3sim {

struct TrainOptions {
  bool resume = false;                      // continue from run_dir/checkpoint
  const std::atomic<bool>* stop = nullptr;  // set by SIGINT/SIGTERM: checkpoint and return
};

// Refuses (ConfigError) a config whose agent needs more memory than this machine has available
// now (MemAvailable), naming the key to lower. estimate() calls it first; `td3sim run` calls it
// before it creates the run directory.
void check_memory(const Config& config);

// ConfigError when the trace's window starts at or after `steps` (named `what`): it would be
// empty.
void check_trace_window(const modules::TraceConfig& trace, int64_t steps, const char* what);
// Where a trace went, in a line: the VCD, then how to open it in GTKWave and in Perfetto.
std::string trace_note(const std::vector<std::string>& files);

// Returns true when the run reached config.run.steps, false when it was stopped.
bool train(const Config& config, const std::string& run_dir, const TrainOptions& options);

}  // namespace td3sim
