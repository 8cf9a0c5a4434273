#include "run/rollout.h"

#include <cmath>
#include <cstdio>

#include "numerics/random.h"

namespace td3sim {

namespace {

// Distinct, fixed offset so the policy's stream never equals the env's for the same seed.
constexpr uint64_t kPolicyStream = 0x9e3779b97f4a7c15ULL;

}  // namespace

std::vector<EpisodeResult> rollout(const Config& config, env::Environment& env) {
  const std::vector<double> low = env.action_low();
  const std::vector<double> high = env.action_high();
  numerics::Rng policy_rng(config.seed ^ kPolicyStream);
  enum class Policy { random, zero, sine };
  const Policy policy = config.rollout.policy == "random" ? Policy::random
                        : config.rollout.policy == "sine" ? Policy::sine
                                                          : Policy::zero;

  std::vector<EpisodeResult> results;
  std::vector<double> action(env.spec().act_dim, 0.0);
  for (int e = 0; e < config.rollout.episodes; ++e) {
    if (e == 0) {
      env.reset(config.seed);
    } else {
      env.reset();
    }
    EpisodeResult r;
    r.episode = e;
    for (bool done = false; !done;) {
      const int k = env.episode_step();
      for (size_t i = 0; i < action.size(); ++i) {
        switch (policy) {
          case Policy::random:
            action[i] = policy_rng.uniform(low[i], high[i]);
            break;
          case Policy::sine:
            action[i] = 0.5 * std::sin(0.01 * k + static_cast<double>(i));
            break;
          case Policy::zero:
            action[i] = 0.0;
            break;
        }
      }
      const env::StepResult step = env.step(action);
      r.episode_return += step.reward;
      r.term_sums.forward += step.info.terms.forward;
      r.term_sums.healthy += step.info.terms.healthy;
      r.term_sums.ctrl_cost += step.info.terms.ctrl_cost;
      r.term_sums.contact_cost += step.info.terms.contact_cost;
      r.final_x = step.info.x_position;
      ++r.length;
      r.terminated = step.terminated;
      r.truncated = step.truncated;
      done = step.terminated || step.truncated;
    }
    results.push_back(r);
  }
  return results;
}

std::string rollout_csv(const std::vector<EpisodeResult>& episodes) {
  std::string csv =
      "episode,return,length,terminated,truncated,final_x,forward,healthy,ctrl_cost,"
      "contact_cost\n";
  char row[512];
  for (const EpisodeResult& r : episodes) {
    std::snprintf(row, sizeof row, "%d,%.17g,%d,%d,%d,%.17g,%.17g,%.17g,%.17g,%.17g\n", r.episode,
                  r.episode_return, r.length, r.terminated ? 1 : 0, r.truncated ? 1 : 0, r.final_x,
                  r.term_sums.forward, r.term_sums.healthy, r.term_sums.ctrl_cost,
                  r.term_sums.contact_cost);
    csv += row;
  }
  return csv;
}

}  // namespace td3sim
