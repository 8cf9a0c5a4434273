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

#include "env_bridge/environment.h"
#include "modules/report.h"
#include "modules/systolic_array_core.h"
#include "numerics/random.h"
#include "top/calibrate.h"
#include "top/config.h"
#include "top/dse.h"
#include "top/files.h"
#include "top/report.h"
#include "top/rollout.h"
#include "top/run_dir.h"
#include "top/slurm.h"
#include "top/sweep.h"
#include "top/train.h"

namespace td3sim {
namespace {

namespace fs = std::filesystem;

// The name an option's messages use: "-n,--iterations" is --iterations.
std::string option_name(const std::string& flags) {
  return flags.substr(flags.rfind(',') + 1);
}

// Options every config-driven command shares.
struct ConfigOptions {
  std::string config_path = default_config_path();
  std::string config_option = "--config";  // what named config_path, for messages
  std::string env;
  std::string variant;
  std::string hw;
  std::vector<std::string> sets;
  std::vector<Override> overrides;  // options that stand for config keys, in command-line order

  void add_to(CLI::App& cmd) {
    cmd.add_option("-c,--config", config_path, "run config (YAML); composes env/ and hw/ configs")
        ->capture_default_str();
    cmd.add_option("--env", env,
                   "environment, read from configs/envs/NAME.yaml (hopper, half_cheetah, "
                   "walker2d, ant, inverted_pendulum)");
    cmd.add_option("--variant", variant,
                   "agent variant, read from configs/td3/NAME.yaml (td3_ori, bfp12_ts1, ...)");
    cmd.add_option(
        "--hw", hw,
        "accelerator, read from configs/hw/NAME.yaml (u50/td3lite, u50/base, literal, ...)");
    cmd.add_option("--set", sets, "override any config key: --set env.max_episode_steps=200")
        ->type_name("KEY=VALUE");
  }

  // An option that is shorthand for one config key.
  void add_key(CLI::App& cmd, const std::string& flags, const std::string& key,
               const std::string& help) {
    const std::string name = option_name(flags);
    cmd.add_option_function<std::string>(
           flags,
           [this, name, key](const std::string& v) {
             overrides.push_back({key, v, name + " " + printable(v)});
           },
           help + " (config key " + key + ")")
        ->type_name("VALUE");
  }

