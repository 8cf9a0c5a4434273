// The td3sim command line. Every subcommand reads the run config through load_config(), so
// options such as --seed are just overrides of config keys and are validated in one place.
// Exit codes: 0 success, 2 bad input (command line, config, model files), 1 anything else.
#include <mujoco/mujoco.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <sysc/kernel/sc_externs.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <charconv>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <map>
#include <set>

#include "config/config.h"
#include "env_bridge/environment.h"
#include "experiments/calibrate.h"
#include "experiments/dse.h"
#include "experiments/report.h"
#include "experiments/slurm.h"
#include "experiments/sweep.h"
#include "io/files.h"
#include "io/run_dir.h"
#include "modules/report.h"
#include "modules/systolic_array_core.h"
#include "numerics/random.h"
#include "run/estimate.h"
#include "run/rollout.h"
#include "run/train.h"
#include "top/td3lite_top.h"

#include "cli/commands.h"
#include "cli/options.h"

namespace td3sim::cli {
namespace {

int run(int argc, char** argv) {
  CLI::App app{"td3sim: a cycle-approximate SystemC/TLM-2.0 simulator of the TD3lite accelerator"};
  app.require_subcommand(1);
  std::string log_level = "info";
  add_choice(app, "--log-level", log_level, {"trace", "debug", "info", "warn", "error", "off"},
             "how much to log");

  CLI::App* envs = app.add_subcommand("envs", "list the environments: dimensions, dt, model file");

  CLI::App* config_cmd = app.add_subcommand(
      "config", "print the effective, fully resolved config (every key) and exit");
  ConfigOptions config_options;
  config_options.add_to(*config_cmd);

  CLI::App* rollout_cmd = app.add_subcommand(
      "rollout",
      "play a fixed policy (no learning); per-episode return and length to stdout "
      "and rollout.csv");
  ConfigOptions rollout_options;
  bool force = false;
  rollout_options.add_to(*rollout_cmd);
  rollout_options.add_key(*rollout_cmd, "--policy", "rollout.policy",
                          "random (uniform in the action box), zero, or sine "
                          "(a_i(k) = 0.5 sin(0.01 k + i))");
  rollout_options.add_key(*rollout_cmd, "--episodes", "rollout.episodes", "episodes to play");
  rollout_options.add_key(*rollout_cmd, "--seed", "seed", "seed of every random stream");
  rollout_options.add_key(*rollout_cmd, "--reset-noise", "env.reset_noise_scale",
                          "reset noise scale (0: start exactly at the model's qpos0)");
  rollout_options.add_key(*rollout_cmd, "-o,--out", "out_dir",
                          "run directory (default runs/rollout_<env>_seed<seed>)");
  rollout_cmd->add_flag("--force", force, "overwrite results already in the run directory");

  CLI::App* run_cmd = app.add_subcommand(
      "run",
      "train a TD3 agent: metrics.csv, eval.csv, summary.json and checkpoints in the run "
      "directory");
  ConfigOptions run_options;
  std::string resume_dir;
  bool run_force = false;
  run_options.add_to(*run_cmd);
  run_options.add_key(*run_cmd, "--model", "run.model",
                      "systemc (through the modelled accelerator: FIPS, cycles, trace) or "
                      "functional (the golden agent alone)");
  run_options.add_key(*run_cmd, "--steps", "run.steps", "environment steps to train for");
  run_options.add_key(*run_cmd, "--episodes", "run.episodes",
                      "also stop after this many training episodes (0: steps only)");
  run_options.add_key(*run_cmd, "--seed", "seed", "seed of every random stream");
  run_options.add_key(*run_cmd, "-o,--out", "out_dir",
                      "run directory (default runs/run_<env>_seed<seed>)");
  run_cmd
      ->add_option("--resume", resume_dir,
                   "continue the run in DIR from its checkpoint, bit for bit (with --steps to "
                   "extend it)")
      ->type_name("DIR");
  run_cmd->add_flag("--force", run_force, "overwrite results already in the run directory");

  CLI::App* estimate_cmd = app.add_subcommand(
      "estimate",
      "FIPS and where every cycle goes, from N full iterations through the SystemC model "
      "after a short replay fill (no run directory)");
  ConfigOptions estimate_options;
  EstimateOptions estimate_run;
  estimate_run.iterations = 100;
  estimate_run.fill = -1;  // the batch size
  bool as_json = false;
  estimate_options.add_to(*estimate_cmd);
  add_integer(*estimate_cmd, "-n,--iterations", estimate_run.iterations, int64_t{1},
              int64_t{1000000000}, "full iterations to time");
  add_integer(*estimate_cmd, "--fill", estimate_run.fill, int64_t{0}, int64_t{1000000000},
              "random steps before them (default: the batch size)", false);
  add_integer(*estimate_cmd, "--cpu-iterations", estimate_run.cpu_iterations, int64_t{0},
              int64_t{1000000000},
              "full iterations of the fp32 golden agent to time for this CPU's baseline, per CPU "
              "second, with the conditions beside it (0: none, the default; 300 is a good number)");
  estimate_cmd->add_flag("--timing-only", estimate_run.timing_only,
                         "time the same schedule with no training math and no MuJoCo (the host "
                         "step takes env.host_step_us): the same cycles, FIPS, resources, power");
  add_choice(*estimate_cmd, "--engine", estimate_run.engine, {"systemc", "plain"},
             "systemc: the SystemC model; plain: the same units and schedule timed without the "
             "SystemC kernel (the same report, far faster; no trace)");
  estimate_options.add_key(*estimate_cmd, "--seed", "seed", "seed of every random stream");
  estimate_cmd->add_flag("--json", as_json, "print the whole report as JSON");
  estimate_cmd->add_option("--stats", estimate_run.stats_dir,
                           "also write stats.txt, stats.json and gemms.csv (and, with the SystemC "
                           "engine, hierarchy.json) into DIR");

  CLI::App* gemm_cmd = app.add_subcommand(
      "gemm", "cycles and utilisation of one (M x K) * (K x N) GEMM on the array");
  GemmOptions gemm;
  add_integer(*gemm_cmd, "--rows", gemm.rows, 1, 4096, "R: PE rows");
  add_integer(*gemm_cmd, "--cols", gemm.cols, 1, 4096, "C: PE columns");
  add_integer(*gemm_cmd, "--count", gemm.count, 1, 65536, "P: arrays");
  add_integer(*gemm_cmd, "--add-latency", gemm.add_latency, 1, 64,
              "cycles a PE takes to add into the partial sum (BFP 1; the fp32 PE's HLS adder 5)");
  add_integer(*gemm_cmd, "--mul-latency", gemm.mul_latency, 0, 64,
              "cycles from a PE's input to its product (BFP 0; the fp32 PE's HLS multiplier 4)");
  // heads: a property of whole iterations, not of one GEMM
  add_choice(*gemm_cmd, "--split", gemm.split, {"batch", "output", "tiles"},
             "how P arrays share the GEMM");
  add_integer(*gemm_cmd, "--m", gemm.m, int64_t{1}, int64_t{1} << 40, "M: rows of A (the batch)");
  add_integer(*gemm_cmd, "--k", gemm.k, int64_t{1}, int64_t{1} << 40, "K: the reduction");
  add_integer(*gemm_cmd, "--n", gemm.n, int64_t{1}, int64_t{1} << 40, "N: columns of B");
  add_number(*gemm_cmd, "--mhz", gemm.mhz, 1.0, 2000.0, "clock");
  gemm_cmd->add_flag("--double-buffer", gemm.double_buffer, "shadow weight registers");
  gemm_cmd->add_flag("--pipelined-folds", gemm.pipelined_folds,
                     "with --double-buffer: folds follow each other without draining the array");
  gemm_cmd->add_flag("--pe-level", gemm.pe_level,
                     "also run the clocked PE model on random BFP12 mantissas and check it");

  CLI::App* sweep_cmd = app.add_subcommand(
      "sweep",
      "run every (env, variant, seed) of a sweep file (configs/sweeps/), N at a time, or submit "
      "them to Slurm as one array job, or run one shard of them; rerun to resume");
  SweepOptions sweep;
  sweep_cmd->add_option("file", sweep.file, "sweep file (YAML)")->required();
  add_integer(*sweep_cmd, "-j,--jobs", sweep.jobs, 1, 256, "runs at a time");
  sweep_cmd->add_option("-o,--out", sweep.out, "where the runs go (default: the file's out)");
  sweep_cmd->add_option("--shard", sweep.shard,
                        "K/N: only the runs at positions K-1 mod N of the sweep (any launcher)");
  sweep_cmd->add_flag("--status", sweep.status,
                      "print each run's state (done, running, failed, stopped, pending) and, for "
                      "Slurm submissions, its array task; run nothing");
  add_choice(*sweep_cmd, "--backend", sweep.backend, {"local", "slurm"},
             "local: this machine, --jobs at a time; slurm: submit one array job (sbatch)");
  CLI::Option_group* slurm_group = sweep_cmd->add_option_group("Slurm (with --backend slurm)");
  std::vector<CLI::Option*> slurm_only = {
      slurm_group->add_option("--partition", sweep.slurm.partition, "sbatch --partition"),
      slurm_group->add_option("--time", sweep.slurm.time,
                              "sbatch --time of each array task (e.g. 4:00:00)"),
      slurm_group->add_option("--mem", sweep.slurm.mem, "sbatch --mem of each array task"),
      add_integer(*slurm_group, "--cpus-per-task", sweep.slurm.cpus_per_task, 1, 256,
                  "sbatch --cpus-per-task; a task runs this many of its runs at a time"),
      add_integer(*slurm_group, "--max-running", sweep.slurm.max_running, 1, 1000000,
                  "at most M array tasks at once (--array=...%M)", false),
      add_integer(*slurm_group, "--runs-per-task", sweep.slurm.runs_per_task, 1, 1000000,
                  "runs in one array task (batch short runs: Slurm starts ~2 tasks/s)"),
      add_integer(*slurm_group, "--signal-lead", sweep.slurm.signal_lead, 1, 65535,
                  "seconds before the time limit when a task checkpoints (--signal=B:TERM@S)"),
      add_integer(*slurm_group, "--sbatch-timeout", sweep.slurm.sbatch_timeout, 1, 3600,
                  "seconds sbatch may take to answer before the submission is given up"),
      slurm_group
          ->add_option("--sbatch-arg", sweep.slurm.sbatch_args,
                       "an extra sbatch argument, as it is (repeatable)")
          ->expected(1)
          ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll),
      slurm_group->add_flag("--dry-run", sweep.slurm.dry_run,
                            "print the batch script; write and submit nothing")};
  sweep_cmd
      ->add_option("--slurm-task", sweep.slurm_task,
                   "MANIFEST: run this array task's runs (what the batch script calls)")
      ->group("");  // the batch script's own option: hidden from --help

