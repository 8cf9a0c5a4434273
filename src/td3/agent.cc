#include "td3/agent.h"

#include <algorithm>

namespace td3sim::td3 {

namespace {

enum Stream : uint64_t { kInit = 1, kExplore, kSmooth, kSample, kSubset, kRounding };

std::vector<int> actor_sizes(int obs, const std::vector<int>& hidden, int act) {
  std::vector<int> sizes = {obs};
  sizes.insert(sizes.end(), hidden.begin(), hidden.end());
  sizes.push_back(act);
  return sizes;
}

}  // namespace

Agent::Memory Agent::memory(const Td3Config& config, int obs_dim, int act_dim) {
  constexpr double kFloat = sizeof(float);
  Memory m;
  m.replay = double(config.replay_capacity) * double(transition_words(obs_dim, act_dim)) * kFloat;
  // Each Dense: w, b, their gradients and two optimizer states (6 copies of the parameters),
  // and y and delta for a batch. The critic has two heads; every network has a target copy.
  auto stack = [&](int in, int out) {
    double bytes = 0;
    std::vector<int> sizes = {in};
    sizes.insert(sizes.end(), config.hidden.begin(), config.hidden.end());
    sizes.push_back(out);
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
      actor_(actor_sizes(obs_dim, config.hidden, act_dim), Activation::tanh, max_action),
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

void Agent::set_executor(Executor* executor) {
  exec_ = executor ? executor : &direct_executor();
  kernels_.executor = executor;
  kernels_.pair = executor ? nullptr : pair_.get();  // an executor sees the ops in order
}

void Agent::stage(Stage s, Net net) {
  exec_->stage(s);  // first: an executor may serve a decision here (serve_decision_between)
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
  Executor* const saved = kernels_.executor;
  kernels_.executor = nullptr;
  const Mat<float> a = policy(s);
  kernels_.executor = saved;
  return {a.data(), a.data() + act_dim_};
}

std::vector<float> Agent::explore(const std::vector<float>& obs) {
  stage(Stage::decision, Net::actor);
  const Mat<float> s = Eigen::Map<const Mat<float>>(obs.data(), 1, obs_dim_);
  const Mat<float> pi = policy(s);
  std::vector<float> a(pi.data(), pi.data() + act_dim_);
  exec_->noise(NoiseOp{0, 0, act_dim_});
  const double sigma = config_.exploration_noise * max_action_;
  for (float& v : a) {
    v = std::clamp(v + static_cast<float>(sigma * explore_rng_.normal()), -max_action_,
                   max_action_);
  }
  return a;
}

std::vector<float> Agent::random_action() {
  stage(Stage::decision, Net::actor);
  exec_->noise(NoiseOp{act_dim_, 0, 0});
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
  const CriticShape& shape = config_.critic;
  const int64_t subset_draws =
      shape.topology == Topology::ts ? int64_t{shape.shared_layers} * shape.subset : 0;
  exec_->noise(NoiseOp{0, B + subset_draws, int64_t{B} * act_dim_});
  exec_->sample(
      SampleOp{B, static_cast<int64_t>(sizeof(float)) * transition_words(obs_dim_, act_dim_)});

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

  // Critics: L = mean (Q1 − y)² + mean (Q2 − y)², dL/dQi = 2 (Qi − y) / B. Per sample the loss
  // unit does 6 multiplies and 6 adds (min, γ·, (1 − term)·, + r; Qi − y; 2/B ·; squares and
  // their sums), reading Q1', Q2', r, 1 − term, Q1, Q2 and writing the two gradients.
  stage(Stage::critic_loss, Net::critic);
  Mat<float> e1, e2;
  exec_->loss(FpOp{Net::critic, B, 6, 6, 0, 6, 2}, [&] {
    const Mat<float> y =
        b.r + (static_cast<float>(config_.gamma) * b.not_done.cwiseProduct(tq1.cwiseMin(tq2)));
    e1 = q1 - y;
    e2 = q2 - y;
    info.critic_loss = e1.squaredNorm() / B + e2.squaredNorm() / B;
    e1 *= 2.0f / B;
    e2 *= 2.0f / B;
  });
  stage(Stage::critic_bp, Net::critic);
  critic_.backward(e1, e2, kernels_);

  stage(Stage::critic_wu, Net::critic);
  ++critic_steps_;
  const std::vector<Dense<float>*> critic_layers = critic_.layers();
  exec_->update(optimizer_op(config_.optimizer, Net::critic, updated_params(critic_layers)), [&] {
    // Element by element, layer by layer: the two halves of the list at once give the same bits.
    const size_t half = critic_layers.size() / 2;
    auto step = [&](size_t from, size_t to) {
      for (size_t i = from; i < to; ++i) {
        optimizer_step(*critic_layers[i], config_.optimizer, critic_steps_);
      }
    };
    run_both(
        kernels_.pair, [&] { step(0, half); }, [&] { step(half, critic_layers.size()); });
  });

  if (iterations_ % config_.policy_delay == 0) {
    // Actor: L = −mean Q1(s, π(s)) through the updated Q1; dL/da from Q1's input gradient.
    stage(Stage::actor_fw, Net::actor);
    const Mat<float> a_pi = policy(b.s);
    kernels_.net = Net::critic;
    const Mat<float>& q = critic_.forward_q1(concat(b.s, a_pi), kernels_);
    stage(Stage::actor_loss, Net::critic);
    Mat<float> dq;
    exec_->loss(FpOp{Net::actor, B, 0, 1, 0, 1, 1}, [&] {
      info.actor_loss = -q.sum() / B;
      dq = Mat<float>::Constant(B, 1, -1.0f / B);
    });
    stage(Stage::actor_bp, Net::critic);
    const Mat<float> dsa = critic_.input_grad_q1(dq, kernels_);
    kernels_.net = Net::actor;
    actor_.backward(dsa.rightCols(act_dim_), kernels_, Backprop{true, false, false});

    stage(Stage::actor_wu, Net::actor);
    ++actor_steps_;
    std::vector<Dense<float>*> at, as;
    for (Dense<float>& d : actor_target_.layers()) at.push_back(&d);
    for (Dense<float>& d : actor_.layers()) as.push_back(&d);
    exec_->update(optimizer_op(config_.optimizer, Net::actor, updated_params(as)), [&] {
      for (Dense<float>* d : as) optimizer_step(*d, config_.optimizer, actor_steps_);
    });
    info.actor_updated = true;

    stage(Stage::target_sync, Net::critic_target);
    const bool hard = config_.target_update == TargetUpdate::hard;
    const float tau = hard ? 1.0f : static_cast<float>(config_.tau);
    int64_t all = 0;
    for (const Dense<float>* d : critic_layers) all += d->w.size() + d->b.size();
    for (const Dense<float>* d : as) all += d->w.size() + d->b.size();
    exec_->update(target_update_op(Net::critic_target, all, hard), [&] {
      soft_update(critic_target_.layers(), critic_layers, tau);
      soft_update(at, as, tau);
    });
  }
  return info;
}

}  // namespace td3sim::td3
