#pragma once
// The td3sim subcommands behind the command line (main.cc parses it): each returns its exit code
// and throws on bad input (main.cc turns that into one line and exit 2).

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "cli/options.h"
#include "experiments/calibrate.h"
#include "experiments/slurm.h"
#include "run/estimate.h"

namespace td3sim::cli {

// Set by SIGINT and SIGTERM: a run checkpoints and returns.
extern std::atomic<bool> g_stop;

// `td3sim run`: a new run, or --resume DIR; prints its summary line.
int run_learning(const ConfigOptions& options, const std::string& resume_dir, bool force);
// `td3sim envs`.
int list_envs();
// `td3sim rollout`.
int run_rollout(const ConfigOptions& options, bool force);
// `td3sim estimate`.
int run_estimate(const ConfigOptions& options, EstimateOptions estimate_options, bool as_json);

struct GemmOptions {
  int rows = 16, cols = 16, count = 1;
  int add_latency = 1, mul_latency = 0;  // the PE's pipeline (BFP's one-cycle multiply-add)
  int64_t m = 256, k = 256, n = 256;
  bool pe_level = false, double_buffer = false, pipelined_folds = false;
  std::string split = "batch";
  double mhz = 160.0;
};
// `td3sim gemm`: one GEMM's cycles on the array, closed form against the PE-level model.
int run_gemm(const GemmOptions& g);

struct SweepOptions {
  std::string file, out, backend = "local", shard, slurm_task;
  int jobs = 1;
  bool status = false;
  SlurmOptions slurm;
};
// `td3sim sweep`: a sweep's runs (local or Slurm), or their --status.
int run_sweep_command(const SweepOptions& o);
// `td3sim dse FILE`.
struct DseCommandOptions {
  int jobs = 1;
  std::string out, env;
  std::vector<std::string> sets;  // --set KEY=VALUE
  bool fresh = false;
};
// `td3sim dse FILE`: exit 0; 2 when no design meets the constraints; 130 when stopped.
int run_dse_command(const std::string& file, const DseCommandOptions& options);
// `td3sim report`: the learning report of a sweep's runs and the hardware report.
int run_report(const std::string& runs, const std::string& out, const std::string& paper,
               int iterations, int cpu_iterations, double torch_its, int torch_iterations);
// `td3sim calibrate FILE [--check]`.
int run_calibrate_command(const std::string& file, const CalibrationOverrides& overrides,
                          const CalibrateOptions& options, bool in_place);

}  // namespace td3sim::cli