  Config load() const {
    std::vector<Override> all = overrides;
    for (const std::string& s : sets) {
      const size_t eq = s.find('=');
      if (eq == std::string::npos || eq == 0) {
        throw ConfigError("--set " + printable(s) +
                          ": expected KEY=VALUE (for example env.name=ant)");
      }
      all.push_back({s.substr(0, eq), s.substr(eq + 1), "--set " + printable(s)});
    }
    if (const std::string problem = path_problem(config_path); !problem.empty()) {
      throw ConfigError(config_option + " " + printable(config_path, 40) + ": " + problem);
    }
    Includes includes;
    if (!env.empty()) includes.env = find_env_config(config_path, env, "--env");
    if (!variant.empty()) {
      includes.td3 =
          find_named_config(config_path, "td3", variant, "--variant " + printable(variant, 40));
    }
    if (!hw.empty()) {
      includes.hw = find_named_config(config_path, "hw", hw, "--hw " + printable(hw, 40));
    }
    return load_config(config_path, all, includes);
  }
};

// ---- options checked here, so that a bad value says what is wrong and what is allowed -------

// An integer option: "--rows 1.5: not an integer (allowed: 1 to 4096)".
template <class Int>
CLI::Option* add_integer(CLI::App& cmd, const std::string& flags, Int& target, Int lo, Int hi,
                         const std::string& help, bool show_default = true) {
  const std::string name = option_name(flags);
  CLI::Option* option = cmd.add_option_function<std::string>(
      flags,
      [&target, name, lo, hi](const std::string& text) {
        const std::string given = name + " " + printable(text, 40);
        const std::string allowed =
            " (allowed: " + std::to_string(lo) + " to " + std::to_string(hi) + ")";
        Int v{};
        const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
        if (end != text.data() + text.size() ||
            (ec != std::errc() && ec != std::errc::result_out_of_range)) {
          throw ConfigError(given + ": not an integer" + allowed);
        }
        if (ec == std::errc::result_out_of_range || v < lo || v > hi) {
          throw ConfigError(given + ": out of range" + allowed);
        }
        target = v;
      },
      help);
  option->type_name("INT");
  if (show_default) option->default_str(std::to_string(target));
  return option;
}

// A number option: "--mhz fast: not a number (allowed: 1 to 2000)".
CLI::Option* add_number(CLI::App& cmd, const std::string& flags, double& target, double lo,
                        double hi, const std::string& help, bool show_default = true) {
  const std::string name = option_name(flags);
  auto text_of = [](double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    return std::string(buf);
  };
  CLI::Option* option = cmd.add_option_function<std::string>(
      flags,
      [&target, name, lo, hi, text_of](const std::string& text) {
        const std::string given = name + " " + printable(text, 40);
        const std::string allowed = " (allowed: " + text_of(lo) + " to " + text_of(hi) + ")";
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(v)) {
          throw ConfigError(given + ": not a number" + allowed);
        }
        if (v < lo || v > hi) throw ConfigError(given + ": out of range" + allowed);
        target = v;
      },
      help);
  option->type_name("NUMBER");
  if (show_default) option->default_str(text_of(target));
  return option;
}

// An option that takes one of `allowed`: "--split diagonal: not a known value (allowed: ...)".
CLI::Option* add_choice(CLI::App& cmd, const std::string& flags, std::string& target,
                        const std::vector<std::string>& allowed, const std::string& help) {
  const std::string name = option_name(flags);
  std::string names;
  for (const std::string& a : allowed) names += (names.empty() ? "" : ", ") + a;
  CLI::Option* option = cmd.add_option_function<std::string>(
      flags,
      [&target, name, allowed, names](const std::string& text) {
        if (std::find(allowed.begin(), allowed.end(), text) == allowed.end()) {
          throw ConfigError(name + " " + printable(text, 40) +
                            ": not a known value (allowed: " + names + ")");
        }
        target = text;
      },
      help + " (" + names + ")");
  option->type_name("TEXT");
  option->default_str(target);
  return option;
}

std::atomic<bool> g_stop{false};

// What a finished run's summary.json says, in one line: its learning performance and, with the
// SystemC model, the accelerator's FIPS, power, FIPS/W and whether the design fits.
std::string summary_line(const std::string& run_dir) {
  nlohmann::json s = nlohmann::json::parse(read_file(run_dir + "/summary.json"));  // ours
  const nlohmann::json& lp = s["learning_performance"];
  char line[400];
  const int64_t evaluations = s.value("evaluations", int64_t{0});
  int n =
      std::snprintf(line, sizeof line, "learning performance %s (max over %lld evaluation%s)",
                    lp.is_number() ? std::to_string(std::lround(lp.get<double>())).c_str() : "none",
                    static_cast<long long>(evaluations), evaluations == 1 ? "" : "s");
  if (s.contains("accelerator")) {
    const nlohmann::json& a = s["accelerator"];
    const nlohmann::json& r = a["resources"];
    const std::string fits = r["fits"].get<bool>()
                                 ? "fits the " + r["device"].get<std::string>()
                                 : "DOES NOT FIT the " + r["device"].get<std::string>();
    std::snprintf(line + n, sizeof line - n, "; %.1f FIPS, %.2f W, %.1f FIPS/W; %s",
                  a["fips"].get<double>(), a["power"]["total_w"].get<double>(),
                  a["power"]["fips_per_w"].get<double>(), fits.c_str());
  }
  return line;
}

int run_learning(const ConfigOptions& options, const std::string& resume_dir, bool force) {
  Config config;
  RunDir dir;
  if (!resume_dir.empty()) {
    std::error_code ec;
    if (!fs::is_regular_file(fs::path(resume_dir) / "config.yaml", ec)) {
      throw ConfigError("--resume " + resume_dir +
                        ": not a run directory (allowed: a directory that `td3sim run` wrote, "
                        "with its config.yaml)");
    }
    for (const Override& o : options.overrides) {
      if (o.key_path == "out_dir") {
        throw ConfigError(o.source + ": --resume continues the run in " + resume_dir +
                          " (allowed: no --out with --resume; copy the directory to move it)");
      }
    }
    for (const std::string& s : options.sets) {
      if (s.rfind("out_dir=", 0) == 0) {
        throw ConfigError("--set " + printable(s) + ": --resume continues the run in " +
                          resume_dir + " (allowed: no out_dir with --resume)");
      }
    }
    dir = {resume_dir, std::make_unique<RunDirLock>(resume_dir)};
    // The run's own effective config, with this command line's overrides (e.g. --steps), which
    // may change its budget but not what it computes. The checkpoint is verified against it
    // before anything is written (config.yaml included).
    ConfigOptions stored = options, resumed = options;
    stored.config_path = resumed.config_path = (fs::path(resume_dir) / "config.yaml").string();
    stored.sets.clear();
    stored.overrides.clear();
    stored.env = stored.variant = stored.hw = "";
    config = resumed.load();
    config.out_dir = resume_dir;
    const Config before = stored.load();
    check_resume_config(before, config);
    // In the overlapped flow a checkpoint step is a fence, which moves the accelerator's
    // timeline: a resume at another period would not give the cycles of the run it continues.
    if (config.run.model == "systemc" && config.hw.flow == modules::Flow::overlapped &&
        config.run.checkpoint_every != before.run.checkpoint_every) {
      throw ConfigError("--resume: run.checkpoint_every " +
                        std::to_string(config.run.checkpoint_every) + " (the run has " +
                        std::to_string(before.run.checkpoint_every) +
                        "; allowed: the same in hw.flow overlapped, whose checkpoints are "
                        "fences that shape the accelerator's timeline)");
    }
    check_memory(config);
  } else {
    config = options.load();
    env::Environment::make(config.env);  // a bad model fails before any output
    check_memory(config);
    dir = prepare_run_dir(config, "run", force);
  }
  spdlog::info("run: env {}, model {}, {} steps, seed {}, run directory {}", config.env.name,
               config.run.model, config.run.steps, config.seed, dir.path);
  std::signal(SIGINT, [](int) { g_stop = true; });
  std::signal(SIGTERM, [](int) { g_stop = true; });
  // Past a file-size limit (ulimit -f) a write fails with EFBIG and the run exits 1 naming the
  // file, as on a full disk, rather than being killed by SIGXFSZ.
  std::signal(SIGXFSZ, SIG_IGN);
  TrainOptions train_options;
  train_options.resume = !resume_dir.empty();
  train_options.stop = &g_stop;
  const bool finished = train(config, dir.path, train_options);
  if (!finished) {
    std::printf("stopped; checkpoint in %s/checkpoint; resume with: td3sim run --resume %s\n",
                dir.path.c_str(), dir.path.c_str());
    return 130;
  }
  std::printf("finished; results in %s\n%s\n", dir.path.c_str(), summary_line(dir.path).c_str());
  return 0;
}

int list_envs() {
  std::printf("%-18s %5s %5s %8s %5s  %s\n", "name", "obs", "act", "dt (s)", "skip", "model");
  for (const std::string& name : env::env_names()) {
    env::EnvConfig config;
    config.name = name;
    const auto e = env::Environment::make(config);
    std::printf("%-18s %5d %5d %8.3f %5d  %s\n", name.c_str(), e->spec().obs_dim, e->spec().act_dim,
                e->dt(), e->spec().frame_skip, e->model_path().c_str());
  }
  return 0;
}

int run_rollout(const ConfigOptions& options, bool force) {
  const Config config = options.load();
  const auto env = env::Environment::make(config.env);  // a bad model fails before any output
  const RunDir dir = prepare_run_dir(config, "rollout", force);
  spdlog::info("rollout: env {}, policy {}, {} episodes, seed {}, run directory {}",
               config.env.name, config.rollout.policy, config.rollout.episodes, config.seed,
               dir.path);
  const std::vector<EpisodeResult> episodes = rollout(config, *env);
  double sum = 0.0;
  for (const EpisodeResult& r : episodes) {
    std::printf("episode %d: return %.3f, length %d%s\n", r.episode, r.episode_return, r.length,
                r.terminated ? ", terminated" : (r.truncated ? ", truncated" : ""));
    sum += r.episode_return;
  }
  std::printf("mean return %.3f over %zu episodes\n", sum / episodes.size(), episodes.size());
  const std::string csv = (fs::path(dir.path) / "rollout.csv").string();
  write_file_atomic(csv, rollout_csv(episodes));
  std::printf("wrote %s\n", csv.c_str());
  return 0;
}

int run_estimate(const ConfigOptions& options, EstimateOptions estimate_options, bool as_json) {
  const Config config = options.load();
  if (!estimate_options.timing_only) {
    env::Environment::make(config.env);  // a bad model fails before anything runs
  }
  if (estimate_options.fill < 0) estimate_options.fill = config.td3.batch_size;
  const int64_t iterations = estimate_options.iterations, fill = estimate_options.fill;
  const int64_t cpu_iterations = estimate_options.cpu_iterations;
  const nlohmann::json r = estimate(config, estimate_options);
  if (const std::string misfit = design_misfit(r["resources"]); !misfit.empty()) {
    spdlog::warn("estimate: {}", misfit);
  }
  if (as_json) {
    std::printf("%s\n", r.dump(2).c_str());
    return 0;
  }
  const modules::ArrayConfig& a = config.hw.array;
  std::printf(
      "estimate: %s, %d array(s) of %dx%d at %g MHz, %lld iterations after %lld fill "
      "steps%s\n",
      config.env.name.c_str(), a.count, a.shape.rows, a.shape.cols, config.hw.clock_mhz,
      static_cast<long long>(iterations), static_cast<long long>(fill),
      estimate_options.timing_only ? ", timing only" : "");
  std::printf("FIPS %.1f (%.1f us per full iteration)\n", r["fips"].get<double>(),
              r["seconds_per_iteration"].get<double>() * 1e6);
  const double total = r["cycles_per_iteration"]["total"];
  std::printf("%-14s %14s %12s %7s\n", "phase", "cycles/iter", "us/iter", "share");
  for (const auto& [name, cycles] : r["cycles_per_iteration"]["by_phase"].items()) {
    const double c = cycles.get<double>();
    std::printf("%-14s %14.1f %12.2f %6.1f%%\n", name.c_str(), c,
                r["seconds_per_iteration_by_phase"][name].get<double>() * 1e6,
                total > 0 ? 100.0 * c / total : 0.0);
  }
  if (r.contains("this_cpu")) {
    std::printf(
        "this CPU (td3sim's fp32 golden agent, TD3-ori, one thread, %lld timed iterations): %.1f "
        "FIPS; modelled speed-up %.2fx (the paper's TD3lite: 21x over its CPU's 123 FIPS, 8x over "
        "its GPU's 320)\n",
        static_cast<long long>(cpu_iterations), r["this_cpu"]["fips"].get<double>(),
        r["speedup_over_this_cpu"].get<double>());
  }
  const nlohmann::json& array = r["array"];
  std::printf(
      "array: %lld PEs, %.0f MACs per iteration; utilisation while busy %.1f%%; peak %.0f FIPS "
      "(every PE busy every cycle), reached %.1f%%\n",
      static_cast<long long>(array["pe_count"].get<int64_t>()),
      array["macs_per_iteration"].get<double>(),
      100.0 * array["utilisation_while_busy"].get<double>(), array["peak_fips"].get<double>(),
      100.0 * array["share_of_peak"].get<double>());
  const nlohmann::json& res = r["resources"];
  std::printf("resources on %s:", res["device"].get<std::string>().c_str());
  for (const char* k : {"ff", "lut", "bram36", "dsp", "uram"}) {
    std::printf("  %s %.0f (%.1f%%)", k, res["total"][k].get<double>(),
                100.0 * res["utilisation"][k].get<double>());
  }
  std::printf("%s\n", res["fits"].get<bool>() ? "" : "  -- DOES NOT FIT");
  const nlohmann::json& p = r["power"];
  std::printf("power %.2f W (static %.2f, dynamic %.2f), %.2f FIPS/W\n", p["total_w"].get<double>(),
              p["static_w"].get<double>(), p["dynamic_w"].get<double>(),
              p["fips_per_w"].get<double>());
  return 0;
}

struct GemmOptions {
  int rows = 16, cols = 16, count = 1;
  int64_t m = 256, k = 256, n = 256;
  bool pe_level = false, double_buffer = false, pipelined_folds = false;
  std::string split = "batch";
  double mhz = 160.0;
};

int run_gemm(const GemmOptions& g) {
  modules::ArrayConfig a;
  a.shape = {g.rows, g.cols, g.double_buffer, g.pipelined_folds};
  if (g.pipelined_folds && !g.double_buffer) {
    throw ConfigError(
        "--pipelined-folds: needs --double-buffer (the next tile waits in the shadow "
        "registers)");
  }
  a.count = g.count;
  a.split = g.split == "output"  ? modules::Split::output
            : g.split == "tiles" ? modules::Split::tiles
                                 : modules::Split::batch;
  const uint64_t cycles = modules::gemm_cycles(a, g.m, g.k, g.n);
  const double pes = static_cast<double>(g.count) * g.rows * g.cols;
  const double macs = static_cast<double>(g.m) * g.k * g.n;
  std::printf("gemm (%lld x %lld) * (%lld x %lld) on %d array(s) of %dx%d, %s split%s\n",
              static_cast<long long>(g.m), static_cast<long long>(g.k), static_cast<long long>(g.k),
              static_cast<long long>(g.n), g.count, g.rows, g.cols, g.split.c_str(),
              g.pipelined_folds ? ", double-buffered weights, pipelined folds"
              : g.double_buffer ? ", double-buffered weights"
                                : "");
  std::printf("cycles %llu (%.3f us at %g MHz), utilisation %.1f%%\n",
              static_cast<unsigned long long>(cycles), cycles / g.mhz, g.mhz,
              cycles ? 100.0 * macs / (pes * static_cast<double>(cycles)) : 0.0);
  if (!g.pe_level) return 0;
  if (g.count != 1) throw ConfigError("--pe-level: runs one array (allowed: --count 1)");
  if (macs > 1e9) throw ConfigError("--pe-level: at most 1e9 MACs (the clocked model is slow)");
  numerics::Rng rng(1);
  auto random = [&](int64_t r, int64_t c) {
    numerics::IntMatrix x(r, c);
    for (Eigen::Index i = 0; i < x.size(); ++i) {
      x.data()[i] = static_cast<int32_t>(rng.uniform(-2047, 2048));
    }
    return x;
  };
  const numerics::IntMatrix A = random(g.m, g.k), B = random(g.k, g.n);
  const modules::PeLevelResult r = modules::pe_level_gemm(a.shape, A, B);
  const bool exact = r.sums == A.cast<int64_t>() * B.cast<int64_t>();
  std::printf("pe_level: cycles %llu (%s the closed form), sums %s the exact product\n",
              static_cast<unsigned long long>(r.cycles), r.cycles == cycles ? "equal to" : "NOT",
              exact ? "equal" : "DIFFER FROM");
  return r.cycles == cycles && exact ? 0 : 1;
}

struct SweepOptions {
  std::string file, out, backend = "local", shard, slurm_task;
  int jobs = 1;
  bool status = false;
  SlurmOptions slurm;
};

// `td3sim sweep FILE --status`: each run's state from its directory and log, with Slurm's view
// of the array tasks that hold it when the sweep was submitted there.
int print_sweep_status(const SweepConfig& sweep, const std::vector<SweepRun>& runs) {
  const std::map<std::string, SlurmTaskView> slurm = slurm_view(sweep);
  std::map<RunState, int> count;
  std::string lines;
  for (const SweepRun& r : runs) {
    RunState state = run_state(sweep, r);
    const auto s = slurm.find(r.label());
    const SlurmTaskView* task = s == slurm.end() ? nullptr : &s->second;
    // A task that ended in error leaves failed the unfinished runs that did not stop cleanly
    // (a task whose runs checkpointed at a signal exits 130, FAILED to Slurm); one cancelled,
    // timed out or preempted leaves them as their files say (stopped with a checkpoint, or
    // pending). Slurm's word stands beside them either way.
    static const std::set<std::string> kFailed = {"BOOT_FAIL", "FAILED", "NODE_FAIL",
                                                  "OUT_OF_MEMORY"};
    if (task && (state == RunState::kStopped || state == RunState::kPending) &&
        kFailed.count(task->state) && last_exit_code(r) != 130) {
      state = RunState::kFailed;
    }
    ++count[state];
    if (state == RunState::kDone) continue;
    std::string line = std::string("  ") + to_string(state) + "  " + r.label();
    if (task)
      line += "  (slurm " + task->task + (task->state.empty() ? "" : " " + task->state) + ")";
    if (state == RunState::kRunning) {
      if (const std::string step = run_progress(r); !step.empty()) line += "  step " + step;
    }
    if (state == RunState::kFailed) {
      line += "; see " + r.log + (task ? " and " + task->log : "");
    }
    lines += line + "\n";
  }
  std::printf(
      "sweep %s: %zu runs: %d done, %d running, %d failed, %d stopped (resumable), "
      "%d pending; in %s\n%s",
      sweep.name.c_str(), runs.size(), count[RunState::kDone], count[RunState::kRunning],
      count[RunState::kFailed], count[RunState::kStopped], count[RunState::kPending],
      sweep.out.c_str(), lines.c_str());
  return 0;
}

int run_sweep_command(const SweepOptions& o) {
  SweepConfig sweep = load_sweep(o.file);
  if (!o.out.empty()) sweep.out = o.out;
  const bool slurm = o.backend == "slurm" || !o.slurm_task.empty();
  // What a batch script and its tasks see: absolute paths, wherever sbatch starts them.
  if (slurm) sweep.out = fs::absolute(sweep.out).lexically_normal().string();
  std::vector<SweepRun> runs = sweep_runs(sweep);
  if (!o.shard.empty()) runs = shard_of(runs, parse_shard(o.shard));
  if (o.status) return print_sweep_status(sweep, runs);
  const std::string self = fs::read_symlink("/proc/self/exe").string();
  if (o.backend == "slurm") {
    return submit_to_slurm(sweep, fs::absolute(o.file).lexically_normal().string(), runs, o.slurm,
                           self);
  }
  if (!o.slurm_task.empty()) {
    const char* id = std::getenv("SLURM_ARRAY_TASK_ID");
    int task = -1;
    const size_t length = id ? std::strlen(id) : 0;
    if (!id || std::from_chars(id, id + length, task).ptr != id + length || task < 0) {
      throw ConfigError("--slurm-task: SLURM_ARRAY_TASK_ID is " +
                        std::string(id ? "'" + printable(id, 40) + "'" : "not set") +
                        " (allowed: an array task's index, as Slurm sets it)");
    }
    runs = slurm_task_runs(sweep, o.slurm_task, task);
    const char* restarts = std::getenv("SLURM_RESTART_COUNT");
    std::printf("td3sim sweep %s: array task %s_%s%s, %zu runs\n", sweep.name.c_str(),
                std::getenv("SLURM_ARRAY_JOB_ID") ? std::getenv("SLURM_ARRAY_JOB_ID") : "?", id,
                restarts ? (std::string(", restart ") + restarts).c_str() : "", runs.size());
    std::fflush(stdout);
  }
  spdlog::info("sweep {}: {} runs of {} steps, {} at a time, in {}", sweep.name, runs.size(),
               sweep.steps, o.jobs, sweep.out);
  std::signal(SIGINT, [](int) { g_stop = true; });
  std::signal(SIGTERM, [](int) { g_stop = true; });
  const SweepResult r = run_sweep(sweep, runs, o.jobs, self, g_stop);
  std::printf(
      "sweep %s: %d finished now, %d already done, %d stopped, %d failed, %d in use elsewhere; "
      "runs in %s\n",
      sweep.name.c_str(), r.done, r.skipped, r.stopped, r.failed, r.busy, sweep.out.c_str());
  if (r.failed > 0) return 1;
  return r.stopped > 0 || r.busy > 0 || g_stop ? 130 : 0;
}

int run_report(const std::string& runs, const std::string& out, const std::string& paper,
               int iterations, double torch_its, int torch_iterations) {
  TorchPeer torch{torch_its, "bench/compare_torch.sh, given with --torch-its"};
  if (torch_iterations > 0) {
    torch = measure_torch_peer(default_config_dir() + "/../bench/torch_td3.py", torch_iterations);
  }
  if (!runs.empty()) {
    const ReportResult r = write_learning_report(runs, out, paper);
    std::printf("report: %d runs under %s\n", r.runs, runs.c_str());
    for (const std::string& f : r.written) std::printf("wrote %s\n", f.c_str());
  }
  const ReportResult h = write_hardware_report(
      out, paper, fs::read_symlink("/proc/self/exe").string(), iterations, torch);
  for (const std::string& f : h.written) std::printf("wrote %s\n", f.c_str());
  return 0;
}

int run_dse_command(const std::string& file) {
  const DseConfig dse = load_dse(file);
  const std::string csv = run_dse(dse, fs::read_symlink("/proc/self/exe").string());
  std::printf("wrote %s\n", csv.c_str());
  return 0;
}

int run_calibrate_command(const std::string& file, const CalibrationOverrides& overrides,
                          const CalibrateOptions& options) {
  const CalibrationConfig c = load_calibration(file, overrides);
  const CalibrateResult r =
      run_calibration(c, options, fs::read_symlink("/proc/self/exe").string());
  for (const std::string& f : r.written) std::printf("wrote %s\n", f.c_str());
  if (!options.check) return 0;
  for (const std::string& p : r.problems)
    std::fprintf(stderr, "calibrate --check: %s\n", p.c_str());
  if (!r.problems.empty()) return 1;
  std::printf("calibrate --check: %s holds what calibrate %s writes\n", c.out.c_str(),
              file.c_str());
  return 0;
}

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
  estimate_run.cpu_iterations = 300;
  bool as_json = false;
  estimate_options.add_to(*estimate_cmd);
  add_integer(*estimate_cmd, "-n,--iterations", estimate_run.iterations, int64_t{1},
              int64_t{1000000000}, "full iterations to time");
  add_integer(*estimate_cmd, "--fill", estimate_run.fill, int64_t{0}, int64_t{1000000000},
              "random steps before them (default: the batch size)", false);
  add_integer(*estimate_cmd, "--cpu-iterations", estimate_run.cpu_iterations, int64_t{0},
              int64_t{1000000000},
              "full iterations of the fp32 golden agent to time for this CPU's baseline (0: none; "
              "default 300, none with --timing-only)");
  estimate_cmd->add_flag("--timing-only", estimate_run.timing_only,
                         "time the same schedule with no training math and no MuJoCo (the host "
                         "step takes env.host_step_us): the same cycles, FIPS, resources, power");
  estimate_options.add_key(*estimate_cmd, "--seed", "seed", "seed of every random stream");
  estimate_cmd->add_flag("--json", as_json, "print the whole report as JSON");

