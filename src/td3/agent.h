#pragma once
// The golden TD3 agent (Fujimoto et al.; the paper's Algorithm 1), in fp32 with the configured
// number formats on the network GEMMs. One train() is one training iteration:
//   sample B transitions; a' = clip(π'(s') + clip(σ̃·N, ±c), ±max); y = r + γ (1 − term) min Q'i
//   (loss unit, fp32); critics: L = Σi mean (Qi − y)², BP on the TS node subsets, optimizer step;
//   every policy_delay-th iteration: actor on −mean Q1(s, π(s)) through the just-updated Q1,
//   optimizer step, then the target update (soft τ, or a hard copy).
// Every random number comes from the agent's RandomSources, so one seed fixes the run.
// The agent computes every op itself and tells its OpSink (td3/schedule.h), when it has one, each
// stage and op as it goes: that is the program the SystemC model times (td3/program.h).

#include <cstdint>
#include <memory>
#include <vector>

#include "numerics/format.h"
#include "td3/network.h"
#include "td3/optimizer.h"
#include "td3/random_source.h"
#include "td3/replay_buffer.h"
#include "td3/schedule.h"

namespace td3sim::td3 {

enum class TargetUpdate { soft, hard };

// Which number format each of the three training GEMMs uses (both operands alike); the loss
// unit and the optimizer stay fp32.
struct NumericsConfig {
  numerics::NumberFormat forward;   // activations × weights (decision and training FW)
  numerics::NumberFormat backward;  // deltas × weightsᵀ (BP)
  numerics::NumberFormat gradient;  // inputsᵀ × deltas (weight gradients)
  int accumulator_bits = 0;         // 0: exact integer accumulation; 2..64: saturating
  // The format the PEs must take: fp32 if any GEMM is fp32, else the widest BFP mantissa.
  numerics::NumberFormat widest() const {
    numerics::NumberFormat w = forward;
    for (const numerics::NumberFormat* f : {&forward, &backward, &gradient}) {
      if (f->kind == numerics::Kind::fp32) return *f;
      if (f->mantissa_bits > w.mantissa_bits) w = *f;
    }
    return w;
  }
  numerics::GemmFormats gemm_formats() const {
    return {numerics::same_format(forward, accumulator_bits),
            numerics::same_format(backward, accumulator_bits),
            numerics::same_format(gradient, accumulator_bits)};
  }
};

// The agent part of a run config (configs/td3/*.yaml): TD3's hyperparameters, the critic
// topology and the number formats. Defaults are the reference TD3 with the paper's RMSprop.
struct Td3Config {
  std::vector<int> hidden = {256, 256};             // hidden widths of the actor and of each critic
  CriticShape critic;                               // separate, or shared layers (ts, hs)
  OptimizerConfig optimizer;                        // actor and critics alike
  int batch_size = 256;                             // transitions per training iteration
  double gamma = 0.99;                              // discount
  double tau = 0.005;                               // soft target update rate
  TargetUpdate target_update = TargetUpdate::soft;  // soft: τ; hard: copy (Algorithm 1, line 9)
  int policy_delay = 2;            // d: actor and target update every d-th iteration
  int start_steps = 25000;         // uniform random actions before learning starts
  double exploration_noise = 0.1;  // σ of the exploration noise, times max_action
  double policy_noise = 0.2;       // σ of the target-policy smoothing, times max_action
  double noise_clip = 0.5;         // clip of the smoothing noise, times max_action
  int replay_capacity = 1000000;   // transitions the replay buffer holds
  RngKind rng = RngKind::lfsr16;   // the accelerator's LFSR, or a software PRNG
  NumericsConfig numerics;         // forward, backward and gradient GEMM formats
  int threads = 1;  // 2: the twin critics' heads at once (golden agent only; same results)
};

// The sample stage's ops: the LFSR's batch indices, TS node-subset draws and smoothing noise, and
// the batch from the replay buffer (the agent's and td3/program.h's, so each exists once).
NoiseOp sampling_noise_op(const Td3Config& config, int act_dim);
SampleOp sample_op(const Td3Config& config, int obs_dim, int act_dim);

struct TrainInfo {
  float critic_loss = 0;
  float actor_loss = 0;  // valid when actor_updated
  bool actor_updated = false;
};

class Agent {
 public:
  Agent(const Td3Config& config, int obs_dim, int act_dim, float max_action, uint64_t seed);

