#include "env_bridge/host_loop.h"

#include <chrono>

namespace td3sim::env {

std::vector<float> to_float(const std::vector<double>& v) {
  return {v.begin(), v.end()};
}
std::vector<double> to_double(const std::vector<float>& v) {
  return {v.begin(), v.end()};
}

Iteration full_iteration(Environment& env, AgentPort& port, const std::vector<float>& obs,
                         int64_t step, int64_t start_steps) {
  return full_iteration([&env](const std::vector<double>& a) { return env.step(a); }, port, obs,
                        step, start_steps);
}

Iteration full_iteration(const HostStep& host, AgentPort& port, const std::vector<float>& obs,
                         int64_t step, int64_t start_steps) {
  const bool random = step < start_steps;
  Iteration it;
  port.begin_iteration(step);
  const std::vector<float> a = port.decide(obs, random);
  const auto t0 = std::chrono::steady_clock::now();
  it.result = host(to_double(a));
  port.host_step(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  it.next_obs = to_float(it.result.obs);
  port.store(obs, a, static_cast<float>(it.result.reward), it.next_obs, it.result.terminated);
  it.trained = !random;
  if (it.trained) port.train();
  port.end_iteration();
  return it;
}

}  // namespace td3sim::env
