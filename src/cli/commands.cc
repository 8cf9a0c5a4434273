// The td3sim command line. Every subcommand reads the run config through load_config(), so
// options such as --seed are just overrides of config keys and are validated in one place.
// Exit codes: 0 success, 2 bad input (command line, config, model files), 1 anything else.
#include <mujoco/mujoco.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <sysc/kernel/sc_externs.h>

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

#include "accelerator/accelerator.h"
#include "config/config.h"
#include "config/dse_spec.h"
#include "env_bridge/environment.h"
#include "experiments/calibrate.h"
#include "experiments/dse.h"
#include "experiments/dse_design.h"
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

namespace td3sim::cli {

namespace fs = std::filesystem;

std::atomic<bool> g_stop{false};

namespace {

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

}  // namespace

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
    if (const std::string note = options.design_note(); !note.empty()) {
      spdlog::info("run: {}", note);
    }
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
  if (const std::string note = options.design_note(); !note.empty()) {
    spdlog::info("estimate: {}", note);
  }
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
  if (const std::string refusal = r["clock"]["refusal"]; !refusal.empty()) {
    spdlog::warn("estimate: {}", refusal);
  }
  if (const nlohmann::json& w = r["fips_window"]; !w["steady"].get<bool>()) {
    const int period = w["period"];
    spdlog::warn(
        "estimate: -n {} holds no steady period (the first iteration refills the pipeline, then "
        "td3.policy_delay = {} iterations make one): FIPS and power are over all {} iterations "
        "and move with -n; give -n {} or more",
        iterations, period, iterations, period + 1);
  }
  if (r.contains("trace_files")) {
    spdlog::info("estimate: {}", trace_note(r["trace_files"].get<std::vector<std::string>>()));
  }
  if (as_json) {
    std::printf("%s\n", r.dump(2).c_str());
    return 0;
  }
  const modules::ArrayConfig& a = config.hw.array;
  std::printf(
      "estimate: %s, %d array(s) of %dx%d at %g MHz, %lld iterations after %lld fill "
      "steps%s\n",
      config.env.name.c_str(), a.count, a.shape.rows, a.shape.cols, r["clock_mhz"].get<double>(),
      static_cast<long long>(iterations), static_cast<long long>(fill),
      estimate_options.timing_only ? ", timing only" : "");
  std::printf("clock: %s\n", r["clock"]["describe"].get<std::string>().c_str());
  const nlohmann::json& window = r["fips_window"];
  std::printf("FIPS %.1f (%.1f us per full iteration; %s)\n", r["fips"].get<double>(),
              r["seconds_per_iteration"].get<double>() * 1e6,
              window["steady"].get<bool>()
                  ? ("steady state: " + std::to_string(window["iterations"].get<int64_t>()) +
                     " of the " + std::to_string(iterations) +
                     " iterations, in whole policy periods after the pipeline's fill")
                        .c_str()
                  : "over every iteration: no steady period");
  // Each phase's busy time, in pipeline order; in the overlapped flow they overlap, so their sum
  // exceeds the iteration's elapsed time.
  const double total = r["cycles_per_iteration"]["total"];
  std::printf("%-14s %16s %14s %7s\n", "phase", "busy cycles/iter", "busy us/iter", "share");
  for (const std::string& name : IterationTime::phase_names()) {
    const double c = r["cycles_per_iteration"]["by_phase"][name].get<double>();
    std::printf("%-14s %16.1f %14.2f %6.1f%%\n", name.c_str(), c,
                r["seconds_per_iteration_by_phase"][name].get<double>() * 1e6,
                total > 0 ? 100.0 * c / total : 0.0);
  }
  const double busy_us = r["busy_seconds_per_iteration"].get<double>() * 1e6;
  const double elapsed_us = r["seconds_per_iteration"].get<double>() * 1e6;
  std::printf("%-14s %16.1f %14.2f %6.1f%%\n", "all, busy", total, busy_us, 100.0);
  std::printf("%-14s %16s %14.2f  %s\n", "elapsed", "", elapsed_us,
              r["flow"] == "overlapped"
                  ? "(hw.flow overlapped: the host's step, the decision and PCIe of the next step "
                    "run beside training, so the phases overlap)"
                  : "(hw.flow sequential: the phases run one after another)");
  if (r.contains("this_cpu")) {
    const nlohmann::json& cpu = r["this_cpu"];
    std::printf(
        "this CPU (td3sim's fp32 golden agent, TD3-ori, one thread, %lld timed iterations): %.1f "
        "FIPS per CPU second (%.1f per wall second; %s, load average %.2f, %s); modelled speed-up "
        "%.2fx (the paper's TD3lite: 21x over its CPU's 123 FIPS, 8x over its GPU's 320)\n",
        static_cast<long long>(cpu_iterations), cpu["fips"].get<double>(),
        cpu["wall_fips"].get<double>(), cpu["cpu"].get<std::string>().c_str(),
        cpu["load_average"].get<double>(), cpu["measured_at"].get<std::string>().c_str(),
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

int run_gemm(const GemmOptions& g) {
  modules::ArrayConfig a;
  a.shape = {g.rows, g.cols, g.double_buffer, g.pipelined_folds};
  a.shape.add_latency = g.add_latency;
  a.shape.mul_latency = g.mul_latency;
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
  std::printf(
      "gemm (%lld x %lld) * (%lld x %lld) on %d array(s) of %dx%d, %s split%s; PE add %d, "
      "multiply %d cycles\n",
      static_cast<long long>(g.m), static_cast<long long>(g.k), static_cast<long long>(g.k),
      static_cast<long long>(g.n), g.count, g.rows, g.cols, g.split.c_str(),
      g.pipelined_folds ? ", double-buffered weights, pipelined folds"
      : g.double_buffer ? ", double-buffered weights"
                        : "",
      g.add_latency, g.mul_latency);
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

namespace {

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

}  // namespace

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
               int iterations, int cpu_iterations, double torch_its, int torch_iterations) {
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
      out, paper, fs::read_symlink("/proc/self/exe").string(), iterations, cpu_iterations, torch);
  for (const std::string& f : h.written) std::printf("wrote %s\n", f.c_str());
  return 0;
}

int run_dse_command(const std::string& file, const DseCommandOptions& o) {
  DseCommandLine cli{o.env, o.out, {}};
  for (const std::string& set : o.sets) {
    const size_t eq = set.find('=');
    if (eq == std::string::npos || eq == 0) {
      throw ConfigError("--set " + printable(set) +
                        ": expected KEY=VALUE (for example hw.clock_mhz=200)");
    }
    cli.set.push_back({set.substr(0, eq), set.substr(eq + 1), "--set " + printable(set)});
  }
  if (!o.env.empty()) find_env_config(default_config_path(), o.env, "--env");
  const DseSpec spec = load_dse_spec(file, cli, dse_quantity_names(), dse_quantity_names(true));
  std::signal(SIGINT, [](int) { g_stop = true; });
  std::signal(SIGTERM, [](int) { g_stop = true; });
  DseOptions options;
  options.jobs = o.jobs;
  options.fresh = o.fresh;
  options.binary = fs::read_symlink("/proc/self/exe").string();
  options.stop = &g_stop;
  const DseResult r = run_dse(spec, options);
  if (r.stopped) {
    std::printf(
        "dse %s: stopped after %llu designs (%llu timed now, kept in %s); the same command "
        "resumes it\n",
        spec.name.c_str(), static_cast<unsigned long long>(r.looked_at),
        static_cast<unsigned long long>(r.timed), r.written.front().c_str());
    return 130;
  }
  std::printf(
      "dse %s: %llu designs looked at (%llu timed now) in %.2f s, %llu feasible, %llu on "
      "the Pareto front\n",
      spec.name.c_str(), static_cast<unsigned long long>(r.looked_at),
      static_cast<unsigned long long>(r.timed), r.seconds,
      static_cast<unsigned long long>(r.feasible), static_cast<unsigned long long>(r.pareto));
  for (const std::string& f : r.written) std::printf("wrote %s\n", f.c_str());
  if (r.recheck_differs > 0) {
    std::fprintf(stderr,
                 "dse %s: %d Pareto designs differ from the full model (pareto.csv: recheck)\n",
                 spec.name.c_str(), r.recheck_differs);
  }
  if (!r.unmet.empty()) {
    std::fprintf(stderr, "td3sim: error: %s: constraints: %s\n", file.c_str(), r.unmet.c_str());
    return 2;
  }
  return r.recheck_differs > 0 ? 1 : 0;
}

int run_calibrate_command(const std::string& file, const CalibrationOverrides& overrides,
                          const CalibrateOptions& options, bool in_place) {
  CalibrationConfig c = load_calibration(file, overrides);
  // A fit never replaces the shipped designs unless asked: it goes beside the reports instead.
  std::error_code ec;
  const fs::path shipped = fs::weakly_canonical(default_config_dir(), ec);
  const fs::path out = fs::weakly_canonical(c.out, ec);
  const bool in_shipped = !ec && out.string().rfind(shipped.string() + "/", 0) == 0;
  if (!options.check && overrides.out.empty() && !in_place && in_shipped) {
    c.out = (fs::path("reports") / "calibration" / c.name).string();
    std::printf(
        "calibrate: %s names %s, which holds shipped configs; writing %s instead (--in-place "
        "replaces the shipped ones)\n",
        file.c_str(), out.c_str(), c.out.c_str());
  }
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

}  // namespace td3sim::cli
