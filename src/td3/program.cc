#include "td3/program.h"

#include <algorithm>

#include "td3/network.h"
#include "td3/optimizer.h"

namespace td3sim::td3 {

namespace {

// A stack's layers as the ops see them: layer l takes ins[l] input nodes to outs[l] outputs.
struct Layers {
  std::vector<int64_t> ins, outs;
  size_t size() const { return ins.size(); }
  int64_t params() const {  // weights and biases of the active nodes
    int64_t n = 0;
    for (size_t l = 0; l < size(); ++l) n += ins[l] * outs[l] + outs[l];
    return n;
  }
};

Layers all_nodes(const std::vector<int>& sizes) {
  Layers layers;
  for (size_t l = 0; l + 1 < sizes.size(); ++l) {
    layers.ins.push_back(sizes[l]);
    layers.outs.push_back(sizes[l + 1]);
  }
  return layers;
}

// The networks of an agent, whole and as TS's node subsets leave them to BP and the weight update
// (TwinCritic::choose_subsets: every trunk layer trains k of its K outputs, and the layer after
// it the same k inputs).
struct Networks {
  Layers actor, trunk, head;  // every node
  Layers trunk_bp, head_bp;   // the critic's BP and weight update
  Networks(const Td3Config& c, int obs_dim, int act_dim) {
    actor = all_nodes(stack_sizes(obs_dim, c.hidden, act_dim));
    const CriticSizes critic = critic_sizes(obs_dim + act_dim, c.hidden, c.critic);
    trunk = all_nodes(critic.trunk);
    head = all_nodes(critic.head);
    trunk_bp = trunk, head_bp = head;
    if (c.critic.topology == Topology::ts) {
      for (size_t l = 0; l < trunk.size(); ++l) {
        trunk_bp.outs[l] = c.critic.subset;
        if (l > 0) trunk_bp.ins[l] = c.critic.subset;
      }
      head_bp.ins[0] = c.critic.subset;
    }
  }
  int64_t critic_params() const { return trunk.params() + 2 * head.params(); }
};

// The agent's walk through one command, written down (agent.cc and network.h take the same
// steps and compute them).
class Walk {
 public:
  Walk(const Td3Config& config, int obs_dim, int act_dim)
      : config_(config),
        formats_(config.numerics.gemm_formats()),
        nets_(config, obs_dim, act_dim) {}

  void stage(Stage s, Net net) {
    program.emplace_back(s);
    net_ = net;
  }
  void on(Net net) { net_ = net; }
  template <class O>
  void op(const O& o) {
    program.emplace_back(o);
  }

  // Stack::forward of `layers` on `rows` rows.
  void forward(const Layers& layers, int64_t rows, int head = -1) {
    for (size_t l = 0; l < layers.size(); ++l) {
      gemm(GemmKind::forward, rows, layers.ins[l], layers.outs[l], head);
    }
  }
  // Stack::backward: from the last layer down, a weight gradient (param_grads) before the delta
  // below the layer (there is one below every layer but the first, and below the first when the
  // stack's input gradient is wanted).
  void backward(const Layers& layers, bool param_grads, bool input_grad, int head = -1) {
    const int64_t batch = config_.batch_size;
    for (size_t l = layers.size(); l-- > 0;) {
      if (param_grads) gemm(GemmKind::gradient, layers.ins[l], batch, layers.outs[l], head);
      if (l > 0 || input_grad) gemm(GemmKind::backward, batch, layers.outs[l], layers.ins[l], head);
    }
  }
  // TwinCritic::forward (both heads) or forward_q1.
  void critic_forward(bool both) {
    const int64_t batch = config_.batch_size;
    forward(nets_.trunk, batch);
    forward(nets_.head, batch, 0);
    if (both) forward(nets_.head, batch, 1);
  }

  const Networks& nets() const { return nets_; }
  Program program;

 private:
  void gemm(GemmKind kind, int64_t m, int64_t k, int64_t n, int head) {
    const numerics::GemmFormat& f = kind == GemmKind::forward    ? formats_.forward
                                    : kind == GemmKind::backward ? formats_.backward
                                                                 : formats_.gradient;
    program.emplace_back(GemmOp{kind, net_, m, k, n, f, head});
  }

