// The trainer's checkpoints: what a run directory's checkpoint/ holds (checkpoint.h's format),
// and a resume that verifies all of it before it writes anything.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

#include "io/files.h"
#include "io/run_dir.h"
#include "run/trainer.h"

namespace td3sim {

namespace fs = std::filesystem;
using json = nlohmann::json;

std::vector<Trainer::Matrix> Trainer::matrices(td3::Dense<float>& d) {
  return {{"_w", &d.w, &d.w},
          {"_b", &d.b, &d.b},
          {"_w_state1", &d.w_state1, &d.w},
          {"_w_state2", &d.w_state2, &d.w},
          {"_b_state1", &d.b_state1, &d.b},
          {"_b_state2", &d.b_state2, &d.b}};
}

std::vector<const char*> Trainer::csv_files() const {
  std::vector<const char*> files = {"metrics.csv", "eval.csv"};
  if (top_) files.push_back("cycles.csv");
  return files;
}

Trainer::Snapshot Trainer::capture(int64_t protect) {
  fence();  // what is in flight takes effect on the agent first
  Snapshot s;
  s.step = step_;
  for_each_layer([&](const std::string& name, td3::Dense<float>& d) {
    for (const Matrix& x : matrices(d)) {
      s.floats.push_back({name + x.suffix,
                          {x.m->rows(), x.m->cols()},
                          std::vector<float>(x.m->data(), x.m->data() + x.m->size())});
    }
  });
  s.floats.push_back({"obs", {static_cast<int64_t>(obs_.size())}, obs_});
  env::EnvState es = env_->save_state();
  for (const auto& [name, v] : env_vectors(es)) {
    s.doubles.push_back({name, {static_cast<int64_t>(v->size())}, *v});
  }

  td3::ReplayBuffer& rb = agent_.replay();
  s.replay_size = rb.size();
  const int width = static_cast<int>(td3::transition_words(rb.obs_dim(), rb.act_dim()));
  for (int64_t i = 0; i < std::min<int64_t>(protect, rb.capacity()); ++i) {
    const int slot = static_cast<int>((rb.next() + i) % rb.capacity());
    if (slot >= rb.size()) continue;  // empty now: no row of the snapshot's buffer is there
    std::vector<float> row(width);
    rows(rb, slot, row.data(), /*to_buffer=*/false);
    s.kept.emplace_back(slot, std::move(row));
  }

  json& m = s.state;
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
  m["env"] = {
      {"time", es.time}, {"x_last", es.x_last}, {"episode_step", es.episode_step}, {"rng", es.rng}};
  return s;
}

void Trainer::rows(td3::ReplayBuffer& rb, int slot, float* packed, bool to_buffer) {
  const int o = rb.obs_dim(), a = rb.act_dim();
  const std::pair<float*, int> fields[] = {{rb.s().data() + int64_t{slot} * o, o},
                                           {rb.a().data() + int64_t{slot} * a, a},
                                           {rb.r().data() + slot, 1},
                                           {rb.s2().data() + int64_t{slot} * o, o},
                                           {rb.terminated().data() + slot, 1}};
  for (const auto& [field, n] : fields) {
    if (to_buffer) {
      std::copy(packed, packed + n, field);
    } else {
      std::copy(field, field + n, packed);
    }
    packed += n;
  }
}

void Trainer::write_checkpoint(const Snapshot& s) {
  fence();  // no store may still be on its way into the buffer
  // The rows the checkpoint counts must be on disk before it is.
  for (const char* f : csv_files()) fsync_file((dir_ / f).string());
  CheckpointWriter w(dir_.string());
  for (const auto& x : s.floats) w.add(x.name, x.values.data(), x.shape);
  for (const auto& x : s.doubles) w.add(x.name, x.values.data(), x.shape);

  // The replay buffer as the snapshot saw it: its kept rows go back into their slots while the
  // buffer is written, and the rows stored since come back after (also when a write fails).
  td3::ReplayBuffer& rb = agent_.replay();
  std::vector<std::pair<int, std::vector<float>>> swapped = s.kept;
  auto swap_kept = [&] {
    std::vector<float> now(swapped.empty() ? 0 : swapped.front().second.size());
    for (auto& [slot, row] : swapped) {
      rows(rb, slot, now.data(), /*to_buffer=*/false);
      rows(rb, slot, row.data(), /*to_buffer=*/true);
      row.swap(now);
    }
  };
  struct Restore {
    std::function<void()> fn;
    ~Restore() { fn(); }
  };
  swap_kept();
  {
    Restore back{swap_kept};
    const int64_t n = s.replay_size;
    w.add("replay_s", rb.s().data(), {n, rb.obs_dim()});
    w.add("replay_a", rb.a().data(), {n, rb.act_dim()});
    w.add("replay_r", rb.r().data(), {n, 1});
    w.add("replay_s2", rb.s2().data(), {n, rb.obs_dim()});
    w.add("replay_terminated", rb.terminated().data(), {n, 1});
  }
  w.commit(s.state);
}

bool Trainer::in_flight() const {
  return top_ && top_->overlapped();
}

bool Trainer::fences_at(int64_t step) const {
  const int64_t ck = config_.run.checkpoint_every;
  return step % config_.run.eval_every == 0 || (ck > 0 && step % ck == 0);
}

void Trainer::mark_drained() {
  if (!in_flight()) return;
  // Every step stores one transition, so until the next fence at most that many slots change.
  int64_t next = (step_ / config_.run.eval_every + 1) * config_.run.eval_every;
  if (const int64_t ck = config_.run.checkpoint_every; ck > 0) {
    next = std::min(next, (step_ / ck + 1) * ck);
  }
  drained_ = std::make_unique<Snapshot>(capture(next - step_));
}

std::vector<std::pair<std::string, std::vector<double>*>> Trainer::env_vectors(env::EnvState& es) {
  return {{"env_qpos", &es.qpos},
          {"env_qvel", &es.qvel},
          {"env_act", &es.act},
          {"env_qacc_warmstart", &es.qacc_warmstart}};
}

void Trainer::load_checkpoint() {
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

void Trainer::restore(const Checkpoint& c) {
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
  for (size_t i = 0; i < sources.size(); ++i) {
    if (!saved[i].is_string()) {
      c.refuse("'agent.random_sources' item " + std::to_string(i) +
               " is not a generator's state (allowed: text, as td3sim writes it)");
    }
    sources[i]->restore(saved[i].get<std::string>());
  }
  step_ = c.integer("step", 0, kMax);
  episode_ = c.integer("episode", 0, kMax);
  episode_return_ = c.number("episode_return");
  episode_length_ = static_cast<int>(c.integer("episode_length", 0, config_.env.max_episode_steps));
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
    try {
      top_->restore(c.value("accelerator"));
    } catch (const nlohmann::json::exception&) {
      c.refuse(
          "'accelerator' is not the accelerator's counters as td3sim writes them (a value "
          "is missing or of another type)");
    }
    cycles_rows_ = c.integer("cycles_rows", 0, kMax);
    csv_rows_.push_back({"cycles.csv", cycles_rows_});
  }
  for (const auto& [file, rows] : csv_rows_) check_csv(file, rows);
}

void Trainer::check_csv(const std::string& file, int64_t rows) const {
  const fs::path path = dir_ / file;
  std::istringstream in(read_if_regular(path.string()).value_or(""));
  std::string line;
  if (!std::getline(in, line)) {
    throw ConfigError("--resume: " + path.string() +
                      " is missing, empty or not a regular file (the checkpoint counts " +
                      std::to_string(rows) + " rows of it; restore the file to resume)");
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

std::string Trainer::header_of(const std::string& file) const {
  if (file == "metrics.csv") return kMetricsHeader;
  if (file == "eval.csv") return kEvalHeader;
  return cycles_header();
}

}  // namespace td3sim
