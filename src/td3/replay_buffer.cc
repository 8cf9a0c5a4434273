#include "td3/replay_buffer.h"

#include <algorithm>

namespace td3sim::td3 {

ReplayBuffer::ReplayBuffer(int capacity, int obs_dim, int act_dim)
    : capacity_(capacity), obs_dim_(obs_dim), act_dim_(act_dim) {
  s_.resize(static_cast<size_t>(capacity) * obs_dim);
  s2_.resize(static_cast<size_t>(capacity) * obs_dim);
  a_.resize(static_cast<size_t>(capacity) * act_dim);
  r_.resize(capacity);
  term_.resize(capacity);
}

std::vector<float> pack_transition(const std::vector<float>& s, const std::vector<float>& a,
                                   float r, const std::vector<float>& s2, bool terminated) {
  std::vector<float> t;
  t.reserve(2 * s.size() + a.size() + 2);
  t.insert(t.end(), s.begin(), s.end());
  t.insert(t.end(), a.begin(), a.end());
  t.push_back(r);
  t.insert(t.end(), s2.begin(), s2.end());
  t.push_back(terminated ? 1.0f : 0.0f);
  return t;
}

void ReplayBuffer::add_packed(const float* t) {
  const int obs = obs_dim_, act = act_dim_;
  add(t, t + obs, t[obs + act], t + obs + act + 1, t[2 * obs + act + 1] != 0.0f);
}

void ReplayBuffer::add(const float* s, const float* a, float r, const float* s2, bool terminated) {
  const size_t i = next_;
  std::copy(s, s + obs_dim_, s_.begin() + i * obs_dim_);
  std::copy(s2, s2 + obs_dim_, s2_.begin() + i * obs_dim_);
  std::copy(a, a + act_dim_, a_.begin() + i * act_dim_);
  r_[i] = r;
  term_[i] = terminated ? 1.0f : 0.0f;
  next_ = (next_ + 1) % capacity_;
  size_ = std::min(size_ + 1, capacity_);
}

void ReplayBuffer::gather(const std::vector<uint32_t>& indices, Batch& b) const {
  const int n = static_cast<int>(indices.size());
  b.s.resize(n, obs_dim_);
  b.s2.resize(n, obs_dim_);
  b.a.resize(n, act_dim_);
  b.r.resize(n, 1);
  b.not_done.resize(n, 1);
  for (int k = 0; k < n; ++k) {
    const size_t i = indices[k];
    std::copy_n(s_.begin() + i * obs_dim_, obs_dim_, b.s.row(k).data());
    std::copy_n(s2_.begin() + i * obs_dim_, obs_dim_, b.s2.row(k).data());
    std::copy_n(a_.begin() + i * act_dim_, act_dim_, b.a.row(k).data());
    b.r(k, 0) = r_[i];
    b.not_done(k, 0) = 1.0f - term_[i];
  }
}

}  // namespace td3sim::td3
