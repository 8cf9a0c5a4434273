#include "top/train.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "td3/agent.h"
#include "top/checkpoint.h"
#include "top/files.h"
#include "top/run_dir.h"
#include "top/td3lite_top.h"

namespace td3sim {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

// JSON has no infinities: "no value yet" (−∞) is stored as null (Checkpoint::number reads it).
json finite_or_null(double v) {
  return std::isfinite(v) ? json(v) : json(nullptr);
}

using env::to_double;
using env::to_float;

// Keeps the first `rows` data rows (after the header) of a CSV file: what a checkpoint saw.
void truncate_csv(const fs::path& path, int64_t rows) {
  std::ifstream in(path);
  std::string text, line;
  for (int64_t n = -1; n < rows && std::getline(in, line); ++n) text += line + "\n";
  in.close();
  write_file_atomic(path.string(), text);
}

// trace.path, or where the command puts its trace by default: trace.vcd in a run's directory,
// traces/estimate.vcd for `estimate`, which has none.
std::string trace_path(const Config& c, const fs::path& fallback) {
  return c.trace.path.empty() ? fallback.string() : c.trace.path;
}

constexpr const char* kMetricsHeader = "episode,step,return,length,terminated,truncated\n";
constexpr const char* kEvalHeader =
    "step,mean_return,std_return,min_return,max_return,mean_length\n";

std::string cycles_header() {
  std::string h = "step,total";
  for (const std::string& name : IterationTime::phase_names()) h += "," + name;
  return h + "\n";
}

float max_action(const env::Environment& env) {
  const auto lo = env.action_low(), hi = env.action_high();
  for (size_t i = 0; i < hi.size(); ++i) {
    if (hi[i] != hi[0] || lo[i] != -hi[0]) {
      throw env::EnvError(env.spec().name +
                          ": TD3 needs a symmetric action box with one bound for all actuators");
    }
  }
  return static_cast<float>(hi[0]);
}

class Trainer {
 public:
  Trainer(const Config& config, const std::string& dir)
      : config_(config),
        dir_(dir),
        env_(env::Environment::make(config.env)),
        eval_env_(env::Environment::make(config.env)),
        agent_(config.td3, env_->spec().obs_dim, env_->spec().act_dim, max_action(*env_),
               config.seed),
        golden_(agent_) {
    if (config.run.model == "systemc") {
      top_ = std::make_unique<Td3liteTop>("td3lite", config, agent_,
                                          trace_path(config, dir_ / "trace.vcd"));
    }
    port_ = top_ ? static_cast<env::AgentPort*>(top_.get()) : &golden_;
  }

  bool run(const TrainOptions& options) {
    bool finished = false;
    if (top_) {
      top_->run([&] { finished = loop(options); });
    } else {
      finished = loop(options);
    }
    return finished;
  }

 private:
  bool loop(const TrainOptions& options) {
    if (options.resume) {
      load_checkpoint();
    } else {
      write_file_atomic((dir_ / "metrics.csv").string(), kMetricsHeader);
      write_file_atomic((dir_ / "eval.csv").string(), kEvalHeader);
      if (top_) write_file_atomic((dir_ / "cycles.csv").string(), cycles_header());
      obs_ = to_float(env_->reset(config_.seed));
      evaluate();
    }
    const auto start = std::chrono::steady_clock::now();
    const int64_t first_step = step_;
    first_episode_ = episode_;
    auto last_progress = start;

    while (!budget_spent()) {
      if (options.stop && options.stop->load()) break;
      const env::Iteration it =
          env::full_iteration(*env_, *port_, obs_, step_, agent_.config().start_steps);
      const env::StepResult& r = it.result;
      obs_ = it.next_obs;
      episode_return_ += r.reward;
      ++episode_length_;
      if (top_ && it.trained && top_->training_iterations() % config_.run.cycles_every == 0) {
        write_cycles_row();
      }
      ++step_;

      if (r.terminated || r.truncated) end_episode(r.terminated, r.truncated);
      if (step_ % config_.run.eval_every == 0) evaluate();
      if (config_.run.checkpoint_every > 0 && step_ % config_.run.checkpoint_every == 0 &&
          !budget_spent()) {
        save_checkpoint();
      }
      const auto now = std::chrono::steady_clock::now();
      if (std::chrono::duration<double>(now - last_progress).count() >=
          config_.run.progress_seconds) {
        last_progress = now;
        show_progress(std::chrono::duration<double>(now - start).count(), step_ - first_step);
      }
    }
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    show_progress(seconds, step_ - first_step);
    std::fputc('\n', stderr);
    save_checkpoint();
    write_summary(seconds, step_ - first_step);
    return budget_spent();
  }

