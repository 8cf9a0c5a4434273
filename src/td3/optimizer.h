#pragma once
// RMSprop (the paper's WUU) and Adam, in the scalar type (fp32 on the accelerator), with
// PyTorch's update formulas:
//   RMSprop: v ← α v + (1 − α) g²;             θ ← θ − lr · g / (√v + ε)
//   Adam:    m ← β1 m + (1 − β1) g;  v ← β2 v + (1 − β2) g²;
//            θ ← θ − (lr / (1 − β1^t)) · m / (√v / √(1 − β2^t) + ε)
// A layer's node subsets (TS) restrict the update: unselected weights and their state stay.

#include <cmath>
#include <cstdint>

#include "td3/network.h"
#include "td3/schedule.h"

namespace td3sim::td3 {

enum class OptimizerKind { rmsprop, adam };

struct OptimizerConfig {
  OptimizerKind kind = OptimizerKind::rmsprop;  // the paper's WUU implements RMSprop
  double lr = 3e-4;                             // learning rate
  double alpha = 0.99;                          // RMSprop smoothing constant
  double beta1 = 0.9;                           // Adam first-moment decay
  double beta2 = 0.999;                         // Adam second-moment decay
  double eps = 1e-8;                            // added to the root of the second moment
};

namespace detail {

template <class S>
void ensure_state(Mat<S>& state, const Mat<S>& like) {
  if (state.rows() != like.rows() || state.cols() != like.cols()) {
    state = Mat<S>::Zero(like.rows(), like.cols());
  }
}

// row ← fresh, except where `keep` marks a column.
template <class Row, class Fresh, class Keep>
void store(Row row, const Fresh& fresh, const Keep* keep) {
  if (keep) {
    row = keep->select(row.array(), fresh).matrix();
  } else {
    row = fresh.matrix();
  }
}

// One row of parameters p with gradient g and state s1, s2, where `keep` (if given) marks the
// columns that must not change.
template <class S, class Row, class ConstRow, class Keep>
void update_row(Row p, ConstRow g, Row s1, Row s2, const OptimizerConfig& c, int64_t t,
                const Keep* keep) {
  using A = Eigen::Array<S, 1, Eigen::Dynamic>;
  A n1, n2, np;
  if (c.kind == OptimizerKind::rmsprop) {
    const S alpha = S(c.alpha);
    n1 = alpha * s1.array() + (S(1) - alpha) * (g.array() * g.array());
    np = p.array() + S(-c.lr) * (g.array() / (n1.sqrt() + S(c.eps)));
  } else {
    const S b1 = S(c.beta1), b2 = S(c.beta2);
    n1 = b1 * s1.array() + (S(1) - b1) * g.array();
    n2 = b2 * s2.array() + (S(1) - b2) * (g.array() * g.array());
    const S bc1 = S(1) - S(std::pow(c.beta1, static_cast<double>(t)));
    const S bc2 = S(1) - S(std::pow(c.beta2, static_cast<double>(t)));
    const S step = S(c.lr) / bc1;
    np = p.array() + (-step) * (n1 / (n2.sqrt() / std::sqrt(bc2) + S(c.eps)));
    store(s2, n2, keep);
  }
  store(s1, n1, keep);
  store(p, np, keep);
}

}  // namespace detail

// One update of a layer from its dw, db.
template <class S>
void optimizer_step(Dense<S>& d, const OptimizerConfig& c, int64_t t) {
  detail::ensure_state(d.w_state1, d.w);
  detail::ensure_state(d.w_state2, d.w);
  detail::ensure_state(d.b_state1, d.b);
  detail::ensure_state(d.b_state2, d.b);
  using Keep = Eigen::Array<bool, 1, Eigen::Dynamic>;
  Keep keep_cols;
  const Keep* keep = nullptr;
  if (!d.cols.empty()) {
    keep_cols.resize(d.out());
    for (int j = 0; j < d.out(); ++j) keep_cols(j) = !d.cols[j];
    keep = &keep_cols;
  }
  for (int i = 0; i < d.in(); ++i) {
    if (!d.rows.empty() && !d.rows[i]) continue;
    detail::update_row<S>(d.w.row(i), d.dw.row(i), d.w_state1.row(i), d.w_state2.row(i), c, t,
                          keep);
  }
  detail::update_row<S>(d.b.row(0), d.db.row(0), d.b_state1.row(0), d.b_state2.row(0), c, t, keep);
}

// The parameters one optimizer_step changes (TS subsets leave the others alone).
template <class S>
int64_t updated_params(const Dense<S>& d) {
  const auto count = [](const std::vector<uint8_t>& mask, int all) -> int64_t {
    if (mask.empty()) return all;
    int64_t n = 0;
    for (uint8_t m : mask) n += m;
    return n;
  };
  const int64_t cols = count(d.cols, d.out());
  return count(d.rows, d.in()) * cols + cols;
}

// The WUU's work for `params` parameters of net `net`, as the formulas above spell it out:
// RMSprop 4 multiplies (α v, g², (1 − α) g², lr · ratio), 3 adds, a square root and a divide;
// reads θ, g, v and writes θ, v. Adam 7 multiplies, 4 adds, 2 specials; reads θ, g, m, v and
// writes θ, m, v.
inline FpOp optimizer_op(const OptimizerConfig& c, Net net, int64_t params) {
  if (c.kind == OptimizerKind::rmsprop) return FpOp{net, params, 4, 3, 2, 3, 2, 1};
  return FpOp{net, params, 7, 4, 2, 4, 3, 1};
}

// The target update of `params` parameters: soft τ θ + (1 − τ) θ' (2 multiplies, an add; reads
// θ, θ', writes θ'), or a hard copy (reads θ, writes θ').
inline FpOp target_update_op(Net net, int64_t params, bool hard) {
  return hard ? FpOp{net, params, 0, 0, 0, 1, 1} : FpOp{net, params, 2, 1, 0, 2, 1};
}

}  // namespace td3sim::td3