  CLI::App* report_cmd = app.add_subcommand(
      "report",
      "the paper's Tables I and II from the runs of sweeps (when RUNS is given) and Tables III "
      "and IV from the calibrated U50 designs through the model, beside the paper");
  std::string report_runs, report_out = "reports",
                           report_paper = default_config_dir() + "/paper/tables.yaml";
  int report_iterations = 8;  // as docs/calibration.md and its test
  double report_torch = 0;
  int report_torch_iterations = 0, report_cpu_iterations = 0;
  report_cmd->add_option("runs", report_runs, "directory of runs (e.g. runs/sweeps/reduced)");
  add_integer(*report_cmd, "-n,--iterations", report_iterations, 1, 100000,
              "full iterations per U50 estimate");
  add_number(*report_cmd, "--torch-its", report_torch, 0.0, 1e9,
             "the PyTorch peer's training iterations/s on this machine "
             "(bench/compare_torch.sh), for Table III's CPU baseline",
             false);
  add_integer(*report_cmd, "--cpu-iterations", report_cpu_iterations, 0, 1000000,
              "time this CPU's baseline for Table III: N full iterations of the fp32 golden agent, "
              "per CPU second (0: none, the default; 300 is a good number)");
  add_integer(*report_cmd, "--torch", report_torch_iterations, 1, 1000000,
              "measure the PyTorch peer now (bench/torch_td3.py, N timed iterations at 1 "
              "and 2 threads, python3-torch), for Table III's CPU baseline",
              false)
      ->excludes("--torch-its");
  report_cmd->add_option("-o,--out", report_out, "where the tables go")->capture_default_str();
  report_cmd->add_option("--paper", report_paper, "the paper's values")->capture_default_str();

