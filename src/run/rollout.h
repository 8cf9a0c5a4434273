#pragma once
// `td3sim rollout`: fixed open- or closed-loop policies played in an environment, without
// learning; a smoke test of the host side and a baseline for returns.

#include <string>
#include <vector>

#include "config/config.h"

namespace td3sim {

struct EpisodeResult {
  int episode = 0;
  double episode_return = 0.0;
  int length = 0;
  bool terminated = false;
  bool truncated = false;
  double final_x = 0.0;
  env::RewardTerms term_sums;  // each reward term summed over the episode
};

// Plays config.rollout.episodes episodes of config.rollout.policy; episode 0 resets with
// config.seed, later episodes continue the env's reset-noise stream. The random policy draws
// from its own stream, seeded from config.seed.
//   random: a_i ~ U(low_i, high_i);  zero: a = 0;  sine: a_i(k) = 0.5 sin(0.01 k + i), k the
//   step within the episode.
std::vector<EpisodeResult> rollout(const Config& config, env::Environment& env);

// The CSV the rollout command writes (header and one row per episode).
std::string rollout_csv(const std::vector<EpisodeResult>& episodes);

}  // namespace td3sim
