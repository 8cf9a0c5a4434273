#pragma once
// The networks of TD3 as data: dense layers (eq. 1-2 of the paper), stacks of them, and the
// twin critics with their sharing topologies. Templated on the scalar so that the same code runs
// in float with the accelerator's number formats and in double for finite-difference checks.
//
// Layer l: y = act(x W + b), W in×out (the weight-stationary array's K×N operand), b 1×out.
// Backward: delta = dy ⊙ act'(y); dW = xᵀ delta (the gradient GEMM), db = Σ_rows delta,
// dx = delta Wᵀ (the backward GEMM). The three GEMMs go through Kernels, which apply the
// configured number formats; bias, activations, loss and optimizer stay in the scalar type.
//
// Node subsets (TS topologies): a layer may carry `cols` (its output nodes that BP and WU touch)
// and `rows` (its input nodes that WU touches). In BP, deltas of unselected output nodes are
// zero; the optimizer leaves unselected weights and their state alone.

#include <Eigen/Core>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <stdexcept>
#include <type_traits>
#include <vector>

#include "numerics/gemm.h"
#include "numerics/random.h"
#include "td3/pair_runner.h"
#include "td3/schedule.h"

namespace td3sim::td3 {

template <class S>
using Mat = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// The three GEMMs of training, writing into `out` (whose storage is reused from call to call).
// Float: the configured formats (numerics/); double: exact Eigen products.
template <class S>
struct Kernels;

// The part of a GEMM the hardware computes when node subsets (TS) leave rows or columns of the
// result unused: its extent as M, K, N (a negative value: the operand's full size). The math is
// unchanged (unused results are zeroed by the caller); only the op told to the sink shrinks.
struct Extent {
  int64_t m = -1, k = -1, n = -1;
};

template <>
struct Kernels<double> {
  int head = -1;               // unused in double (see Kernels<float>)
  PairRunner* pair = nullptr;  // unused in double
  void forward(const Mat<double>& x, const Mat<double>& w, Mat<double>& out) const {
    out.noalias() = x * w;
  }
  void backward(const Mat<double>& d, const Mat<double>& w, Mat<double>& out,
                const Extent& = {}) const {
    out.noalias() = d * w.transpose();
  }
  void gradient(const Mat<double>& x, const Mat<double>& d, Mat<double>& out,
                const Extent& = {}) const {
    out.noalias() = x.transpose() * d;
  }
};

// Each GEMM is told to `sink` (td3/schedule.h), when there is one, as an op of network `net`, and
// computed at once.
template <>
struct Kernels<float> {
  numerics::GemmFormats formats;  // fp32 by default
  numerics::Rng* rng = nullptr;   // for stochastic rounding
  OpSink* sink = nullptr;         // told of every GEMM; null: nobody
  Net net = Net::actor;           // the network whose GEMMs these are (set by the agent)
  int head = -1;                  // twin critics: the head (0: Q1, 1: Q2), else -1
  PairRunner* pair = nullptr;     // twin critics' heads at once on two threads (td3.threads 2)

  void forward(const Mat<float>& x, const Mat<float>& w, Mat<float>& out) const {
    run(GemmKind::forward, x, w, formats.forward, out);
  }
  void backward(const Mat<float>& d, const Mat<float>& w, Mat<float>& out,
                const Extent& extent = {}) const {
    run(GemmKind::backward, d, w.transpose(), formats.backward, out, extent);
  }
  void gradient(const Mat<float>& x, const Mat<float>& d, Mat<float>& out,
                const Extent& extent = {}) const {
    run(GemmKind::gradient, x.transpose(), d, formats.gradient, out, extent);
  }

 private:
  // An operand is a matrix or the transpose of one (backward: Wᵀ; gradient: xᵀ).
  template <class X>
  static constexpr bool is_transpose = !std::is_same_v<X, Mat<float>>;
  template <class X>
  static const Mat<float>& stored(const X& x) {
    if constexpr (is_transpose<X>) {
      return x.nestedExpression();
    } else {
      return x;
    }
  }
  template <class X>
  static const Mat<float>& plain(const X& x, Mat<float>& scratch) {
    if constexpr (is_transpose<X>) {
      numerics::transpose(x.nestedExpression(), scratch);
      return scratch;
    } else {
      return x;
    }
  }