  CLI::App* dse_cmd = app.add_subcommand(
      "dse",
      "design-space exploration (docs/dse.md): time the designs a search picks, keep the "
      "feasible ones, rank them by the objectives; designs.csv, pareto.csv, summary.md. Rerun to "
      "resume");
  std::string dse_file;
  DseCommandOptions dse;
  dse_cmd->add_option("file", dse_file, "DSE spec (configs/dse/*.yaml)")->required();
  add_integer(*dse_cmd, "-j,--jobs", dse.jobs, 1, 256, "designs timed at a time");
  dse_cmd->add_option("-o,--out", dse.out, "where <name>/ goes (default: the spec's out)");
  dse_cmd->add_option("--env", dse.env, "the robot (default: the spec's env)");
  dse_cmd->add_option("--set", dse.sets, "a config key for every design, after the spec's set:")
      ->type_name("KEY=VALUE");
  dse_cmd->add_flag("--fresh", dse.fresh,
                    "discard the record of an earlier run in the folder and time every design");

  CLI::App* calibrate_cmd = app.add_subcommand(
      "calibrate",
      "fit a calibration file's free parameters to the paper's Tables III and IV through the "
      "model; writes the designs' hardware configs, the residuals and a leave-one-design-out "
      "table");
  std::string calibrate_file;
  CalibrateOptions calibrate;
  calibrate_cmd->add_option("file", calibrate_file, "calibration file (configs/calibration/)")
      ->required();
  add_integer(*calibrate_cmd, "-j,--jobs", calibrate.jobs, 1, 256, "estimates at a time");
  calibrate_cmd->add_flag("--check", calibrate.check,
                          "fit nothing: check that the file's out folder holds what calibrate "
                          "writes from its calibration.json, cell for cell");
  bool no_loo = false;
  calibrate_cmd->add_flag("--no-leave-one-out", no_loo, "skip the leave-one-design-out fits");
  CalibrationOverrides calibrate_overrides;
  calibrate_cmd->add_option("--env", calibrate_overrides.env,
                            "fit on this environment instead of the file's env (configs/envs/)");
  calibrate_cmd->add_option("-o,--out", calibrate_overrides.out,
                            "write (or --check) this folder instead of the file's out");
  bool calibrate_in_place = false;
  calibrate_cmd
      ->add_flag("--in-place", calibrate_in_place,
                 "write the file's out folder even when it holds shipped configs (the shipped "
                 "u50.yaml's: configs/hw/u50); without it such a fit goes to "
                 "reports/calibration/NAME")
      ->excludes("--out");

