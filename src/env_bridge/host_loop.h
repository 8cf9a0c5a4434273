#pragma once
// The host's side of Algorithm 1 (paper Fig. 3), one full iteration at a time: decide a_t,
// step MuJoCo, store (s_t, a_t, r_t, s_{t+1}), and one training iteration once the random start
// steps are over. The loop talks to an AgentPort, so it is written once for both models:
//  - GoldenPort: the golden agent, called directly (the functional model);
//  - Td3liteTop (top/): the same calls as PCIe transactions to the modelled accelerator.
// Both compute the same numbers; the SystemC one also tells the time.

#include <cstdint>
#include <functional>
#include <vector>

#include "env_bridge/environment.h"
#include "td3/agent.h"

namespace td3sim::env {

class AgentPort {
 public:
  virtual ~AgentPort() = default;
  virtual void begin_iteration(int64_t /*step*/) {}
  // a_t: uniform in the action box while `random`, else π(s_t) plus exploration noise.
  virtual std::vector<float> decide(const std::vector<float>& obs, bool random) = 0;
  // The host's MuJoCo step took `measured_seconds` of this machine's time.
  virtual void host_step(double /*measured_seconds*/) {}
  virtual void store(const std::vector<float>& s, const std::vector<float>& a, float r,
                     const std::vector<float>& s2, bool terminated) = 0;
  virtual void train() = 0;
  virtual void end_iteration() {}
  // Returns once every call so far has taken effect on the agent's state: a port may let
  // training run on while the host goes on (the overlapped flow); evaluations, checkpoints and
  // reports come after a fence.
  virtual void fence() {}
};

class GoldenPort : public AgentPort {
 public:
  explicit GoldenPort(td3::Agent& agent) : agent_(agent) {}
  std::vector<float> decide(const std::vector<float>& obs, bool random) override {
    return random ? agent_.random_action() : agent_.explore(obs);
  }
  void store(const std::vector<float>& s, const std::vector<float>& a, float r,
             const std::vector<float>& s2, bool terminated) override {
    agent_.store(s, a, r, s2, terminated);
  }
  void train() override { agent_.train(); }

 private:
  td3::Agent& agent_;
};

struct Iteration {
  StepResult result;
  std::vector<float> next_obs;
  bool trained = false;
};

// What the host steps: MuJoCo (an Environment), or, in the timing-only mode, nothing.
using HostStep = std::function<StepResult(const std::vector<double>& action)>;
// The timing-only mode's host: no MuJoCo; every step returns a zero observation of `obs_dim`
// (its time is the config's, env.host_step_us).
HostStep timing_only_host(int obs_dim);

// One full iteration at environment step `step` (0-based) from observation `obs`; the first
// `start_steps` steps act at random and do not train.
Iteration full_iteration(const HostStep& host, AgentPort& port, const std::vector<float>& obs,
                         int64_t step, int64_t start_steps);
Iteration full_iteration(Environment& env, AgentPort& port, const std::vector<float>& obs,
                         int64_t step, int64_t start_steps);

// The host loop, written once for runs and estimates: full iterations from step `step` on while
// `more()`, `step` moved on after each and `obs` the next observation (the first of a new episode,
// from `reset`, when the last one ended); then `after(iteration)`.
void run_host_loop(const HostStep& host, const std::function<std::vector<double>()>& reset,
                   AgentPort& port, std::vector<float>& obs, int64_t& step, int64_t start_steps,
                   const std::function<bool()>& more,
                   const std::function<void(const Iteration&)>& after);

std::vector<float> to_float(const std::vector<double>& v);
std::vector<double> to_double(const std::vector<float>& v);

}  // namespace td3sim::env