  CLI::App* gemm_cmd = app.add_subcommand(
      "gemm", "cycles and utilisation of one (M x K) * (K x N) GEMM on the array");
  GemmOptions gemm;
  add_integer(*gemm_cmd, "--rows", gemm.rows, 1, 4096, "R: PE rows");
  add_integer(*gemm_cmd, "--cols", gemm.cols, 1, 4096, "C: PE columns");
  add_integer(*gemm_cmd, "--count", gemm.count, 1, 65536, "P: arrays");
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
  int report_torch_iterations = 0;
  report_cmd->add_option("runs", report_runs, "directory of runs (e.g. runs/sweeps/reduced)");
  add_integer(*report_cmd, "-n,--iterations", report_iterations, 1, 100000,
              "full iterations per U50 estimate");
  add_number(*report_cmd, "--torch-its", report_torch, 0.0, 1e9,
             "the PyTorch peer's training iterations/s on this machine "
             "(bench/compare_torch.sh), for Table III's CPU baseline",
             false);
  add_integer(*report_cmd, "--torch", report_torch_iterations, 1, 1000000,
              "measure the PyTorch peer now (bench/torch_td3.py, N timed iterations at 1 "
              "and 2 threads, python3-torch), for Table III's CPU baseline",
              false)
      ->excludes("--torch-its");
  report_cmd->add_option("-o,--out", report_out, "where the tables go")->capture_default_str();
  report_cmd->add_option("--paper", report_paper, "the paper's values")->capture_default_str();

