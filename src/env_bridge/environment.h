#pragma once
// td3sim's MuJoCo environments: Hopper, HalfCheetah, Walker2d and Ant (111-dim) with the
// Gymnasium v4 semantics of shared/reference/mujoco_envs.md, plus InvertedPendulum.
//
// Contract: reset(seed) reseeds the env's own Rng and returns the first observation; step()
// copies the action into ctrl unclipped (MuJoCo clamps it to ctrlrange), runs frame_skip
// mj_steps, mj_rnePostConstraint, then computes reward terms, `terminated` (unhealthy) and
// `truncated` (step max_episode_steps of the episode) apart. Not modelled: rendering, and
// bit-identity with Gymnasium's PCG64 reset noise (same distributions, td3sim's own stream).

#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "numerics/random.h"

struct mjModel_;
struct mjData_;

namespace td3sim::env {

// The environment part of a run config (configs/envs/*.yaml).
struct EnvConfig {
  std::string name = "hopper";  // hopper | half_cheetah | walker2d | ant | inverted_pendulum
  std::string model;  // MJCF file; empty: the env's built-in model; relative: in models dir
  int max_episode_steps = 1000;             // steps after which an episode is truncated (TimeLimit)
  std::optional<double> reset_noise_scale;  // reset noise scale s; unset: the env's v4 default
  bool terminate_when_unhealthy = true;     // end the episode when the robot becomes unhealthy
  double host_step_us = 50.0;  // host time of one step (MuJoCo, reward, obs) for the SystemC
                               // model's FIPS; configs/envs/ give this machine's measurement
};

// A bad model file, a model that does not fit the env, or a bad action.
class EnvError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The fixed facts of one environment (reference facts sheet, §1).
struct EnvSpec {
  std::string name;
  std::string model_file;  // built-in model, relative to the models directory
  int frame_skip;
  int obs_dim;
  int act_dim;
  int nq, nv, nu;  // what the model must compile to
  double forward_reward_weight;
  double ctrl_cost_weight;
  double healthy_reward;
  double contact_cost_weight;
  double reset_noise_scale;
  bool qvel_noise_normal;  // qvel noise s*N(0,1) (true) or U(-s, s) (false)
};

// Every term of one step's reward: reward = forward + healthy - ctrl_cost - contact_cost.
struct RewardTerms {
  double forward = 0.0;
  double healthy = 0.0;
  double ctrl_cost = 0.0;
  double contact_cost = 0.0;
  double total() const { return forward + healthy - ctrl_cost - contact_cost; }
};

struct StepInfo {
  double x_position = 0.0;  // after the step (qpos[0], or Ant's torso xpos.x)
  double x_velocity = 0.0;  // (x_after - x_before) / dt
  RewardTerms terms;
};

struct StepResult {
  std::vector<double> obs;
  double reward = 0.0;
  bool terminated = false;  // the robot became unhealthy: no bootstrap past this state
  bool truncated = false;   // the time limit ended the episode
  StepInfo info;
};

// Everything the next steps depend on, for bit-exact checkpoints: MuJoCo's integration state
// plus the solver warm start, the x of the last step (Ant's comes from the last internal RK4
// evaluation, not from qpos), the episode step and the reset-noise stream.
struct EnvState {
  std::vector<double> qpos, qvel, act, qacc_warmstart;
  double time = 0.0;
  double x_last = 0.0;
  int episode_step = 0;
  std::string rng;
};

// Names of the environments td3sim provides, in the order `td3sim envs` lists them.
const std::vector<std::string>& env_names();

// The spec of a named environment; throws EnvError naming the allowed names.
const EnvSpec& env_spec(const std::string& name);

// The models directory compiled into td3sim (src/env_bridge/models).
std::string default_models_dir();

class Environment {
 public:
  // For subclasses: loads the model of `spec` (or config.model) and checks its dimensions.
  Environment(const EnvSpec& spec, const EnvConfig& config, const std::string& models_dir);
  virtual ~Environment();
  Environment(const Environment&) = delete;
  Environment& operator=(const Environment&) = delete;

  // Builds the environment named in config.name and loads its model (EnvError with MuJoCo's
  // own message if the model cannot be loaded, or naming what does not fit the env).
  static std::unique_ptr<Environment> make(const EnvConfig& config,
                                           const std::string& models_dir = default_models_dir());

  const EnvSpec& spec() const { return spec_; }
  const std::string& model_path() const { return model_path_; }
  double dt() const;  // model timestep x frame_skip
  double reset_noise_scale() const { return noise_scale_; }
  int episode_step() const { return episode_step_; }
  // The action box: each actuator's ctrlrange.
  std::vector<double> action_low() const;
  std::vector<double> action_high() const;

  // Reseeds the reset-noise stream and starts an episode.
  std::vector<double> reset(uint64_t seed);
  // Starts the next episode, continuing the reset-noise stream.
  std::vector<double> reset();
  StepResult step(const std::vector<double>& action);

  // Direct state access (tests, checkpoints): set_state writes qpos/qvel and runs mj_forward.
  void set_state(const std::vector<double>& qpos, const std::vector<double>& qvel);
  std::vector<double> qpos() const;
  std::vector<double> qvel() const;
  virtual bool is_healthy() const { return true; }
  virtual std::vector<double> observation() const = 0;

  EnvState save_state() const;
  void restore_state(const EnvState& state);

  const mjModel_* model() const { return model_; }
  const mjData_* data() const { return data_; }

 protected:
  virtual double x_position() const;  // the x whose rate is the forward velocity
  virtual double contact_cost() const { return 0.0; }

  mjModel_* model_ = nullptr;
  mjData_* data_ = nullptr;

 private:
  const EnvSpec& spec_;
  EnvConfig config_;
  std::string model_path_;
  double noise_scale_;
  numerics::Rng rng_;
  int episode_step_ = 0;
  double x_last_ = 0.0;  // x_position() after the last reset, set_state or step
};

// The raw-physics fingerprint used to check a model against the facts sheet (§9): load, reset,
// forward, then 1000 mj_steps with ctrl[i] = 0.5 sin(0.01 t + i).
struct PhysicsFingerprint {
  int nq, nv, nu, nbody;
  double total_mass, timestep;
  double qpos0, qpos1, qpos2;  // final qpos[0..2]
  double qpos_sum, qpos_wsum;  // sum qpos[i], sum (i+1) qpos[i]
};
PhysicsFingerprint physics_fingerprint(const std::string& model_path, int steps = 1000);

}  // namespace td3sim::env
