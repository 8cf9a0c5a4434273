#pragma once
// The replay buffer (the accelerator keeps it in HBM): a ring of transitions
// (s, a, r, s', terminated) in fp32. `terminated` is stored, never a time-limit `done`.

#include <cstdint>
#include <vector>

#include "td3/network.h"

namespace td3sim::td3 {

struct Batch {
  Mat<float> s, a, r, s2, not_done;  // B×obs, B×act, B×1, B×obs, B×1 (1 − terminated)
};

// One transition packed as it crosses PCIe and sits in HBM: s | a | r | s' | terminated, fp32.
inline int64_t transition_words(int obs_dim, int act_dim) {
  return 2 * int64_t{obs_dim} + act_dim + 2;
}
std::vector<float> pack_transition(const std::vector<float>& s, const std::vector<float>& a,
                                   float r, const std::vector<float>& s2, bool terminated);

class ReplayBuffer {
 public:
  ReplayBuffer(int capacity, int obs_dim, int act_dim);

  void add(const float* s, const float* a, float r, const float* s2, bool terminated);
  void add_packed(const float* transition);  // laid out as pack_transition's
  // Gathers the transitions at `indices` (each < size()).
  void gather(const std::vector<uint32_t>& indices, Batch& batch) const;

  int size() const { return size_; }
  int capacity() const { return capacity_; }
  int next() const { return next_; }  // slot the next add() writes
  int obs_dim() const { return obs_dim_; }
  int act_dim() const { return act_dim_; }

  // Raw storage, row-major per transition (checkpoints, the HBM model).
  std::vector<float>& s() { return s_; }
  std::vector<float>& a() { return a_; }
  std::vector<float>& r() { return r_; }
  std::vector<float>& s2() { return s2_; }
  std::vector<float>& terminated() { return term_; }
  void set_fill(int size, int next) { size_ = size, next_ = next; }

 private:
  int capacity_, obs_dim_, act_dim_;
  int size_ = 0, next_ = 0;
  std::vector<float> s_, a_, r_, s2_, term_;
};

}  // namespace td3sim::td3
