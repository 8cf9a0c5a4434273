#include "env_bridge/host_loop.h"

#include <chrono>

namespace td3sim::env {

std::vector<float> to_float(const std::vector<double>& v) {
  return {v.begin(), v.end()};
}
std::vector<double> to_double(const std::vector<float>& v) {
  return {v.begin(), v.end()};
}

HostStep timing_only_host(int obs_dim) {
  return [obs_dim](const std::vector<double>&) {
    StepResult r;
    r.obs.assign(static_cast<size_t>(obs_dim), 0.0);
    return r;
  };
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

void run_host_loop(const HostStep& host, const std::function<std::vector<double>()>& reset,
                   AgentPort& port, std::vector<float>& obs, int64_t& step, int64_t start_steps,
                   const std::function<bool()>& more,
                   const std::function<void(const Iteration&)>& after) {
  while (more()) {
    const Iteration it = full_iteration(host, port, obs, step, start_steps);
    obs = it.result.terminated || it.result.truncated ? to_float(reset()) : it.next_obs;
    ++step;
    after(it);
  }
}

}  // namespace td3sim::env