  // Bad values of the options above throw ConfigError from here; CLI11's own errors (an unknown
  // option, a missing value) become one line too.
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return app.exit(e);
    std::string help = "td3sim";
    for (const CLI::App* sub : app.get_subcommands()) help += " " + sub->get_name();
    std::fprintf(stderr, "td3sim: error: %s (see %s --help)\n", printable(e.what(), 400).c_str(),
                 help.c_str());
    return 2;
  }

  spdlog::set_default_logger(spdlog::stderr_color_mt("td3sim"));
  spdlog::set_pattern("[%l] %v");
  spdlog::set_level(spdlog::level::from_str(log_level));
  modules::route_systemc_reports_to_spdlog();
  mju_user_warning = [](const char* msg) { spdlog::warn("MuJoCo: {}", msg); };

  if (envs->parsed()) return list_envs();
  if (config_cmd->parsed()) {
    std::fputs(to_yaml(config_options.load()).c_str(), stdout);
    return 0;
  }
  if (run_cmd->parsed()) return run_learning(run_options, resume_dir, run_force);
  if (estimate_cmd->parsed()) {
    return run_estimate(estimate_options, estimate_run, as_json);
  }
  if (gemm_cmd->parsed()) return run_gemm(gemm);
  if (sweep_cmd->parsed()) {
    for (const CLI::Option* o : slurm_only) {
      if (o->count() > 0 && sweep.backend != "slurm") {
        throw ConfigError(o->get_name() + ": a Slurm option (allowed with --backend slurm)");
      }
    }
    if (sweep.status && (sweep.backend == "slurm" || !sweep.slurm_task.empty())) {
      throw ConfigError(
          "--status: prints the state of a sweep's runs, whatever ran them "
          "(allowed: without --backend and --slurm-task)");
    }
    if (!sweep.slurm_task.empty() && sweep.backend == "slurm") {
      throw ConfigError(
          "--slurm-task: an array task runs its runs here (allowed: without "
          "--backend slurm)");
    }
    return run_sweep_command(sweep);
  }
  if (report_cmd->parsed())
    return run_report(report_runs, report_out, report_paper, report_iterations,
                      report_cpu_iterations, report_torch, report_torch_iterations);
  if (dse_cmd->parsed()) return run_dse_command(dse_file, dse);
  if (calibrate_cmd->parsed()) {
    calibrate.leave_one_out = !no_loo;
    return run_calibrate_command(calibrate_file, calibrate_overrides, calibrate,
                                 calibrate_in_place);
  }
  return run_rollout(rollout_options, force);
}

