#include "env_bridge/environment.h"

#include <mujoco/mujoco.h>

#include <array>
#include <cctype>
#include <cmath>
#include <filesystem>

namespace td3sim::env {

namespace {

std::string resolve_model_path(const EnvSpec& spec, const EnvConfig& config,
                               const std::string& models_dir) {
  const std::filesystem::path file = config.model.empty() ? spec.model_file : config.model;
  return file.is_absolute() ? file.string() : (std::filesystem::path(models_dir) / file).string();
}

// MuJoCo's default error handler prints "Press Enter to exit", waits on stdin and writes
// MUJOCO_LOG.TXT into the working directory; td3sim's throws instead, so a model that fails in
// simulation (a stack too small, say) ends the command with one line. MuJoCo is built with
// unwind tables, so the exception crosses its C frames; the mjData it leaves is not used again.
void install_error_handler() {
  static const bool installed = [] {
    mju_user_error = [](const char* message) {
      std::string m = message;
      for (char& c : m) c = c == '\n' ? ' ' : c;
      throw EnvError("MuJoCo error: " + m);
    };
    return true;
  }();
  (void)installed;
}

mjModel* load_model(const std::string& path) {
  install_error_handler();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {  // a FIFO would block mj_loadXML
    throw EnvError("model file '" + path + "' does not exist or is not a regular file");
  }
  std::array<char, 1024> error{};
  mjModel* model = mj_loadXML(path.c_str(), nullptr, error.data(), static_cast<int>(error.size()));
  if (model == nullptr) {
    // MuJoCo's message spans lines ("XML Error: ...\nElement 'geom', line 3\n"): keep it on one.
    std::string message = error.data();
    while (!message.empty() && std::isspace(static_cast<unsigned char>(message.back()))) {
      message.pop_back();
    }
    for (char& c : message) c = c == '\n' ? ' ' : c;
    throw EnvError("cannot load model '" + path + "': MuJoCo says: " + message);
  }
  return model;
}

}  // namespace

std::string default_models_dir() {
  // The source tree's while it is there (a build), else where `cmake --install` put them.
  static const std::string dir = [] {
    std::error_code ec;
    if (std::filesystem::is_directory(TD3SIM_MODEL_DIR, ec)) return TD3SIM_MODEL_DIR;
    return TD3SIM_INSTALLED_DATA_DIR "/models";
  }();
  return dir;
}

Environment::Environment(const EnvSpec& spec, const EnvConfig& config,
                         const std::string& models_dir)
    : spec_(spec),
      config_(config),
      model_path_(resolve_model_path(spec, config, models_dir)),
      noise_scale_(config.reset_noise_scale.value_or(spec.reset_noise_scale)) {
  model_ = load_model(model_path_);
  const auto require = [&](const char* what, int have, int need) {
    if (have != need) {
      mj_deleteModel(model_);
      throw EnvError("model '" + model_path_ + "' has " + what + "=" + std::to_string(have) +
                     " but " + spec_.name + " needs " + what + "=" + std::to_string(need));
    }
  };
  require("nq", model_->nq, spec_.nq);
  require("nv", model_->nv, spec_.nv);
  require("nu", model_->nu, spec_.nu);
  data_ = mj_makeData(model_);
  mj_forward(model_, data_);
}

Environment::~Environment() {
  mj_deleteData(data_);
  mj_deleteModel(model_);
}

double Environment::dt() const {
  return model_->opt.timestep * spec_.frame_skip;
}

std::vector<double> Environment::action_low() const {
  std::vector<double> low(model_->nu);
  for (int i = 0; i < model_->nu; ++i) low[i] = model_->actuator_ctrlrange[2 * i];
  return low;
}

std::vector<double> Environment::action_high() const {
  std::vector<double> high(model_->nu);
  for (int i = 0; i < model_->nu; ++i) high[i] = model_->actuator_ctrlrange[2 * i + 1];
  return high;
}

double Environment::x_position() const {
  return data_->qpos[0];
}

std::vector<double> Environment::reset(uint64_t seed) {
  rng_.seed(seed);
  return reset();
}

std::vector<double> Environment::reset() {
  mj_resetData(model_, data_);
  const double s = noise_scale_;
  for (int i = 0; i < model_->nq; ++i) data_->qpos[i] = model_->qpos0[i] + rng_.uniform(-s, s);
  for (int i = 0; i < model_->nv; ++i) {
    data_->qvel[i] = spec_.qvel_noise_normal ? s * rng_.normal() : rng_.uniform(-s, s);
  }
  mj_forward(model_, data_);
  episode_step_ = 0;
  x_last_ = x_position();
  return observation();
}

StepResult Environment::step(const std::vector<double>& action) {
  if (static_cast<int>(action.size()) != spec_.act_dim) {
    throw EnvError(spec_.name + ": action has " + std::to_string(action.size()) +
                   " values, expected " + std::to_string(spec_.act_dim));
  }
  double sum_sq = 0.0;
  for (int i = 0; i < spec_.act_dim; ++i) {
    if (!std::isfinite(action[i])) {
      throw EnvError(spec_.name + ": action[" + std::to_string(i) + "] is not finite");
    }
    data_->ctrl[i] = action[i];
    sum_sq += action[i] * action[i];
  }

  const double x_before = x_last_;
  try {
    for (int k = 0; k < spec_.frame_skip; ++k) mj_step(model_, data_);
  } catch (const EnvError& e) {  // from the error handler: name the model
    throw EnvError("model '" + model_path_ + "': " + e.what());
  }
  mj_rnePostConstraint(model_, data_);
  const double x_after = x_position();
  x_last_ = x_after;

  StepResult r;
  r.info.x_position = x_after;
  r.info.x_velocity = (x_after - x_before) / dt();
  const bool healthy = is_healthy();
  RewardTerms& t = r.info.terms;
  t.forward = spec_.forward_reward_weight * r.info.x_velocity;
  t.healthy = (healthy || config_.terminate_when_unhealthy) ? spec_.healthy_reward : 0.0;
  t.ctrl_cost = spec_.ctrl_cost_weight * sum_sq;
  t.contact_cost = contact_cost();
  r.reward = t.total();
  r.terminated = config_.terminate_when_unhealthy && !healthy;
  ++episode_step_;
  r.truncated = episode_step_ >= config_.max_episode_steps;
  r.obs = observation();
  return r;
}

void Environment::set_state(const std::vector<double>& qpos, const std::vector<double>& qvel) {
  if (static_cast<int>(qpos.size()) != model_->nq || static_cast<int>(qvel.size()) != model_->nv) {
    throw EnvError(spec_.name + ": set_state needs " + std::to_string(model_->nq) + " qpos and " +
                   std::to_string(model_->nv) + " qvel values");
  }
  std::copy(qpos.begin(), qpos.end(), data_->qpos);
  std::copy(qvel.begin(), qvel.end(), data_->qvel);
  mj_forward(model_, data_);
  x_last_ = x_position();
}

EnvState Environment::save_state() const {
  EnvState s;
  s.qpos = qpos();
  s.qvel = qvel();
  s.act.assign(data_->act, data_->act + model_->na);
  s.qacc_warmstart.assign(data_->qacc_warmstart, data_->qacc_warmstart + model_->nv);
  s.time = data_->time;
  s.x_last = x_last_;
  s.episode_step = episode_step_;
  s.rng = rng_.state();
  return s;
}

void Environment::restore_state(const EnvState& s) {
  if (static_cast<int>(s.act.size()) != model_->na ||
      static_cast<int>(s.qacc_warmstart.size()) != model_->nv) {
    throw EnvError(spec_.name + ": saved state does not fit the model");
  }
  set_state(s.qpos, s.qvel);
  std::copy(s.act.begin(), s.act.end(), data_->act);
  data_->time = s.time;
  mj_forward(model_, data_);
  std::copy(s.qacc_warmstart.begin(), s.qacc_warmstart.end(), data_->qacc_warmstart);
  x_last_ = s.x_last;
  episode_step_ = s.episode_step;
  rng_.set_state(s.rng);
}

std::vector<double> Environment::qpos() const {
  return {data_->qpos, data_->qpos + model_->nq};
}

std::vector<double> Environment::qvel() const {
  return {data_->qvel, data_->qvel + model_->nv};
}

PhysicsFingerprint physics_fingerprint(const std::string& model_path, int steps) {
  mjModel* m = load_model(model_path);
  mjData* d = mj_makeData(m);
  mj_resetData(m, d);
  mj_forward(m, d);
  for (int t = 0; t < steps; ++t) {
    for (int i = 0; i < m->nu; ++i) d->ctrl[i] = 0.5 * std::sin(0.01 * t + i);
    mj_step(m, d);
  }
  PhysicsFingerprint f{};
  f.nq = m->nq;
  f.nv = m->nv;
  f.nu = m->nu;
  f.nbody = m->nbody;
  for (int b = 0; b < m->nbody; ++b) f.total_mass += m->body_mass[b];
  f.timestep = m->opt.timestep;
  f.qpos0 = d->qpos[0];
  f.qpos1 = m->nq > 1 ? d->qpos[1] : 0.0;
  f.qpos2 = m->nq > 2 ? d->qpos[2] : 0.0;
  for (int i = 0; i < m->nq; ++i) {
    f.qpos_sum += d->qpos[i];
    f.qpos_wsum += (i + 1) * d->qpos[i];
  }
  mj_deleteData(d);
  mj_deleteModel(m);
  return f;
}

}  // namespace td3sim::env