  template <class A, class B>
  void run(GemmKind kind, const A& a, const B& b, const numerics::GemmFormat& f, Mat<float>& out,
           const Extent& extent = {}) const {
    if (sink) {
      auto pick = [](int64_t active, Eigen::Index all) { return active >= 0 ? active : all; };
      sink->gemm(GemmOp{kind, net, pick(extent.m, a.rows()), pick(extent.k, a.cols()),
                        pick(extent.n, b.cols()), f, head});
    }
    if (f.left.kind == numerics::Kind::fp32 && f.right.kind == numerics::Kind::fp32) {
      numerics::fp32_gemm(stored(a), is_transpose<A>, stored(b), is_transpose<B>, out);
      return;
    }
    // A transposed operand is transposed into this thread's scratch (binding the expression
    // to gemm's Ref would allocate a fresh temporary, and page-fault it, on every call).
    thread_local Mat<float> a_scratch, b_scratch;
    const Mat<float>& pa = plain(a, a_scratch);
    const Mat<float>& pb = plain(b, b_scratch);
    if (rng) {
      numerics::gemm(pa, pb, f, *rng, out);
    } else {
      numerics::gemm(pa, pb, f, out);
    }
  }
};

enum class Activation { relu, linear, tanh };  // tanh: scaled by the stack's output scale

template <class S>
struct Dense {
  Mat<S> w, b;                                    // parameters: in×out, 1×out
  Mat<S> dw, db;                                  // gradients of the last backward
  Mat<S> w_state1, b_state1, w_state2, b_state2;  // optimizer state (RMSprop: 1; Adam: 1, 2)
  std::vector<uint8_t> rows, cols;                // node subsets; empty: all
  Activation act = Activation::relu;
  Mat<S> y;      // output of the last forward (for tanh: before the stack's output scale)
  Mat<S> delta;  // scratch of the last backward

  int in() const { return static_cast<int>(w.rows()); }
  int out() const { return static_cast<int>(w.cols()); }
};

// What a backward pass computes.
struct Backprop {
  bool param_grads = true;  // dW, db (training); false: only the input gradient (actor path)
  bool input_grad = false;  // dx for the layer below the stack
  bool subsets = true;      // apply the node subsets
};

template <class S>
class Stack {
 public:
  Stack() = default;
  // sizes = {in, h1, ..., out}; every layer ReLU except the last, which gets `last`.
  Stack(const std::vector<int>& sizes, Activation last, S output_scale = 1);

  // PyTorch's nn.Linear default: W and b uniform in ±1/sqrt(fan_in).
  void init(numerics::Rng& rng);

  const Mat<S>& forward(const Mat<S>& x, const Kernels<S>& k);
  // dy: gradient at the output; returns dx when bp.input_grad (valid until the next call),
  // else an empty matrix.
  const Mat<S>& backward(const Mat<S>& dy, const Kernels<S>& k, const Backprop& bp);

  std::vector<Dense<S>>& layers() { return layers_; }
  const std::vector<Dense<S>>& layers() const { return layers_; }
  bool empty() const { return layers_.empty(); }
  S output_scale() const { return output_scale_; }

 private:
  const Mat<S>& input_of(size_t l) const { return l == 0 ? input_ : layers_[l - 1].y; }

