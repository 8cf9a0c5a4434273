#include "run/estimate.h"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <vector>

#include "accelerator/engine.h"
#include "accelerator/stats.h"
#include "env_bridge/host_loop.h"
#include "io/files.h"
#include "run/train.h"
#include "run/trainer.h"
#include "td3/agent.h"
#include "td3/program.h"
#include "top/td3lite_top.h"

namespace td3sim {

using json = nlohmann::json;
using env::to_float;

namespace {

// `fill` random start steps, then `iterations` training steps, through `port`: the loop of
// estimate and of the CPU baseline (`at_fill` runs when the fill is done). Throws
// EstimateStopped once `stop` is set.
void fill_and_train(const env::HostStep& host, const std::function<std::vector<double>()>& reset,
                    std::vector<float> obs, env::AgentPort& port, int64_t fill, int64_t iterations,
                    const std::function<void()>& at_fill = {},
                    const std::atomic<bool>* stop = nullptr) {
  int64_t step = 0;
  auto more = [&] {
    if (stop != nullptr && stop->load()) throw EstimateStopped();
    if (step == fill && at_fill) at_fill();
    return step < fill + iterations;
  };
  env::run_host_loop(host, reset, port, obs, step, fill, more, [](const env::Iteration&) {});
}

}  // namespace

json estimate(const Config& config, const EstimateOptions& options) {
  if (options.timing_only) check_timing_only(config, "estimate --timing-only");
  if (options.timing_only && options.cpu_iterations > 0) {
    throw ConfigError(
        "estimate --timing-only: --cpu-iterations times this machine's golden agent, which the "
        "timing-only mode does not run (allowed: one of the two)");
  }
  if (options.engine != "systemc" && options.engine != "plain") {
    throw ConfigError("estimate: unknown engine '" + options.engine +
                      "' (allowed: systemc, plain)");
  }
  const bool plain = options.engine == "plain";
  if (plain && config.trace.enabled) {
    throw ConfigError(
        "estimate --engine plain: trace.enabled needs the SystemC kernel's time, which the plain "
        "engine does not keep (allowed: --engine systemc, or trace.enabled=false)");
  }
  if (options.timing_only && plain)
    return timing_estimate(config, options.fill, options.iterations);
  if (!options.timing_only) check_memory(config);
  Config c = implemented(config);  // at the clock it closes at
  c.td3.start_steps = static_cast<int>(options.fill);
  const env::EnvSpec& spec = env::env_spec(c.env.name);
  std::unique_ptr<env::Environment> env;
  std::unique_ptr<td3::Agent> agent;
  std::unique_ptr<td3::Datapath> datapath;
  if (options.timing_only) {
    datapath = std::make_unique<td3::TimingDatapath>(c.td3, spec.obs_dim, spec.act_dim);
  } else {
    env = env::Environment::make(c.env);
    agent =
        std::make_unique<td3::Agent>(c.td3, spec.obs_dim, spec.act_dim, max_action(*env), c.seed);
    datapath = std::make_unique<td3::AgentDatapath>(*agent);
  }
  // The host loop, through the SystemC top or the plain engine.
  auto body = [&](env::AgentPort& port) {
    if (options.timing_only) {
      const std::vector<double> zeros(static_cast<size_t>(spec.obs_dim), 0.0);
      fill_and_train(
          env::timing_only_host(spec.obs_dim), [&] { return zeros; }, to_float(zeros), port,
          options.fill, options.iterations, {}, options.stop);
    } else {
      fill_and_train([&](const std::vector<double>& a) { return env->step(a); },
                     [&] { return env->reset(); }, to_float(env->reset(c.seed)), port, options.fill,
                     options.iterations, {}, options.stop);
    }
    port.fence();
  };
  json r, hierarchy;
  if (plain) {
    Engine engine(c, *datapath);
    body(engine);
    engine.finish();
    r = engine.accelerator().report();
  } else {
    if (c.trace.enabled) {
      check_trace_window(c.trace, options.fill + options.iterations, "the fill and iterations");
    }
    Td3liteTop top("td3lite", c, *datapath, trace_path(c, "traces/estimate.vcd"));
    top.run([&] { body(top); });
    r = top.report();
    hierarchy = top.hierarchy();
    if (!top.trace_files().empty()) r["trace_files"] = top.trace_files();
  }
  r["engine"] = options.engine;
  r["timing_only"] = options.timing_only;
  if (options.cpu_iterations > 0) {
    r["this_cpu"] = cpu_baseline(config, options.fill, options.cpu_iterations);
    r["speedup_over_this_cpu"] = r["fips"].get<double>() / r["this_cpu"]["fips"].get<double>();
  }
  if (!options.stats_dir.empty()) {
    json report = r;
    report.erase("trace_files");
    r["stats_files"] = write_stats(options.stats_dir, report, hierarchy);
  }
  return r;
}

std::vector<std::string> write_stats(const std::string& dir, const json& report,
                                     const json& hierarchy) {
  std::filesystem::create_directories(dir);
  const std::filesystem::path d(dir);
  std::vector<std::string> files = {(d / "stats.txt").string(), (d / "stats.json").string(),
                                    (d / "gemms.csv").string()};
  write_file_atomic(files[0], stats_text(report));
  write_file_atomic(files[1], stats(report).dump(2) + "\n");
  write_file_atomic(files[2], gemms_csv(report));
  if (!hierarchy.is_null()) {
    files.push_back((d / "hierarchy.json").string());
    write_file_atomic(files.back(), hierarchy.dump(2) + "\n");
  }
  return files;
}

namespace {

double thread_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// The processor's model name (/proc/cpuinfo), or "unknown".
std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("model name", 0) == 0) {
      const size_t colon = line.find(':');
      if (colon != std::string::npos) return line.substr(line.find_first_not_of(" \t", colon + 1));
    }
  }
  return "unknown";
}