  // What an agent of `config` allocates, in bytes, before it is built (an upper bound: every
  // layer's parameters, gradients and optimizer state in the four networks, a batch of
  // activations per layer, and the replay buffer).
  struct Memory {
    double replay = 0, networks = 0;
  };
  static Memory memory(const Td3Config& config, int obs_dim, int act_dim);

  // Who is told of the ops (a td3::Recorder, or null: nobody); not owned.
  void set_sink(OpSink* sink);

  // The deterministic policy π(s) (evaluation: the sink is not told).
  std::vector<float> act(const std::vector<float>& obs);
  // π(s) + N(0, (σ·max)²), clipped to ±max (decision stage).
  std::vector<float> explore(const std::vector<float>& obs);
  // Uniform in ±max (the random start steps).
  std::vector<float> random_action();

  void store(const std::vector<float>& s, const std::vector<float>& a, float r,
             const std::vector<float>& s2, bool terminated);
  TrainInfo train();

  const Td3Config& config() const { return config_; }
  int64_t iterations() const { return iterations_; }
  // Whether the next train() steps the actor (every policy_delay-th iteration).
  bool next_train_updates_actor() const { return (iterations_ + 1) % config_.policy_delay == 0; }
  float max_action() const { return max_action_; }

  // The whole state, for checkpoints and for the SystemC model.
  Stack<float>& actor() { return actor_; }
  Stack<float>& actor_target() { return actor_target_; }
  TwinCritic<float>& critic() { return critic_; }
  TwinCritic<float>& critic_target() { return critic_target_; }
  ReplayBuffer& replay() { return replay_; }
  std::vector<RandomSource*> random_sources();  // explore, smooth, sample, subset
  numerics::Rng& rounding_rng() { return rounding_rng_; }
  void set_iterations(int64_t n) { iterations_ = n; }
  int64_t actor_steps() const { return actor_steps_; }
  int64_t critic_steps() const { return critic_steps_; }
  void set_optimizer_steps(int64_t actor, int64_t critic) {
    actor_steps_ = actor, critic_steps_ = critic;
  }

  // One training iteration on a given batch (the PyTorch cross-check's entry point);
  // `smoothing` is the target-policy noise before clipping (B×act, already × σ̃).
  TrainInfo train_on(const Batch& batch, const Mat<float>& smoothing);

 private:
  Mat<float> policy(const Mat<float>& s);  // π(s) for a batch
  void stage(Stage s, Net net);            // tells the sink; later GEMMs belong to `net`
  int64_t updated_params(const std::vector<Dense<float>*>& layers) const;
  Mat<float> concat(const Mat<float>& s, const Mat<float>& a) const;

  Td3Config config_;
  int obs_dim_, act_dim_;
  float max_action_;
  Stack<float> actor_, actor_target_;
  TwinCritic<float> critic_, critic_target_;
  ReplayBuffer replay_;
  RandomSource explore_rng_, smooth_rng_, sample_rng_, subset_rng_;
  numerics::Rng rounding_rng_;
  Kernels<float> kernels_;
  std::unique_ptr<PairRunner> pair_;  // td3.threads 2, without stochastic rounding
  OpSink* sink_ = &nobody_;
  OpSink nobody_;
  int64_t iterations_ = 0, actor_steps_ = 0, critic_steps_ = 0;
  Batch batch_;
  std::vector<uint32_t> indices_;
};

}  // namespace td3sim::td3