  std::vector<Dense<S>> layers_;
  S output_scale_ = 1;
  Mat<S> input_;   // input of the last forward
  Mat<S> scaled_;  // output_scale · tanh output, when the scale is not 1
  Mat<S> dx_;      // input gradient of the last backward
};

// The critic topologies of Table II.
enum class Topology {
  separate,  // TD3-ori: two independent critics
  ts,        // topology sharing: first n hidden layers shared, K wide, BP/WU on k of K
  hs,        // hard sharing: first n hidden layers shared, K wide, all nodes trained
};

struct CriticShape {
  Topology topology = Topology::separate;
  int shared_layers = 1;   // n (ts, hs)
  int shared_width = 300;  // K (ts, hs)
  int subset = 256;        // k (ts)
};

// Layer widths {in, h1, ..., out} of a stack.
inline std::vector<int> stack_sizes(int in, const std::vector<int>& hidden, int out) {
  std::vector<int> sizes = {in};
  sizes.insert(sizes.end(), hidden.begin(), hidden.end());
  sizes.push_back(out);
  return sizes;
}

// The layer widths of a twin critic on input `in`: its shared trunk's (empty when separate: the
// first shared_layers hidden layers, K wide) and each head's (the rest, down to one Q value).
struct CriticSizes {
  std::vector<int> trunk, head;
};
CriticSizes critic_sizes(int in, const std::vector<int>& hidden, const CriticShape& shape);

// Q1 and Q2 on input [s, a]: a shared trunk (empty when separate) and two heads.
template <class S>
class TwinCritic {
 public:
  TwinCritic() = default;
  TwinCritic(int in, const std::vector<int>& hidden, const CriticShape& shape);
  void init(numerics::Rng& rng);

  // Forward of both critics; q1 and q2 are B×1.
  void forward(const Mat<S>& sa, const Kernels<S>& k, Mat<S>& q1, Mat<S>& q2);
  // Forward of Q1 alone (the actor's objective).
  const Mat<S>& forward_q1(const Mat<S>& sa, const Kernels<S>& k);
  // Parameter gradients of L given dL/dQ1 and dL/dQ2 (after forward), on the node subsets.
  void backward(const Mat<S>& dq1, const Mat<S>& dq2, const Kernels<S>& k);
  // dQ1/d[s, a] scaled by dq1 (after forward_q1), through every node, no parameter gradients.
  const Mat<S>& input_grad_q1(const Mat<S>& dq1, const Kernels<S>& k);

  // Draws this iteration's k-of-K node subsets of every shared layer (ts only).
  template <class Draw>  // Draw(n) -> uniform integer in [0, n)
  void choose_subsets(Draw&& draw);

  std::vector<Dense<S>*> layers();  // every layer: trunk, head 1, head 2
  const CriticShape& shape() const { return shape_; }

