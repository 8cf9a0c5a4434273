#pragma once
// The TD3 iteration as a schedule of ops (paper Fig. 3). An op descriptor carries what a timing
// model needs (kind, shapes, formats, element and operation counts, which network), never data
// and never code. The golden agent computes each op itself and tells an OpSink what it computed,
// in order; td3/program.h records that as a Program (the ops of one command), or derives the same
// Program from the config alone, and the SystemC controller times a Program through its units.

#include <cstdint>
#include <optional>

#include "numerics/format.h"

namespace td3sim::td3 {

// The steps of one full iteration, in the order the agent takes them.
enum class Stage {
  decision,          // s_t in, main actor FW on it (batch 1), exploration noise
  store,             // the transition into the replay buffer
  sample,            // batch indices, smoothing noise and TS subsets (LFSR), batch from HBM
  target_actor_fw,   // π'(s')
  target_critic_fw,  // Q1', Q2' on (s', a')
  critic_fw,         // Q1, Q2 on (s, a)
  critic_loss,       // y, Qi − y and dL/dQi (loss unit)
  critic_bp,         // critics' BP: deltas and weight gradients
  critic_wu,         // optimizer step of the critics (WUU)
  actor_fw,          // π(s), then Q1(s, π(s))
  actor_loss,        // −mean Q1 and its gradient (loss unit)
  actor_bp,          // dQ1/da through the critic, then the actor's BP
  actor_wu,          // optimizer step of the actor (WUU)
  target_sync,       // θ' ← τ θ + (1 − τ) θ' (WUU)
};
inline constexpr int kStageCount = 14;

// The coarser phases that reports group cycles by (with the host side's host and pcie); the
// sample phase holds all replay-buffer traffic (store and sample).
enum class Phase { decision, sample, forward, backward, loss, weight_update, target_sync };
inline constexpr int kPhaseCount = 7;

Phase phase_of(Stage s);
// The buffer plan: how long a stage's GEMM results live in the intermediate buffer. What BP needs
// stays until its BP has run: the batch and the actor step's activations until the iteration
// ends (nullopt), the critic step's FW activations until critic_bp ends; the decision's, the
// target networks' activations and BP's deltas are dead once their own stage ends.
inline std::optional<Stage> results_die_after(Stage s) {
  switch (s) {
    case Stage::decision:
    case Stage::target_actor_fw:
    case Stage::target_critic_fw:
    case Stage::critic_bp:
    case Stage::actor_bp:
      return s;
    case Stage::critic_fw:
      return Stage::critic_bp;
    default:
      return std::nullopt;
  }
}

// Whether the main actor's weights are final for this iteration from the start of stage `s` on
// (so a decision may be served there and see what it would see after the iteration): always in
// an iteration that does not step the actor, else from target_sync on (it writes only targets).
inline bool policy_settled(Stage s, bool iteration_updates_actor) {
  return !iteration_updates_actor || s == Stage::target_sync;
}
const char* stage_name(Stage s);
const char* phase_name(Phase p);

// The networks whose weights the weight buffer holds.
enum class Net { actor, actor_target, critic, critic_target };
inline constexpr int kNetCount = 4;
const char* net_name(Net n);

// Which of the three training GEMMs (numerics formats: forward, backward, gradient).
enum class GemmKind { forward, backward, gradient };

// C (M×N) = A (M×K) · B (K×N) on the systolic array. For forward and backward B is a weight
// matrix (the stationary operand, from the weight buffer) and A streams from the intermediate
// buffer; for gradient both come from the intermediate buffer and C goes to the gradient buffer.
struct GemmOp {
  GemmKind kind = GemmKind::forward;
  Net net = Net::actor;
  int64_t m = 0, k = 0, n = 0;
  numerics::GemmFormat format;  // the operands' formats (fp32 by default)
  int head = -1;  // a twin critic's own layers: 0 (Q1) or 1 (Q2); -1: shared or another network
  bool operator==(const GemmOp& o) const {
    return kind == o.kind && net == o.net && m == o.m && k == o.k && n == o.n &&
           format == o.format && head == o.head;
  }
};

// fp32 work for the loss unit or the WUU: `elements` values, each taking `multiplies` and
// `adds` fp32 operations (divides and square roots count as `specials`).
struct FpOp {
  Net net = Net::critic;
  int64_t elements = 0;
  int multiplies = 0, adds = 0, specials = 0;
  int64_t words_read = 0, words_written = 0;  // fp32 words moved per element in total
  // Of words_read, those that are weight gradients (an optimizer step: one per parameter, and
  // the gradients are dead after it); the rest are weights, optimizer state or targets.
  int64_t gradient_words = 0;
  bool operator==(const FpOp& o) const {
    return net == o.net && elements == o.elements && multiplies == o.multiplies && adds == o.adds &&
           specials == o.specials && words_read == o.words_read &&
           words_written == o.words_written && gradient_words == o.gradient_words;
  }
};

// Random numbers drawn from the LFSR unit.
struct NoiseOp {
  int64_t uniforms = 0;  // uniform reals (random actions): one 16-bit word each
  int64_t indices = 0;   // uniform integers below n (batch indices, TS subsets): two words each
  int64_t normals = 0;   // Gaussians: the Irwin-Hall sum of 12 words each
  bool operator==(const NoiseOp& o) const {
    return uniforms == o.uniforms && indices == o.indices && normals == o.normals;
  }
};

// Transitions read from the replay buffer.
struct SampleOp {
  int64_t transitions = 0;
  int64_t bytes_per_transition = 0;
  bool operator==(const SampleOp& o) const {
    return transitions == o.transitions && bytes_per_transition == o.bytes_per_transition;
  }
};

// The ops whose descriptors the agent and td3/program.h both build, so each exists once.
// The loss unit per sample, critics: 6 multiplies and 6 adds (min, γ·, (1 − term)·, + r; Qi − y;
// 2/B ·; squares and their sums), reading Q1', Q2', r, 1 − term, Q1, Q2, writing dL/dQ1, dL/dQ2.
inline FpOp critic_loss_op(int64_t batch) {
  return FpOp{Net::critic, batch, 6, 6, 0, 6, 2};
}
// The actor: −mean Q1 (an add per sample), reading Q1, writing its gradient.
inline FpOp actor_loss_op(int64_t batch) {
  return FpOp{Net::actor, batch, 0, 1, 0, 1, 1};
}
// The decision's exploration noise, and a random start step's uniform action.
inline NoiseOp exploration_noise_op(int64_t act_dim) {
  return NoiseOp{0, 0, act_dim};
}
inline NoiseOp random_action_op(int64_t act_dim) {
  return NoiseOp{act_dim, 0, 0};
}

// What the agent tells as it computes: each stage as it begins and each op once computed, in
// order. The default sink ignores them (the golden agent alone).
class OpSink {
 public:
  virtual ~OpSink() = default;
  virtual void stage(Stage) {}
  virtual void gemm(const GemmOp&) {}
  virtual void loss(const FpOp&) {}
  virtual void update(const FpOp&) {}  // WUU: optimizer step, target update
  virtual void noise(const NoiseOp&) {}
  virtual void sample(const SampleOp&) {}
};

}  // namespace td3sim::td3
