#pragma once
// Test transitions: `n` of them, uniform in ±1 from `seed`, every `terminal_every`-th terminal.
#include <cstdint>
#include <vector>

#include "numerics/random.h"
#include "td3/agent.h"

namespace td3sim::td3 {

inline void fill_random(Agent& agent, int n, int obs, int act, uint64_t seed, int terminal_every) {
  numerics::Rng rng(seed);
  for (int t = 0; t < n; ++t) {
    std::vector<float> s(obs), a(act), s2(obs);
    for (float& v : s) v = static_cast<float>(rng.uniform(-1, 1));
    for (float& v : a) v = static_cast<float>(rng.uniform(-1, 1));
    for (float& v : s2) v = static_cast<float>(rng.uniform(-1, 1));
    agent.store(s, a, static_cast<float>(rng.uniform(-1, 1)), s2, t % terminal_every == 0);
  }
}

}  // namespace td3sim::td3
