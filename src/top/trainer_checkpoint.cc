// The trainer's checkpoints: what a run directory's checkpoint/ holds (checkpoint.h's format),
// and a resume that verifies all of it before it writes anything.
#include <filesystem>
#include <fstream>

#include "top/files.h"
#include "top/run_dir.h"
#include "top/trainer.h"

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

void Trainer::save_checkpoint() {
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
  m["env"] = {
      {"time", es.time}, {"x_last", es.x_last}, {"episode_step", es.episode_step}, {"rng", es.rng}};
  w.commit(m);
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
  for (size_t i = 0; i < sources.size(); ++i) sources[i]->restore(saved[i].get<std::string>());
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
    top_->restore(c.value("accelerator"));
    cycles_rows_ = c.integer("cycles_rows", 0, kMax);
    csv_rows_.push_back({"cycles.csv", cycles_rows_});
  }
  for (const auto& [file, rows] : csv_rows_) check_csv(file, rows);
}

void Trainer::check_csv(const std::string& file, int64_t rows) const {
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

std::string Trainer::header_of(const std::string& file) const {
  if (file == "metrics.csv") return kMetricsHeader;
  if (file == "eval.csv") return kEvalHeader;
  return cycles_header();
}

}  // namespace td3sim