  // run.steps reached, or run.episodes training episodes ended (when given).
  bool budget_spent() const {
    return step_ >= config_.run.steps ||
           (config_.run.episodes > 0 && episode_ >= config_.run.episodes);
  }

  void end_episode(bool terminated, bool truncated) {
    char row[160];
    std::snprintf(row, sizeof row, "%lld,%lld,%.9g,%d,%d,%d\n", static_cast<long long>(episode_),
                  static_cast<long long>(step_), episode_return_, episode_length_,
                  terminated ? 1 : 0, truncated ? 1 : 0);
    append("metrics.csv", row);
    ++metrics_rows_;
    max_train_return_ = std::max(max_train_return_, episode_return_);
    last_return_ = episode_return_;
    ++episode_;
    episode_return_ = 0.0;
    episode_length_ = 0;
    obs_ = to_float(env_->reset());
  }

  void write_cycles_row() {
    const IterationTime& t = top_->last_iteration();
    const double mhz = config_.hw.clock_mhz;
    std::string row = std::to_string(step_);
    char cell[40];
    std::snprintf(cell, sizeof cell, ",%.10g", top_->seconds(t) * mhz * 1e6);
    row += cell;
    for (const auto& [name, cycles] : t.phase_cycles(mhz)) {
      std::snprintf(cell, sizeof cell, ",%.10g", cycles);
      row += cell;
    }
    append("cycles.csv", row + "\n");
    ++cycles_rows_;
  }

  void evaluate() {
    port_->fence();
    const int n = config_.run.eval_episodes;
    double sum = 0, sum_sq = 0, lo = HUGE_VAL, hi = -HUGE_VAL, length = 0;
    for (int e = 0; e < n; ++e) {
      std::vector<float> obs =
          to_float(e == 0 ? eval_env_->reset(config_.seed + 100) : eval_env_->reset());
      double ret = 0;
      for (bool done = false; !done;) {
        const env::StepResult r = eval_env_->step(to_double(agent_.act(obs)));
        ret += r.reward;
        ++length;
        obs = to_float(r.obs);
        done = r.terminated || r.truncated;
      }
      sum += ret, sum_sq += ret * ret, lo = std::min(lo, ret), hi = std::max(hi, ret);
    }
    const double mean = sum / n;
    const double std_dev = std::sqrt(std::max(0.0, sum_sq / n - mean * mean));
    char row[200];
    std::snprintf(row, sizeof row, "%lld,%.9g,%.9g,%.9g,%.9g,%.9g\n", static_cast<long long>(step_),
                  mean, std_dev, lo, hi, length / n);
    append("eval.csv", row);
    ++eval_rows_;
    last_eval_ = mean;
    best_eval_ = std::max(best_eval_, mean);
  }

  // Checked, not synced: a checkpoint syncs the rows it counts, and a resume cuts the rest.
  void append(const char* file, const std::string& row) {
    append_file((dir_ / file).string(), row);
  }

