#pragma once
// The TD3 iteration as a schedule of ops (paper Fig. 3). The golden agent walks it and hands each
// op, with the code that computes it, to an Executor:
//  - the default Executor runs the code at once (the functional model);
//  - the SystemC controller routes each op to the module that owns it (a GEMM to the systolic
//    array, the loss to the loss unit, an optimizer step to the WUU), which runs the very same
//    code and annotates its cycles.
// So the math exists once; the executor adds placement, timing and activity. Op descriptors
// carry what a timing model needs (shapes, formats, element and operation counts), never data.

#include <cstdint>
#include <optional>
#include <type_traits>
#include <utility>

#include "numerics/format.h"

namespace td3sim::td3 {

// A non-owning reference to a callable (the op's computation), valid for the call it is passed to.
class Compute {
 public:
  template <class F, class = std::enable_if_t<!std::is_same_v<std::decay_t<F>, Compute>>>
  Compute(F&& f)  // NOLINT: implicit, so that a lambda can be passed directly
      : object_(const_cast<void*>(static_cast<const void*>(&f))),
        call_([](void* o) { (*static_cast<std::remove_reference_t<F>*>(o))(); }) {}
  void operator()() const { call_(object_); }

 private:
  void* object_;
  void (*call_)(void*);
};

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
  const numerics::GemmFormat* format = nullptr;
  int head = -1;  // a twin critic's own layers: 0 (Q1) or 1 (Q2); -1: shared or another network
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
};

// Random numbers drawn from the LFSR unit.
struct NoiseOp {
  int64_t uniforms = 0;  // uniform reals (random actions): one 16-bit word each
  int64_t indices = 0;   // uniform integers below n (batch indices, TS subsets): two words each
  int64_t normals = 0;   // Gaussians: the Irwin-Hall sum of 12 words each
};

// Transitions read from the replay buffer.
struct SampleOp {
  int64_t transitions = 0;
  int64_t bytes_per_transition = 0;
};

class Executor {
 public:
  virtual ~Executor() = default;
  virtual void stage(Stage) {}
  virtual void gemm(const GemmOp&, Compute compute) { compute(); }
  virtual void loss(const FpOp&, Compute compute) { compute(); }
  virtual void update(const FpOp&, Compute compute) { compute(); }  // WUU: optimizer, target sync
  virtual void noise(const NoiseOp&) {}
  virtual void sample(const SampleOp&) {}
};

// The executor that runs every op at once, with no timing (the golden agent's own).
Executor& direct_executor();

}  // namespace td3sim::td3