std::string utc_now() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

}  // namespace

json cpu_baseline(const Config& config, int64_t fill, int64_t iterations) {
  Config c = config;
  c.td3.start_steps = static_cast<int>(fill);
  c.td3.threads = 1;
  c.td3.numerics = td3::NumericsConfig{};  // fp32 on every GEMM
  c.td3.critic = td3::CriticShape{};       // separate critics
  std::unique_ptr<env::Environment> env = env::Environment::make(c.env);
  td3::Agent agent(c.td3, env->spec().obs_dim, env->spec().act_dim, max_action(*env), c.seed);
  env::GoldenPort port(agent);
  double load = 0;
  getloadavg(&load, 1);
  const std::string measured_at = utc_now();
  std::chrono::steady_clock::time_point start;
  double cpu_start = 0;
  fill_and_train([&](const std::vector<double>& a) { return env->step(a); },
                 [&] { return env->reset(); }, to_float(env->reset(c.seed)), port, fill, iterations,
                 [&] {
                   start = std::chrono::steady_clock::now();
                   cpu_start = thread_cpu_seconds();
                 });
  const double cpu = std::max(thread_cpu_seconds() - cpu_start, 1e-9);
  const double wall = std::max(
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 1e-9);
  const double n = static_cast<double>(iterations);
  return {{"fips", n / cpu},
          {"wall_fips", n / wall},
          {"iterations", iterations},
          {"cpu_seconds", cpu},
          {"wall_seconds", wall},
          {"threads", 1},
          {"cpu", cpu_model()},
          {"load_average", load},
          {"measured_at", measured_at},
          {"what",
           "td3sim's fp32 golden agent (TD3-ori: fp32 GEMMs, separate critics) on this machine, "
           "one thread: full iterations (decide, MuJoCo step, store, train) after the same fill, "
           "per second of the thread's CPU time, no SystemC"}};
}

}  // namespace td3sim