  void show_progress(double seconds, int64_t steps_done) {
    const double rate = seconds > 0 ? steps_done / seconds : 0.0;
    double eta = rate > 0 ? (config_.run.steps - step_) / rate : 0.0;
    std::string episodes = std::to_string(episode_);
    if (config_.run.episodes > 0) {  // the budget that ends first, at this session's rates
      episodes += "/" + std::to_string(config_.run.episodes);
      const int64_t ended = episode_ - first_episode_;
      if (ended > 0) {
        eta = std::min(eta, (config_.run.episodes - episode_) * seconds / ended);
      }
    }
    std::fprintf(stderr,
                 "%sstep %lld/%lld  episode %s  last return %.1f  eval %.1f  %.0f it/s  "
                 "ETA %02d:%02d:%02d%s",
                 isatty(2) ? "\r" : "", static_cast<long long>(step_),
                 static_cast<long long>(config_.run.steps), episodes.c_str(), last_return_,
                 last_eval_, rate, static_cast<int>(eta / 3600), static_cast<int>(eta / 60) % 60,
                 static_cast<int>(eta) % 60, isatty(2) ? "   " : "\n");
    std::fflush(stderr);
  }

  void write_summary(double seconds, int64_t steps_done) {
    port_->fence();
    json s;
    s["env"] = config_.env.name;
    s["model"] = config_.run.model;
    s["seed"] = config_.seed;
    s["steps"] = step_;
    s["episodes"] = episode_;
    s["train_iterations"] = agent_.iterations();
    s["learning_performance"] = finite_or_null(best_eval_);  // max over evals of the mean return
    s["last_eval_return"] = last_eval_;
    s["max_train_episode_return"] = finite_or_null(max_train_return_);
    s["evaluations"] = eval_rows_;
    s["wall_seconds_this_session"] = seconds;
    s["steps_per_second_this_session"] = seconds > 0 ? steps_done / seconds : 0.0;
    if (top_) s["accelerator"] = top_->report();
    write_file_atomic((dir_ / "summary.json").string(), s.dump(2) + "\n");
  }

  // ---- checkpoints ---------------------------------------------------------------------------

  template <class Fn>
  void for_each_layer(Fn&& fn) {
    auto stack_layers = [](td3::Stack<float>& s) {
      std::vector<td3::Dense<float>*> v;
      for (auto& d : s.layers()) v.push_back(&d);
      return v;
    };
    const std::pair<std::string, std::vector<td3::Dense<float>*>> nets[] = {
        {"actor", stack_layers(agent_.actor())},
        {"actor_target", stack_layers(agent_.actor_target())},
        {"critic", agent_.critic().layers()},
        {"critic_target", agent_.critic_target().layers()}};
    for (const auto& [net, layers] : nets) {
      for (size_t l = 0; l < layers.size(); ++l) fn(net + "_l" + std::to_string(l), *layers[l]);
    }
  }

  // Every matrix of a layer, by the suffix of its file name, with the parameter whose shape it
  // has. Optimizer states are allocated at their first update, so they may also be empty.
  struct Matrix {
    const char* suffix;
    td3::Mat<float>* m;
    const td3::Mat<float>* shape_of;
  };
  static std::vector<Matrix> matrices(td3::Dense<float>& d) {
    return {{"_w", &d.w, &d.w},
            {"_b", &d.b, &d.b},
            {"_w_state1", &d.w_state1, &d.w},
            {"_w_state2", &d.w_state2, &d.w},
            {"_b_state1", &d.b_state1, &d.b},
            {"_b_state2", &d.b_state2, &d.b}};
  }

  std::vector<const char*> csv_files() const {
    std::vector<const char*> files = {"metrics.csv", "eval.csv"};
    if (top_) files.push_back("cycles.csv");
    return files;
  }

