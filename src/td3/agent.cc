#include "td3/agent.h"

#include <algorithm>

namespace td3sim::td3 {

namespace {

enum Stream : uint64_t { kInit = 1, kExplore, kSmooth, kSample, kSubset, kRounding };

}  // namespace

NoiseOp sampling_noise_op(const Td3Config& config, int act_dim) {
  const CriticShape& shape = config.critic;
  const int64_t subset_draws =
      shape.topology == Topology::ts ? int64_t{shape.shared_layers} * shape.subset : 0;
  const int64_t batch = config.batch_size;
  return NoiseOp{0, batch + subset_draws, batch * act_dim};
}

SampleOp sample_op(const Td3Config& config, int obs_dim, int act_dim) {
  return SampleOp{config.batch_size,
                  static_cast<int64_t>(sizeof(float)) * transition_words(obs_dim, act_dim)};
}

Agent::Memory Agent::memory(const Td3Config& config, int obs_dim, int act_dim) {
  constexpr double kFloat = sizeof(float);
  Memory m;
  m.replay = double(config.replay_capacity) * double(transition_words(obs_dim, act_dim)) * kFloat;
  // Each Dense: w, b, their gradients and two optimizer states (6 copies of the parameters),
  // and y and delta for a batch. The critic has two heads; every network has a target copy.
  auto stack = [&](int in, int out) {
    double bytes = 0;
    const std::vector<int> sizes = stack_sizes(in, config.hidden, out);
    for (size_t l = 1; l < sizes.size(); ++l) {
      const double params = (double(sizes[l - 1]) + 1) * sizes[l];
      bytes += (6 * params + 2.0 * config.batch_size * sizes[l]) * kFloat;
    }
    return bytes;
  };
  m.networks = 2 * (stack(obs_dim, act_dim) + 2 * stack(obs_dim + act_dim, 1));
  return m;
}

Agent::Agent(const Td3Config& config, int obs_dim, int act_dim, float max_action, uint64_t seed)
    : config_(config),
      obs_dim_(obs_dim),
      act_dim_(act_dim),
      max_action_(max_action),
      actor_(stack_sizes(obs_dim, config.hidden, act_dim), Activation::tanh, max_action),
      critic_(obs_dim + act_dim, config.hidden, config.critic),
      replay_(config.replay_capacity, obs_dim, act_dim),
      explore_rng_(config.rng, seed, kExplore),
      smooth_rng_(config.rng, seed, kSmooth),
      sample_rng_(config.rng, seed, kSample),
      subset_rng_(config.rng, seed, kSubset),
      rounding_rng_(seed ^ (kRounding << 56)) {
  numerics::Rng init(seed ^ (kInit << 56));
  actor_.init(init);
  critic_.init(init);
  actor_target_ = actor_;
  critic_target_ = critic_;
  kernels_.formats = config.numerics.gemm_formats();
  kernels_.rng = &rounding_rng_;
  // Stochastic rounding draws from one stream in GEMM order, so its heads stay in order.
  bool stochastic = false;
  for (const numerics::NumberFormat* f :
       {&config.numerics.forward, &config.numerics.backward, &config.numerics.gradient}) {
    stochastic |= f->kind == numerics::Kind::bfp && f->rounding == numerics::Rounding::stochastic;
  }
  if (config.threads >= 2 && !stochastic) pair_ = std::make_unique<PairRunner>();
  kernels_.pair = pair_.get();
}

std::vector<RandomSource*> Agent::random_sources() {
  return {&explore_rng_, &smooth_rng_, &sample_rng_, &subset_rng_};
}

void Agent::set_sink(OpSink* sink) {
  sink_ = sink ? sink : &nobody_;
  kernels_.sink = sink;
  kernels_.pair = sink ? nullptr : pair_.get();  // a sink is told of the ops in order
}

void Agent::stage(Stage s, Net net) {
  sink_->stage(s);
  kernels_.net = net;
}

int64_t Agent::updated_params(const std::vector<Dense<float>*>& layers) const {
  int64_t n = 0;
  for (const Dense<float>* d : layers) n += td3::updated_params(*d);
  return n;
}

Mat<float> Agent::policy(const Mat<float>& s) {
  return actor_.forward(s, kernels_);
}

Mat<float> Agent::concat(const Mat<float>& s, const Mat<float>& a) const {
  Mat<float> sa(s.rows(), s.cols() + a.cols());
  sa << s, a;
  return sa;
}

std::vector<float> Agent::act(const std::vector<float>& obs) {
  const Mat<float> s = Eigen::Map<const Mat<float>>(obs.data(), 1, obs_dim_);
  OpSink* const saved = kernels_.sink;
  kernels_.sink = nullptr;  // evaluation is not the accelerator's work
  const Mat<float> a = policy(s);
  kernels_.sink = saved;
  return {a.data(), a.data() + act_dim_};
}

std::vector<float> Agent::explore(const std::vector<float>& obs) {
  stage(Stage::decision, Net::actor);
  const Mat<float> s = Eigen::Map<const Mat<float>>(obs.data(), 1, obs_dim_);
  const Mat<float> pi = policy(s);
  std::vector<float> a(pi.data(), pi.data() + act_dim_);
  sink_->noise(exploration_noise_op(act_dim_));
  const double sigma = config_.exploration_noise * max_action_;
  for (float& v : a) {
    v = std::clamp(v + static_cast<float>(sigma * explore_rng_.normal()), -max_action_,
                   max_action_);
  }
  return a;
}

std::vector<float> Agent::random_action() {
  stage(Stage::decision, Net::actor);
  sink_->noise(random_action_op(act_dim_));
  std::vector<float> a(act_dim_);
  for (float& v : a) v = static_cast<float>(explore_rng_.uniform(-max_action_, max_action_));
  return a;
}

void Agent::store(const std::vector<float>& s, const std::vector<float>& a, float r,
                  const std::vector<float>& s2, bool terminated) {
  replay_.add(s.data(), a.data(), r, s2.data(), terminated);
}

TrainInfo Agent::train() {
  const int B = config_.batch_size;
  stage(Stage::sample, Net::critic);
  sink_->noise(sampling_noise_op(config_, act_dim_));
  sink_->sample(sample_op(config_, obs_dim_, act_dim_));

  indices_.resize(B);
  for (uint32_t& i : indices_) i = sample_rng_.below(static_cast<uint32_t>(replay_.size()));
  replay_.gather(indices_, batch_);

  Mat<float> smoothing(B, act_dim_);
  const double sigma = config_.policy_noise * max_action_;
  for (Eigen::Index i = 0; i < smoothing.size(); ++i) {
    smoothing.data()[i] = static_cast<float>(sigma * smooth_rng_.normal());
  }
  critic_.choose_subsets([this](uint32_t n) { return subset_rng_.below(n); });
  return train_on(batch_, smoothing);
}

TrainInfo Agent::train_on(const Batch& b, const Mat<float>& smoothing) {
  ++iterations_;
  const int B = static_cast<int>(b.s.rows());
  TrainInfo info;

  // Target: a' = clip(π'(s') + clip(noise, ±c·max), ±max); y = r + γ (1 − term) min(Q1', Q2').
  stage(Stage::target_actor_fw, Net::actor_target);
  const float clip = static_cast<float>(config_.noise_clip) * max_action_;
  Mat<float> a2 = actor_target_.forward(b.s2, kernels_);
  a2 = (a2 + smoothing.cwiseMax(-clip).cwiseMin(clip)).cwiseMax(-max_action_).cwiseMin(max_action_);
  Mat<float> tq1, tq2;
  stage(Stage::target_critic_fw, Net::critic_target);
  critic_target_.forward(concat(b.s2, a2), kernels_, tq1, tq2);

  Mat<float> q1, q2;
  stage(Stage::critic_fw, Net::critic);
  critic_.forward(concat(b.s, b.a), kernels_, q1, q2);

  // Critics: L = mean (Q1 − y)² + mean (Q2 − y)², dL/dQi = 2 (Qi − y) / B (the loss unit).
  stage(Stage::critic_loss, Net::critic);
  sink_->loss(critic_loss_op(B));
  const Mat<float> y =
      b.r + (static_cast<float>(config_.gamma) * b.not_done.cwiseProduct(tq1.cwiseMin(tq2)));
  Mat<float> e1 = q1 - y;
  Mat<float> e2 = q2 - y;
  info.critic_loss = e1.squaredNorm() / B + e2.squaredNorm() / B;
  e1 *= 2.0f / B;
  e2 *= 2.0f / B;
  stage(Stage::critic_bp, Net::critic);
  critic_.backward(e1, e2, kernels_);

  stage(Stage::critic_wu, Net::critic);
  ++critic_steps_;
  const std::vector<Dense<float>*> critic_layers = critic_.layers();
  sink_->update(optimizer_op(config_.optimizer, Net::critic, updated_params(critic_layers)));
  {  // element by element, layer by layer: the two halves of the list at once give the same bits
    const size_t half = critic_layers.size() / 2;
    auto step = [&](size_t from, size_t to) {
      for (size_t i = from; i < to; ++i) {
        optimizer_step(*critic_layers[i], config_.optimizer, critic_steps_);
      }
    };
    run_both(
        kernels_.pair, [&] { step(0, half); }, [&] { step(half, critic_layers.size()); });
  }

  if (iterations_ % config_.policy_delay == 0) {
    // Actor: L = −mean Q1(s, π(s)) through the updated Q1; dL/da from Q1's input gradient.
    stage(Stage::actor_fw, Net::actor);
    const Mat<float> a_pi = policy(b.s);
    kernels_.net = Net::critic;
    const Mat<float>& q = critic_.forward_q1(concat(b.s, a_pi), kernels_);
    stage(Stage::actor_loss, Net::critic);
    sink_->loss(actor_loss_op(B));
    info.actor_loss = -q.sum() / B;
    const Mat<float> dq = Mat<float>::Constant(B, 1, -1.0f / B);
    stage(Stage::actor_bp, Net::critic);
    const Mat<float> dsa = critic_.input_grad_q1(dq, kernels_);
    kernels_.net = Net::actor;
    actor_.backward(dsa.rightCols(act_dim_), kernels_, Backprop{true, false, false});

    stage(Stage::actor_wu, Net::actor);
    ++actor_steps_;
    std::vector<Dense<float>*> at, as;
    for (Dense<float>& d : actor_target_.layers()) at.push_back(&d);
    for (Dense<float>& d : actor_.layers()) as.push_back(&d);
    sink_->update(optimizer_op(config_.optimizer, Net::actor, updated_params(as)));
    for (Dense<float>* d : as) optimizer_step(*d, config_.optimizer, actor_steps_);
    info.actor_updated = true;

    stage(Stage::target_sync, Net::critic_target);
    const bool hard = config_.target_update == TargetUpdate::hard;
    const float tau = hard ? 1.0f : static_cast<float>(config_.tau);
    int64_t all = 0;
    for (const Dense<float>* d : critic_layers) all += d->w.size() + d->b.size();
    for (const Dense<float>* d : as) all += d->w.size() + d->b.size();
    sink_->update(target_update_op(Net::critic_target, all, hard));
    soft_update(critic_target_.layers(), critic_layers, tau);
    soft_update(at, as, tau);
  }
  return info;
}

}  // namespace td3sim::td3