// One line on stderr (whatever the message holds) and the exit code.
int fail(const char* kind, const std::string& what, int code) {
  std::fprintf(stderr, "td3sim: %s: %s\n", kind, printable(what, std::string::npos).c_str());
  return code;
}

}  // namespace
}  // namespace td3sim::cli

// SystemC's entry point, called by sc_elab_and_sim.
int sc_main(int argc, char** argv) {
  using td3sim::cli::fail;
  try {
    return td3sim::cli::run(argc, argv);
  } catch (const td3sim::ConfigError& e) {
    return fail("error", e.what(), 2);
  } catch (const td3sim::env::EnvError& e) {
    return fail("error", e.what(), 2);
  } catch (const std::invalid_argument& e) {  // a module's parameters that cannot work
    return fail("error", e.what(), 2);
  } catch (const td3sim::RunDirInUse& e) {
    return fail("error", e.what(), 2);
  } catch (const td3sim::FileError& e) {  // the machine's fault (a full disk) or the path's
    if (e.machine_failure()) return fail("error", e.what(), 1);
    return fail("error",
                std::string(e.what()) +
                    " (allowed: a path td3sim can read and write, of the "
                    "kind it expects)",
                2);
  } catch (const std::filesystem::filesystem_error& e) {
    // A path that cannot be used (a file where a folder must be, too long, a loop of links) is
    // the input's fault; a disk that fails or is full is the machine's.
    const bool machine = td3sim::machine_errno(e.code().value());
    const std::string path = e.path1().empty() ? "" : td3sim::printable(e.path1().string(), 200);
    return fail("error",
                (path.empty() ? std::string() : "'" + path + "': ") + e.code().message() +
                    (machine ? "" : " (allowed: a path whose folders exist or can be created)"),
                machine ? 1 : 2);
  } catch (const std::bad_alloc&) {
    return fail("error", "out of memory (lower td3.replay_capacity, td3.hidden or td3.batch_size)",
                1);
  } catch (const std::exception& e) {
    return fail("internal error", e.what(), 1);
  }
}

// Our own main, so that SystemC's banner is off before the kernel starts.
int main(int argc, char** argv) {
  setenv("SYSTEMC_DISABLE_COPYRIGHT_MESSAGE", "1", 0);
  return sc_core::sc_elab_and_sim(argc, argv);
}