  void save_checkpoint() {
    port_->fence();
    // The rows the checkpoint counts must be on disk before it is.
    for (const char* f : csv_files()) fsync_file((dir_ / f).string());
    CheckpointWriter w(dir_.string());
    for_each_layer([&](const std::string& name, td3::Dense<float>& d) {
      for (const Matrix& x : matrices(d)) {
        w.add(name + x.suffix, x.m->data(), {x.m->rows(), x.m->cols()});
      }
    });
    td3::ReplayBuffer& rb = agent_.replay();
    const int64_t n = rb.size();
    w.add("replay_s", rb.s().data(), {n, rb.obs_dim()});
    w.add("replay_a", rb.a().data(), {n, rb.act_dim()});
    w.add("replay_r", rb.r().data(), {n, 1});
    w.add("replay_s2", rb.s2().data(), {n, rb.obs_dim()});
    w.add("replay_terminated", rb.terminated().data(), {n, 1});
    w.add("obs", obs_.data(), {static_cast<int64_t>(obs_.size())});
    env::EnvState es = env_->save_state();
    for (const auto& [name, v] : env_vectors(es)) {
      w.add(name, v->data(), {static_cast<int64_t>(v->size())});
    }

    json m;
    m["step"] = step_;
    m["episode"] = episode_;
    m["episode_return"] = episode_return_;
    m["episode_length"] = episode_length_;
    m["last_return"] = last_return_;
    m["max_train_return"] = finite_or_null(max_train_return_);
    m["best_eval"] = finite_or_null(best_eval_);
    m["last_eval"] = last_eval_;
    m["metrics_rows"] = metrics_rows_;
    m["eval_rows"] = eval_rows_;
    if (top_) {
      m["cycles_rows"] = cycles_rows_;
      m["accelerator"] = top_->save();
    }
    m["agent"] = {{"iterations", agent_.iterations()},
                  {"actor_steps", agent_.actor_steps()},
                  {"critic_steps", agent_.critic_steps()},
                  {"replay_size", rb.size()},
                  {"replay_next", rb.next()},
                  {"rounding_rng", agent_.rounding_rng().state()}};
    for (td3::RandomSource* r : agent_.random_sources())
      m["agent"]["random_sources"].push_back(r->save());
    m["env"] = {{"time", es.time},
                {"x_last", es.x_last},
                {"episode_step", es.episode_step},
                {"rng", es.rng}};
    w.commit(m);
  }

  static std::vector<std::pair<std::string, std::vector<double>*>> env_vectors(env::EnvState& es) {
    return {{"env_qpos", &es.qpos},
            {"env_qvel", &es.qvel},
            {"env_act", &es.act},
            {"env_qacc_warmstart", &es.qacc_warmstart}};
  }

  // Reads the checkpoint into this trainer. Everything is verified (checksums, every shape and
  // count against this run's config, the CSV files' rows) before anything on disk is touched;
  // only then are config.yaml written and the CSV files cut back to the checkpoint's rows.
  void load_checkpoint() {
    const Checkpoint c = Checkpoint::load(dir_.string());
    try {
      restore(c);
    } catch (const ConfigError&) {
      throw;
    } catch (const std::exception& e) {  // a value of the wrong type or form
      c.refuse(e.what());
    }
    for (const auto& [file, rows] : csv_rows_) truncate_csv(dir_ / file, rows);
    write_file_atomic((dir_ / "config.yaml").string(), to_yaml(config_));
  }