  const Td3Config& config_;
  numerics::GemmFormats formats_;
  Networks nets_;
  Net net_ = Net::actor;
};

}  // namespace

Program training_program(const Td3Config& c, int obs_dim, int act_dim, bool updates_actor) {
  Walk w(c, obs_dim, act_dim);
  const Networks& n = w.nets();
  const int64_t batch = c.batch_size;
  w.stage(Stage::sample, Net::critic);
  w.op(sampling_noise_op(c, act_dim));
  w.op(sample_op(c, obs_dim, act_dim));
  w.stage(Stage::target_actor_fw, Net::actor_target);
  w.forward(n.actor, batch);
  w.stage(Stage::target_critic_fw, Net::critic_target);
  w.critic_forward(true);
  w.stage(Stage::critic_fw, Net::critic);
  w.critic_forward(true);
  w.stage(Stage::critic_loss, Net::critic);
  w.op(LossOp{critic_loss_op(batch)});
  w.stage(Stage::critic_bp, Net::critic);  // TwinCritic::backward, on the node subsets
  const bool trunk = n.trunk.size() > 0;
  w.backward(n.head_bp, true, trunk, 0);
  w.backward(n.head_bp, true, trunk, 1);
  w.backward(n.trunk_bp, true, false);
  w.stage(Stage::critic_wu, Net::critic);
  w.op(UpdateOp{
      optimizer_op(c.optimizer, Net::critic, n.trunk_bp.params() + 2 * n.head_bp.params())});
  if (!updates_actor) return std::move(w.program);

  w.stage(Stage::actor_fw, Net::actor);
  w.forward(n.actor, batch);
  w.on(Net::critic);
  w.critic_forward(false);
  w.stage(Stage::actor_loss, Net::critic);
  w.op(LossOp{actor_loss_op(batch)});
  w.stage(Stage::actor_bp, Net::critic);  // TwinCritic::input_grad_q1: every node, no gradients
  w.backward(n.head, false, true, 0);
  w.backward(n.trunk, false, true);
  w.on(Net::actor);
  w.backward(n.actor, true, false);
  w.stage(Stage::actor_wu, Net::actor);
  w.op(UpdateOp{optimizer_op(c.optimizer, Net::actor, n.actor.params())});
  w.stage(Stage::target_sync, Net::critic_target);
  w.op(UpdateOp{target_update_op(Net::critic_target, n.critic_params() + n.actor.params(),
                                 c.target_update == TargetUpdate::hard)});
  return std::move(w.program);
}

Program decision_program(const Td3Config& c, int obs_dim, int act_dim, bool random) {
  Walk w(c, obs_dim, act_dim);
  w.stage(Stage::decision, Net::actor);
  if (random) {
    w.op(random_action_op(act_dim));
  } else {
    w.forward(w.nets().actor, 1);
    w.op(exploration_noise_op(act_dim));
  }
  return std::move(w.program);
}

std::array<int64_t, kNetCount> network_params(const Td3Config& c, int obs_dim, int act_dim) {
  const Networks n(c, obs_dim, act_dim);
  std::array<int64_t, kNetCount> params{};
  params[static_cast<int>(Net::actor)] = params[static_cast<int>(Net::actor_target)] =
      n.actor.params();
  params[static_cast<int>(Net::critic)] = params[static_cast<int>(Net::critic_target)] =
      n.critic_params();
  return params;
}

namespace {

std::string format_name(const numerics::NumberFormat& f) {
  return f.kind == numerics::Kind::fp32 ? "fp32" : "bfp" + std::to_string(f.mantissa_bits);
}

std::string fp_text(const FpOp& f) {
  return std::string(net_name(f.net)) + " " + std::to_string(f.elements) + " elements × (" +
         std::to_string(f.multiplies) + " mul, " + std::to_string(f.adds) + " add, " +
         std::to_string(f.specials) + " special; " + std::to_string(f.words_read) + " read, " +
         std::to_string(f.words_written) + " written, " + std::to_string(f.gradient_words) +
         " gradient)";
}

struct Describe {
  std::string operator()(Stage s) const { return std::string("stage ") + stage_name(s); }
  std::string operator()(const GemmOp& g) const {
    static const char* const kinds[] = {"forward", "backward", "gradient"};
    return std::string("gemm ") + kinds[static_cast<int>(g.kind)] + " " + net_name(g.net) +
           (g.head >= 0 ? " head " + std::to_string(g.head) : std::string()) + " " +
           std::to_string(g.m) + "x" + std::to_string(g.k) + "x" + std::to_string(g.n) + " " +
           format_name(g.format.left) + "·" + format_name(g.format.right);
  }
  std::string operator()(const LossOp& l) const { return "loss " + fp_text(l.fp); }
  std::string operator()(const UpdateOp& u) const { return "update " + fp_text(u.fp); }
  std::string operator()(const NoiseOp& n) const {
    return "noise " + std::to_string(n.uniforms) + " uniforms, " + std::to_string(n.indices) +
           " indices, " + std::to_string(n.normals) + " normals";
  }
  std::string operator()(const SampleOp& s) const {
    return "sample " + std::to_string(s.transitions) + " × " +
           std::to_string(s.bytes_per_transition) + " bytes";
  }
};

}  // namespace

std::string describe(const Op& op) {
  return std::visit(Describe{}, op);
}

const Program& AgentDatapath::train() {
  train_.program.clear();
  agent_.set_sink(&train_);
  agent_.train();
  agent_.set_sink(nullptr);
  return train_.program;
}

const Program& AgentDatapath::decide(const std::vector<float>& state, bool random,
                                     std::vector<float>& action) {
  decide_.program.clear();
  agent_.set_sink(&decide_);
  action = random ? agent_.random_action() : agent_.explore(state);
  agent_.set_sink(nullptr);
  return decide_.program;
}

TimingDatapath::TimingDatapath(const Td3Config& config, int obs_dim, int act_dim)
    : config_(config),
      obs_dim_(obs_dim),
      act_dim_(act_dim),
      critic_only_(training_program(config, obs_dim, act_dim, false)),
      with_actor_(training_program(config, obs_dim, act_dim, true)),
      explore_(decision_program(config, obs_dim, act_dim, false)),
      random_(decision_program(config, obs_dim, act_dim, true)) {}

const Program& TimingDatapath::train() {
  const bool actor = next_train_updates_actor();
  ++iterations_;
  return actor ? with_actor_ : critic_only_;
}

const Program& TimingDatapath::decide(const std::vector<float>&, bool random,
                                      std::vector<float>& action) {
  action.assign(static_cast<size_t>(act_dim_), 0.0f);
  return random ? random_ : explore_;
}

}  // namespace td3sim::td3
