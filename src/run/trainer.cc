#include "run/train.h"

#include <unistd.h>

#include <spdlog/spdlog.h>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "io/checkpoint.h"
#include "io/files.h"
#include "io/run_dir.h"
#include "run/trainer.h"

#include "run/estimate.h"
#include "td3/agent.h"
#include "td3/program.h"
#include "top/td3lite_top.h"

namespace td3sim {

namespace fs = std::filesystem;
using json = nlohmann::json;

json finite_or_null(double v) {
  return std::isfinite(v) ? json(v) : json(nullptr);
}

using env::to_double;
using env::to_float;

void truncate_csv(const fs::path& path, int64_t rows) {
  std::istringstream in(read_file(path.string()));  // checked as a regular file by check_csv
  std::string text, line;
  for (int64_t n = -1; n < rows && std::getline(in, line); ++n) text += line + "\n";
  write_file_atomic(path.string(), text);
}

// trace.path, or where the command puts its trace by default: trace.vcd in a run's directory,
// traces/estimate.vcd for `estimate`, which has none.
std::string trace_path(const Config& c, const fs::path& fallback) {
  return c.trace.path.empty() ? fallback.string() : c.trace.path;
}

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

bool Trainer::run(const TrainOptions& options) {
  if (config_.td3.start_steps >= config_.run.steps) {
    spdlog::warn(
        "run: td3.start_steps is {} and the run stops at step {}: every step takes a random "
        "action and no training iteration runs, so nothing is learnt{} (raise --steps or lower "
        "td3.start_steps)",
        config_.td3.start_steps, config_.run.steps, top_ ? " and the accelerator's FIPS is 0" : "");
  }
  if (top_) {
    if (const std::string misfit = design_misfit(top_->resources()); !misfit.empty()) {
      spdlog::warn("run: {} (the model runs it all the same; td3sim estimate shows the units)",
                   misfit);
    }
    if (const std::string refusal = top_->accelerator().closure().refusal(); !refusal.empty()) {
      spdlog::warn("run: {} (the model runs it at that clock all the same)", refusal);
    }
  }
  if (top_ && config_.trace.enabled) {
    check_trace_window(config_.trace, config_.run.steps, "run.steps");
    if (config_.trace.first_iteration + config_.trace.iterations <= config_.td3.start_steps) {
      spdlog::warn(
          "run: the trace's window, steps {} to {}, lies in the random start steps "
          "(td3.start_steps "
          "{}): it shows host steps and decisions, and no training",
          config_.trace.first_iteration,
          config_.trace.first_iteration + config_.trace.iterations - 1, config_.td3.start_steps);
    }
  }
  // The checkpoint is read and checked before the kernel starts: one that does not fit fails
  // here, outside SystemC's threads.
  if (options.resume) {
    load_checkpoint();
    spdlog::info("run: resumed at step {} of {} (episode {}, {} training iterations done)", step_,
                 config_.run.steps, episode_, agent_.iterations());
  }
  bool finished = false;
  if (top_) {
    top_->run([&] { finished = loop(options); });
    if (!top_->trace_files().empty()) spdlog::info("run: {}", trace_note(top_->trace_files()));
  } else {
    finished = loop(options);
  }
  return finished;
}

void check_trace_window(const modules::TraceConfig& trace, int64_t steps, const char* what) {
  if (trace.first_iteration >= steps) {
    throw ConfigError("trace.first_iteration " + std::to_string(trace.first_iteration) +
                      ": the window starts after the last step (" + what + " " +
                      std::to_string(steps) + ") and would trace nothing (allowed: 0 to " +
                      std::to_string(steps - 1) + ")");
  }
}

std::string trace_note(const std::vector<std::string>& files) {
  std::string gtkw, events;
  for (const std::string& f : files) {
    if (f.size() > 5 && f.compare(f.size() - 5, 5, ".gtkw") == 0) gtkw = f;
    if (f.size() > 5 && f.compare(f.size() - 5, 5, ".json") == 0) events = f;
  }
  return "trace in " + files.front() + " (gtkwave " + gtkw +
         "; Perfetto or chrome://tracing: " + events + ")";
}

bool Trainer::loop(const TrainOptions& options) {
  if (!options.resume) {
    write_file_atomic((dir_ / "metrics.csv").string(), kMetricsHeader);
    write_file_atomic((dir_ / "eval.csv").string(), kEvalHeader);
    if (top_) write_file_atomic((dir_ / "cycles.csv").string(), cycles_header());
    obs_ = to_float(env_->reset(config_.seed));
    evaluate();
  }
  mark_drained();
  const auto start = std::chrono::steady_clock::now();
  const int64_t first_step = step_;
  first_episode_ = episode_;
  auto last_progress = start;

  auto more = [&] { return !budget_spent() && !(options.stop && options.stop->load()); };
  auto after = [&](const env::Iteration& it) {
    const env::StepResult& r = it.result;
    episode_return_ += r.reward;
    ++episode_length_;
    write_cycles_rows();
    if (r.terminated || r.truncated) end_episode(r.terminated, r.truncated);
    if (step_ % config_.run.eval_every == 0) evaluate();
    if (fences_at(step_) && !budget_spent()) {
      mark_drained();  // in the overlapped flow; nothing otherwise
      const int64_t every = config_.run.checkpoint_every;
      if (every > 0 && step_ % every == 0) {
        if (drained_) {
          write_checkpoint(*drained_);
        } else {
          save_checkpoint();
        }
      }
    }
    const auto now = std::chrono::steady_clock::now();
    if (std::chrono::duration<double>(now - last_progress).count() >=
        config_.run.progress_seconds) {
      last_progress = now;
      show_progress(std::chrono::duration<double>(now - start).count(), step_ - first_step);
    }
  };
  env::run_host_loop([this](const std::vector<double>& a) { return env_->step(a); },
                     [this] { return env_->reset(); }, *port_, obs_, step_,
                     agent_.config().start_steps, more, after);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  show_progress(seconds, step_ - first_step);
  std::fputc('\n', stderr);
  if (in_flight() && !fences_at(step_)) {
    spdlog::info(
        "checkpoint at step {}, the last step where the accelerator was idle (hw.flow: "
        "overlapped); a resume recomputes the {} steps since, bit for bit",
        drained_->step, step_ - drained_->step);
    write_checkpoint(*drained_);
  } else {
    save_checkpoint();
  }
  write_summary(seconds, step_ - first_step);
  return budget_spent();
}

bool Trainer::budget_spent() const {
  return step_ >= config_.run.steps ||
         (config_.run.episodes > 0 && episode_ >= config_.run.episodes);
}

void Trainer::end_episode(bool terminated, bool truncated) {
  char row[160];
  std::snprintf(row, sizeof row, "%lld,%lld,%.9g,%d,%d,%d\n", static_cast<long long>(episode_),
                static_cast<long long>(step_), episode_return_, episode_length_, terminated ? 1 : 0,
                truncated ? 1 : 0);
  append("metrics.csv", row);
  ++metrics_rows_;
  max_train_return_ = std::max(max_train_return_, episode_return_);
  last_return_ = episode_return_;
  ++episode_;
  episode_return_ = 0.0;
  episode_length_ = 0;  // the host loop has started the next episode
}

void Trainer::write_cycles_rows() {
  if (!top_) return;
  for (const StepRecord& r : top_->take_records()) {
    if (r.training_index == 0 || r.training_index % config_.run.cycles_every != 0) continue;
    std::string row = std::to_string(r.step);
    char cell[40];
    std::snprintf(cell, sizeof cell, ",%.10g", top_->clock().cycles_in(top_->seconds(r.time)));
    row += cell;
    for (const auto& [name, cycles] : r.time.phase_cycles(top_->clock())) {
      std::snprintf(cell, sizeof cell, ",%.10g", cycles);
      row += cell;
    }
    append("cycles.csv", row + "\n");
    ++cycles_rows_;
  }
}

void Trainer::fence() {
  port_->fence();
  write_cycles_rows();  // every iteration is done
}

void Trainer::evaluate() {
  fence();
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

void Trainer::append(const char* file, const std::string& row) {
  append_file((dir_ / file).string(), row);
}

void Trainer::show_progress(double seconds, int64_t steps_done) {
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
               "%sstep %lld/%lld  episode %s  last return %.1f  eval %.1f  %.0f steps/s  "
               "ETA %02d:%02d:%02d%s",
               isatty(2) ? "\r" : "", static_cast<long long>(step_),
               static_cast<long long>(config_.run.steps), episodes.c_str(), last_return_,
               last_eval_, rate, static_cast<int>(eta / 3600), static_cast<int>(eta / 60) % 60,
               static_cast<int>(eta) % 60, isatty(2) ? "   " : "\n");
  std::fflush(stderr);
}

void Trainer::write_summary(double seconds, int64_t steps_done) {
  fence();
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
  // gem5's view of the same report: stats.txt / stats.json, gemms.csv and hierarchy.json.
  if (top_) write_stats(dir_.string(), s["accelerator"], top_->hierarchy());
}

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
  td3::Agent::Memory need = td3::Agent::memory(config.td3, spec.obs_dim, spec.act_dim);
  if (config.run.model == "systemc" && config.hw.flow == modules::Flow::overlapped) {
    // The trainer keeps the replay rows the steps until the next fence overwrite (trainer.h).
    int64_t rows = std::min<int64_t>(config.run.eval_every, config.td3.replay_capacity);
    if (config.run.checkpoint_every > 0) rows = std::min(rows, config.run.checkpoint_every);
    need.replay += static_cast<double>(rows) * td3::transition_words(spec.obs_dim, spec.act_dim) *
                   sizeof(float);
  }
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

}  // namespace td3sim