  void restore(const Checkpoint& c) {
    constexpr int64_t kMax = std::numeric_limits<int64_t>::max();
    for_each_layer([&](const std::string& name, td3::Dense<float>& d) {
      for (const Matrix& x : matrices(d)) {
        const std::vector<int64_t> shape = {x.shape_of->rows(), x.shape_of->cols()};
        const bool state = x.m != x.shape_of;
        const std::vector<float> v = c.array<float>(name + x.suffix, shape, state);
        if (v.empty() && state) {
          x.m->resize(0, 0);
        } else {
          x.m->resize(shape[0], shape[1]);
          std::copy(v.begin(), v.end(), x.m->data());
        }
      }
    });
    td3::ReplayBuffer& rb = agent_.replay();
    const int64_t size = c.integer("agent.replay_size", 0, rb.capacity());
    const int64_t next = c.integer("agent.replay_next", 0, rb.capacity() - 1);
    if (size < rb.capacity() && next != size) {
      c.refuse("'agent.replay_next' is " + std::to_string(next) + " in a replay buffer holding " +
               std::to_string(size) + " transitions (allowed: equal while it is not full)");
    }
    auto load_rows = [&](const std::string& name, std::vector<float>& v, int64_t width) {
      const std::vector<float> rows = c.array<float>(name, {size, width});
      std::copy(rows.begin(), rows.end(), v.begin());
    };
    load_rows("replay_s", rb.s(), rb.obs_dim());
    load_rows("replay_a", rb.a(), rb.act_dim());
    load_rows("replay_r", rb.r(), 1);
    load_rows("replay_s2", rb.s2(), rb.obs_dim());
    load_rows("replay_terminated", rb.terminated(), 1);
    rb.set_fill(static_cast<int>(size), static_cast<int>(next));
    obs_ = c.array<float>("obs", {env_->spec().obs_dim});

    env::EnvState es = env_->save_state();  // its vectors have the model's sizes
    for (const auto& [name, v] : env_vectors(es)) {
      *v = c.array<double>(name, {static_cast<int64_t>(v->size())});
    }
    es.time = c.number("env.time");
    es.x_last = c.number("env.x_last");
    es.episode_step =
        static_cast<int>(c.integer("env.episode_step", 0, config_.env.max_episode_steps));
    es.rng = c.text("env.rng");
    env_->restore_state(es);

    agent_.set_iterations(c.integer("agent.iterations", 0, kMax));
    agent_.set_optimizer_steps(c.integer("agent.actor_steps", 0, kMax),
                               c.integer("agent.critic_steps", 0, kMax));
    agent_.rounding_rng().set_state(c.text("agent.rounding_rng"));
    const auto sources = agent_.random_sources();
    const json& saved = c.value("agent.random_sources");
    if (!saved.is_array() || saved.size() != sources.size()) {
      c.refuse("'agent.random_sources' does not hold " + std::to_string(sources.size()) +
               " states (the checkpoint does not fit this run's config)");
    }
    for (size_t i = 0; i < sources.size(); ++i) sources[i]->restore(saved[i].get<std::string>());
    step_ = c.integer("step", 0, kMax);
    episode_ = c.integer("episode", 0, kMax);
    episode_return_ = c.number("episode_return");
    episode_length_ =
        static_cast<int>(c.integer("episode_length", 0, config_.env.max_episode_steps));
    last_return_ = c.number("last_return");
    max_train_return_ = c.number("max_train_return");
    best_eval_ = c.number("best_eval");
    last_eval_ = c.number("last_eval");
    metrics_rows_ = c.integer("metrics_rows", 0, kMax);
    eval_rows_ = c.integer("eval_rows", 0, kMax);
    csv_rows_ = {{"metrics.csv", metrics_rows_}, {"eval.csv", eval_rows_}};
    if (top_) {
      if (!c.has("accelerator")) {
        throw ConfigError(
            "--resume: the checkpoint was written by --model functional; resume it "
            "with --model functional");
      }
      top_->restore(c.value("accelerator"));
      cycles_rows_ = c.integer("cycles_rows", 0, kMax);
      csv_rows_.push_back({"cycles.csv", cycles_rows_});
    }
    for (const auto& [file, rows] : csv_rows_) check_csv(file, rows);
  }

  // A CSV file that holds its header and at least the `rows` data rows a checkpoint counted.
  void check_csv(const std::string& file, int64_t rows) const {
    const fs::path path = dir_ / file;
    std::ifstream in(path);
    std::string line;
    if (!in || !std::getline(in, line)) {
      throw ConfigError("--resume: " + path.string() +
                        " is missing or empty (the checkpoint counts " + std::to_string(rows) +
                        " rows of it; restore the file to resume)");
    }
    if (line + "\n" != header_of(file)) {
      throw ConfigError("--resume: " + path.string() + " does not start with its header '" +
                        header_of(file).substr(0, header_of(file).size() - 1) + "'");
    }
    int64_t n = 0;
    while (n < rows && std::getline(in, line)) ++n;
    if (n < rows) {
      throw ConfigError("--resume: " + path.string() + " holds " + std::to_string(n) +
                        " rows, the checkpoint counts " + std::to_string(rows) +
                        " (the file was cut short; restore it to resume)");
    }
  }

  std::string header_of(const std::string& file) const {
    if (file == "metrics.csv") return kMetricsHeader;
    if (file == "eval.csv") return kEvalHeader;
    return cycles_header();
  }