 private:
  CriticShape shape_;
  Stack<S> trunk_;
  Stack<S> heads_[2];
  Mat<S> dh_;  // gradient at the trunk's output
};

// θ' ← τ θ + (1 − τ) θ' for every parameter (τ = 1: hard synchronisation).
template <class S>
void soft_update(std::vector<Dense<S>*> target, const std::vector<Dense<S>*>& source, S tau);

// ---- template definitions (float and double are used) ---------------------------------------

template <class S>
Stack<S>::Stack(const std::vector<int>& sizes, Activation last, S output_scale)
    : output_scale_(output_scale) {
  for (size_t l = 0; l + 1 < sizes.size(); ++l) {
    Dense<S> d;
    d.w = Mat<S>::Zero(sizes[l], sizes[l + 1]);
    d.b = Mat<S>::Zero(1, sizes[l + 1]);
    d.act = l + 2 == sizes.size() ? last : Activation::relu;
    layers_.push_back(std::move(d));
  }
}

template <class S>
void Stack<S>::init(numerics::Rng& rng) {
  for (Dense<S>& d : layers_) {
    const double bound = 1.0 / std::sqrt(static_cast<double>(d.in()));
    for (Eigen::Index i = 0; i < d.w.size(); ++i) {
      d.w.data()[i] = static_cast<S>(rng.uniform(-bound, bound));
    }
    for (Eigen::Index i = 0; i < d.b.size(); ++i) {
      d.b.data()[i] = static_cast<S>(rng.uniform(-bound, bound));
    }
  }
}

template <class S>
const Mat<S>& Stack<S>::forward(const Mat<S>& x, const Kernels<S>& k) {
  input_ = x;
  for (size_t l = 0; l < layers_.size(); ++l) {
    Dense<S>& d = layers_[l];
    k.forward(input_of(l), d.w, d.y);
    d.y.rowwise() += d.b.row(0);
    switch (d.act) {
      case Activation::relu:
        d.y = d.y.cwiseMax(S(0));
        break;
      case Activation::tanh:
        d.y = d.y.array().tanh();
        break;
      case Activation::linear:
        break;
    }
  }
  if (layers_.back().act == Activation::tanh && output_scale_ != S(1)) {
    scaled_ = layers_.back().y * output_scale_;
    return scaled_;
  }
  return layers_.back().y;
}

template <class S>
const Mat<S>& Stack<S>::backward(const Mat<S>& dy, const Kernels<S>& k, const Backprop& bp) {
  const Mat<S>* upstream = &dy;  // dL/d(output of layer l)
  for (size_t l = layers_.size(); l-- > 0;) {
    Dense<S>& d = layers_[l];
    switch (d.act) {
      case Activation::relu:
        d.delta = (d.y.array() > S(0)).select(upstream->array(), S(0));
        break;
      case Activation::tanh:
        d.delta = (*upstream * output_scale_).cwiseProduct((S(1) - d.y.array().square()).matrix());
        break;
      case Activation::linear:
        d.delta = *upstream;
        break;
    }
    if (bp.subsets && !d.cols.empty()) {
      for (int j = 0; j < d.out(); ++j) {
        if (!d.cols[j]) d.delta.col(j).setZero();
      }
    }
    // With TS subsets the hardware computes only the chosen nodes' deltas and gradients.
    const auto active = [&](const std::vector<uint8_t>& mask, int all) -> int64_t {
      return bp.subsets && !mask.empty() ? std::count(mask.begin(), mask.end(), 1) : all;
    };
    const int64_t outs = active(d.cols, d.out()), ins = active(d.rows, d.in());
    auto gradient = [&] {
      k.gradient(input_of(l), d.delta, d.dw, Extent{ins, -1, outs});
      d.db = d.delta.colwise().sum();
      if (bp.subsets && !d.rows.empty()) {
        for (int i = 0; i < d.in(); ++i) {
          if (!d.rows[i]) d.dw.row(i).setZero();
        }
      }
    };
    // Layer l−1's delta is scratch here: the next step overwrites it.
    Mat<S>* const downstream = l > 0 ? &layers_[l - 1].delta : bp.input_grad ? &dx_ : nullptr;
    auto delta = [&] { k.backward(d.delta, d.w, *downstream, Extent{-1, outs, ins}); };
    // The weight gradient and the delta below read the same delta and write apart: at once.
    if (bp.param_grads && downstream) {
      run_both(k.pair, gradient, delta);
    } else if (bp.param_grads) {
      gradient();
    } else if (downstream) {
      delta();
    }
    if (l > 0) upstream = &layers_[l - 1].delta;
  }
  if (!bp.input_grad) dx_.resize(0, 0);
  return dx_;
}

inline CriticSizes critic_sizes(int in, const std::vector<int>& hidden, const CriticShape& shape) {
  CriticSizes sizes;
  sizes.head = {in};
  if (shape.topology != Topology::separate) {
    if (shape.shared_layers < 1 || shape.shared_layers > static_cast<int>(hidden.size())) {
      throw std::invalid_argument("critic.shared_layers must be between 1 and the hidden depth");
    }
    sizes.trunk = {in};
    for (int l = 0; l < shape.shared_layers; ++l) sizes.trunk.push_back(shape.shared_width);
    sizes.head = {shape.shared_width};
  }
  const int first_own = shape.topology == Topology::separate ? 0 : shape.shared_layers;
  for (size_t l = first_own; l < hidden.size(); ++l) sizes.head.push_back(hidden[l]);
  sizes.head.push_back(1);
  return sizes;
}

template <class S>
TwinCritic<S>::TwinCritic(int in, const std::vector<int>& hidden, const CriticShape& shape)
    : shape_(shape) {
  const CriticSizes sizes = critic_sizes(in, hidden, shape);
  if (!sizes.trunk.empty()) trunk_ = Stack<S>(sizes.trunk, Activation::relu);
  heads_[0] = Stack<S>(sizes.head, Activation::linear);
  heads_[1] = Stack<S>(sizes.head, Activation::linear);
}

template <class S>
void TwinCritic<S>::init(numerics::Rng& rng) {
  trunk_.init(rng);
  heads_[0].init(rng);
  heads_[1].init(rng);
}

// The kernels for head i: its GEMMs are tagged with the head, so that the controller may time the
// two heads side by side.
template <class S>
Kernels<S> head_kernels(const Kernels<S>& k, int i) {
  Kernels<S> h = k;
  h.head = i;
  h.pair = nullptr;  // the heads themselves take the pair (one job per thread)
  return h;
}

template <class S>
void TwinCritic<S>::forward(const Mat<S>& sa, const Kernels<S>& k, Mat<S>& q1, Mat<S>& q2) {
  const Mat<S>& h = trunk_.empty() ? sa : trunk_.forward(sa, k);
  run_both(
      k.pair, [&] { q1 = heads_[0].forward(h, head_kernels(k, 0)); },
      [&] { q2 = heads_[1].forward(h, head_kernels(k, 1)); });
}

template <class S>
const Mat<S>& TwinCritic<S>::forward_q1(const Mat<S>& sa, const Kernels<S>& k) {
  const Mat<S>& h = trunk_.empty() ? sa : trunk_.forward(sa, k);
  return heads_[0].forward(h, head_kernels(k, 0));
}

template <class S>
void TwinCritic<S>::backward(const Mat<S>& dq1, const Mat<S>& dq2, const Kernels<S>& k) {
  const Backprop heads_bp{true, !trunk_.empty(), true};
  const Mat<S>* dh[2] = {nullptr, nullptr};
  run_both(
      k.pair, [&] { dh[0] = &heads_[0].backward(dq1, head_kernels(k, 0), heads_bp); },
      [&] { dh[1] = &heads_[1].backward(dq2, head_kernels(k, 1), heads_bp); });
  if (trunk_.empty()) return;
  dh_ = *dh[0] + *dh[1];
  trunk_.backward(dh_, k, Backprop{true, false, true});
}

template <class S>
const Mat<S>& TwinCritic<S>::input_grad_q1(const Mat<S>& dq1, const Kernels<S>& k) {
  const Backprop bp{false, true, false};
  const Mat<S>& dh = heads_[0].backward(dq1, head_kernels(k, 0), bp);
  return trunk_.empty() ? dh : trunk_.backward(dh, k, bp);
}

template <class S>
template <class Draw>
void TwinCritic<S>::choose_subsets(Draw&& draw) {
  if (shape_.topology != Topology::ts) return;
  const int K = shape_.shared_width;
  const int k = shape_.subset;
  std::vector<int> order(K);
  auto& trunk = trunk_.layers();
  for (size_t l = 0; l < trunk.size(); ++l) {
    std::iota(order.begin(), order.end(), 0);
    std::vector<uint8_t> chosen(K, 0);
    for (int i = 0; i < k; ++i) {  // partial Fisher-Yates: k distinct of K
      std::swap(order[i], order[i + static_cast<int>(draw(static_cast<uint32_t>(K - i)))]);
      chosen[order[i]] = 1;
    }
    trunk[l].cols = chosen;
    if (l + 1 < trunk.size()) {
      trunk[l + 1].rows = chosen;
    } else {
      heads_[0].layers().front().rows = chosen;
      heads_[1].layers().front().rows = chosen;
    }
  }
}

template <class S>
std::vector<Dense<S>*> TwinCritic<S>::layers() {
  std::vector<Dense<S>*> all;
  for (Stack<S>* s : {&trunk_, &heads_[0], &heads_[1]}) {
    for (Dense<S>& d : s->layers()) all.push_back(&d);
  }
  return all;
}

template <class S>
void soft_update(std::vector<Dense<S>*> target, const std::vector<Dense<S>*>& source, S tau) {
  assert(target.size() == source.size());
  for (size_t i = 0; i < target.size(); ++i) {
    if (tau == S(1)) {
      target[i]->w = source[i]->w;
      target[i]->b = source[i]->b;
    } else {
      target[i]->w = tau * source[i]->w + (S(1) - tau) * target[i]->w;
      target[i]->b = tau * source[i]->b + (S(1) - tau) * target[i]->b;
    }
  }
}

}  // namespace td3sim::td3
