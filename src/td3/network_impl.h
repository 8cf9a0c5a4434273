#pragma once
// Template definitions of td3/network.h (float and double are used).

#include <algorithm>
#include <cassert>
#include <numeric>
#include <stdexcept>

#include "td3/network.h"
#include "td3/pair_runner.h"

namespace td3sim::td3 {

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