  Config config_;
  fs::path dir_;
  std::unique_ptr<env::Environment> env_, eval_env_;
  td3::Agent agent_;
  env::GoldenPort golden_;
  std::unique_ptr<Td3liteTop> top_;  // --model systemc
  env::AgentPort* port_;             // the top, or the golden agent
  std::vector<float> obs_;
  std::vector<std::pair<std::string, int64_t>> csv_rows_;  // a resumed checkpoint's row counts
  int64_t step_ = 0, episode_ = 0, metrics_rows_ = 0, eval_rows_ = 0, cycles_rows_ = 0;
  int64_t first_episode_ = 0;  // episodes ended before this session (the ETA's rate)
  double episode_return_ = 0.0;
  int episode_length_ = 0;
  double last_return_ = 0.0, last_eval_ = 0.0;
  double max_train_return_ = -std::numeric_limits<double>::infinity();
  double best_eval_ = -std::numeric_limits<double>::infinity();
};

}  // namespace

namespace {

// This machine's available memory in bytes (Linux's MemAvailable; 0 when unknown).
double available_memory() {
  std::ifstream in("/proc/meminfo");
  std::string key;
  double kib = 0;
  while (in >> key >> kib) {
    if (key == "MemAvailable:") return kib * 1024;
    in.ignore(256, '\n');
  }
  return 0;
}

std::string gib(double bytes) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f GiB", bytes / (1024.0 * 1024 * 1024));
  return buf;
}

}  // namespace

void check_memory(const Config& config) {
  const env::EnvSpec& spec = env::env_spec(config.env.name);
  const td3::Agent::Memory need = td3::Agent::memory(config.td3, spec.obs_dim, spec.act_dim);
  const double have = available_memory();
  if (have <= 0 || need.replay + need.networks <= have) return;
  const bool replay = need.replay >= need.networks;
  throw ConfigError("the agent needs " + gib(need.replay + need.networks) + " (replay buffer " +
                    gib(need.replay) + ", networks " + gib(need.networks) + "), this machine has " +
                    gib(have) + " available (lower " +
                    (replay ? "td3.replay_capacity" : "td3.hidden or td3.batch_size") + ")");
}

bool train(const Config& config, const std::string& run_dir, const TrainOptions& options) {
  Trainer trainer(config, run_dir);
  return trainer.run(options);
}

json estimate(const Config& config, int64_t iterations, int64_t fill) {
  check_memory(config);
  Config c = config;
  c.td3.start_steps = static_cast<int>(fill);
  std::unique_ptr<env::Environment> env = env::Environment::make(c.env);
  td3::Agent agent(c.td3, env->spec().obs_dim, env->spec().act_dim, max_action(*env), c.seed);
  Td3liteTop top("td3lite", c, agent, trace_path(c, "traces/estimate.vcd"));
  double wall = 0;  // seconds of this machine running the full iterations after the fill
  top.run([&] {
    std::vector<float> obs = to_float(env->reset(c.seed));
    std::chrono::steady_clock::time_point start;
    for (int64_t step = 0; step < fill + iterations; ++step) {
      if (step == fill) start = std::chrono::steady_clock::now();
      const env::Iteration it = env::full_iteration(*env, top, obs, step, fill);
      obs = it.result.terminated || it.result.truncated ? to_float(env->reset()) : it.next_obs;
    }
    top.fence();
    wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  });
  json r = top.report();
  // The same full iterations as this CPU runs them (the golden agent's code, one thread, the
  // MuJoCo steps included, the model's own overhead too: an upper bound on the CPU's time).
  const double cpu_fips = wall > 0 ? static_cast<double>(iterations) / wall : 0.0;
  r["this_cpu"] = {{"fips", cpu_fips},
                   {"what",
                    "td3sim's golden agent on the machine that ran the estimate, one "
                    "thread, same config (wall clock)"}};
  r["speedup_over_this_cpu"] = cpu_fips > 0 ? r["fips"].get<double>() / cpu_fips : 0.0;
  return r;
}

}  // namespace td3sim