  CLI::App* dse_cmd = app.add_subcommand(
      "dse",
      "design-space exploration: an estimate per grid point; FIPS, power, resources, "
      "Pareto front to CSV");
  std::string dse_file;
  dse_cmd->add_option("file", dse_file, "DSE file (configs/sweeps/dse_*.yaml)")->required();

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
    if (estimate_run.timing_only && estimate_cmd->get_option("--cpu-iterations")->count() == 0) {
      estimate_run.cpu_iterations = 0;
    }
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
    return run_report(report_runs, report_out, report_paper, report_iterations, report_torch,
                      report_torch_iterations);
  if (dse_cmd->parsed()) return run_dse_command(dse_file);
  if (calibrate_cmd->parsed()) {
    calibrate.leave_one_out = !no_loo;
    return run_calibrate_command(calibrate_file, calibrate_overrides, calibrate);
  }
  return run_rollout(rollout_options, force);
}

// One line on stderr (whatever the message holds) and the exit code.
int fail(const char* kind, const std::string& what, int code) {
  std::fprintf(stderr, "td3sim: %s: %s\n", kind, printable(what, std::string::npos).c_str());
  return code;
}

}  // namespace
}  // namespace td3sim

// SystemC's entry point, called by sc_elab_and_sim.
int sc_main(int argc, char** argv) {
  using td3sim::fail;
  try {
    return td3sim::run(argc, argv);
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
