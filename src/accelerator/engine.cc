#include "accelerator/engine.h"

#include "env_bridge/environment.h"

namespace td3sim {

using modules::Unit;

namespace {

// The accelerator's models, as the timeline's targets.
modules::Targets models(Accelerator& a) {
  modules::Targets t{};
  for (int u = 0; u < modules::kUnitCount; ++u) t[u] = &a.unit(static_cast<Unit>(u));
  return t;
}

}  // namespace

Engine::Engine(const Config& config, td3::Datapath& datapath)
    : accelerator_(config, datapath),
      sequencer_(models(accelerator_), nullptr, datapath,
                 config.hw.array.split == modules::Split::heads, config.hw.flow,
                 config.hw.weight_update) {
  accelerator_.attach(sequencer_);
}

// ---- the controller's time -----------------------------------------------------------------

uint64_t Engine::controller_ps() const {
  return base_ps_ + accelerator_.clock().ps(sequencer_.now() - base_cycles_);
}

void Engine::take(uint64_t arrival_ps) {
  if (arrival_ps > controller_ps()) {  // idle until it arrives
    base_ps_ = arrival_ps;
    base_cycles_ = sequencer_.now();
  }
}

void Engine::run_posted(const std::vector<float>* state, bool random, std::vector<float>* action,
                        uint64_t arrival_ps, bool& served) {
  while (!posted_.empty()) {
    Posted p = std::move(posted_.front());
    posted_.pop_front();
    take(p.arrival_ps);
    if (!p.train) {
      sequencer_.store(p.transition);
      continue;
    }
    sequencer_.train([&](td3::Stage) {
      // A decision the host has asked for by now (and no train request before it: the host
      // asks for one only after its last train request) is served here.
      if (state && !served && arrival_ps <= controller_ps()) {
        sequencer_.decide(*state, random, *action, true);
        served = true;
        reply_ps_ = controller_ps();
      }
    });
  }
}

// ---- the host's side -------------------------------------------------------------------------

void Engine::begin_iteration(int64_t /*step*/) {
  trained_ = false;
}

std::vector<float> Engine::decide(const std::vector<float>& obs, bool random) {
  host_ps_ += accelerator_.pcie().transfer(static_cast<int64_t>(obs.size() * sizeof(float)));
  std::vector<float> a;
  bool served = false;
  run_posted(&obs, random, &a, host_ps_, served);
  if (!served) {
    take(host_ps_);
    sequencer_.decide(obs, random, a, false);
    reply_ps_ = controller_ps();
  }
  host_ps_ =
      reply_ps_ + accelerator_.pcie().transfer(static_cast<int64_t>(a.size() * sizeof(float)));
  return a;
}

void Engine::host_step(double measured_seconds) {
  host_ps_ += accelerator_.host_step(measured_seconds);
}

void Engine::store(const std::vector<float>& s, const std::vector<float>& a, float r,
                   const std::vector<float>& s2, bool terminated) {
  Posted p;
  p.transition = td3::pack_transition(s, a, r, s2, terminated);
  host_ps_ +=
      accelerator_.pcie().transfer(static_cast<int64_t>(p.transition.size() * sizeof(float)));
  p.arrival_ps = host_ps_;
  if (accelerator_.overlapped()) {
    posted_.push_back(std::move(p));
    unfenced_ = true;
    return;
  }
  take(p.arrival_ps);
  sequencer_.store(p.transition);
  host_ps_ = controller_ps();
}

void Engine::train() {
  host_ps_ += accelerator_.pcie().transfer(sizeof(uint32_t));
  trained_ = true;
  if (accelerator_.overlapped()) {
    Posted p;
    p.train = true;
    p.arrival_ps = host_ps_;
    posted_.push_back(std::move(p));
    unfenced_ = true;
    return;
  }
  take(host_ps_);
  sequencer_.train();
  host_ps_ = controller_ps();
}

void Engine::end_iteration() {
  // A posted store ahead of any train request needs nothing the host has yet to send: the
  // controller does it at once (as the SystemC controller, idle or not, would before the host's
  // next request), so an iteration's end counts its store.
  while (!posted_.empty() && !posted_.front().train) {
    Posted& p = posted_.front();
    take(p.arrival_ps);
    sequencer_.store(p.transition);
    posted_.pop_front();
  }
  accelerator_.end_iteration(trained_, host_ps_);
}

void Engine::fence() {
  if (accelerator_.overlapped() && unfenced_) {
    unfenced_ = false;
    bool served = false;
    run_posted(nullptr, false, nullptr, host_ps_, served);
    take(host_ps_);  // the fence itself, done when everything before it is
    host_ps_ = controller_ps() + accelerator_.pcie().transfer(sizeof(uint32_t));
  }
  accelerator_.fence(host_ps_);
}

// ---- the timing-only estimate ---------------------------------------------------------------

void check_timing_only(const Config& config, const std::string& what) {
  if (config.hw.host.step_time == "measured") {
    throw ConfigError(what +
                      ": hw.host.step_time is measured, and the timing-only mode runs no MuJoCo to "
                      "measure (allowed: hw.host.step_time=config, which charges "
                      "env.host_step_us)");
  }
}

namespace {

// The timing-only run itself, at the config's clock (hw.achieved_mhz, else hw.clock_mhz).
nlohmann::json time_plainly(const Config& config, int64_t fill, int64_t iterations,
                            Accelerator::Gemms gemms) {
  Config c = config;
  c.td3.start_steps = static_cast<int>(fill);
  const env::EnvSpec& spec = env::env_spec(c.env.name);
  td3::TimingDatapath datapath(c.td3, spec.obs_dim, spec.act_dim);
  Engine engine(c, datapath);
  const std::vector<double> zeros(static_cast<size_t>(spec.obs_dim), 0.0);
  std::vector<float> obs(zeros.size(), 0.0f);
  int64_t step = 0;
  env::run_host_loop(
      env::timing_only_host(spec.obs_dim), [&zeros] { return zeros; }, engine, obs, step, fill,
      [&] { return step < fill + iterations; }, [](const env::Iteration&) {});
  engine.fence();
  engine.finish();
  // A report at a clock the design does not close at is read for its clock only.
  const Accelerator& a = engine.accelerator();
  const bool implemented = a.clock().mhz() == a.closure().achieved_mhz;
  nlohmann::json r = a.report(implemented ? gemms : Accelerator::Gemms::left_out);
  r["timing_only"] = true;
  r["engine"] = "plain";
  return r;
}

}  // namespace

nlohmann::json timing_estimate(const Config& config, int64_t fill, int64_t iterations,
                               Accelerator::Gemms gemms) {
  check_timing_only(config, "estimate --timing-only");
  nlohmann::json r = time_plainly(config, fill, iterations, gemms);
  if (!r["clock"]["implemented"]
           .get<bool>()) {  // at a clock it does not close at: again, at its own
    Config c = config;
    c.hw.achieved_mhz = r["clock"]["achieved_mhz"].get<double>();
    r = time_plainly(c, fill, iterations, gemms);
  }
  return r;
}

Config implemented(const Config& config) {
  Config probe = config;
  probe.hw.host.step_time = "config";  // the resources need no MuJoCo
  probe.hw.achieved_mhz = 0;
  probe.trace.enabled = false;
  const nlohmann::json clock = time_plainly(probe, probe.td3.batch_size, 2 * probe.td3.policy_delay,
                                            Accelerator::Gemms::left_out)["clock"];
  Config c = config;
  c.hw.achieved_mhz = clock["achieved_mhz"].get<double>();
  return c;
}

}  // namespace td3sim
