#include "top/td3lite_top.h"

#include <stdexcept>

namespace td3sim {

using json = nlohmann::json;
using modules::Unit;
using sc_core::sc_time;

uint64_t IterationTime::accelerator_cycles() const {
  uint64_t n = 0;
  for (uint64_t c : stage_cycles) n += c;
  return n;
}

double IterationTime::busy_seconds(const modules::ClockDomain& clock) const {
  return clock.seconds(accelerator_cycles()) + static_cast<double>(host_ps + pcie_ps) * 1e-12;
}

std::vector<std::string> IterationTime::phase_names() {
  std::vector<std::string> names = {"host", "pcie"};
  for (int p = 0; p < td3::kPhaseCount; ++p) names.push_back(td3::phase_name(td3::Phase(p)));
  return names;
}

std::vector<std::pair<std::string, double>> IterationTime::phase_cycles(
    const modules::ClockDomain& clock) const {
  auto cycles = [&clock](uint64_t ps) { return clock.cycles_in_ps(ps); };
  std::vector<std::pair<std::string, double>> out;
  for (const std::string& name : phase_names()) out.emplace_back(name, 0.0);
  out[0].second = cycles(host_ps);
  out[1].second = cycles(pcie_ps);
  for (int s = 0; s < td3::kStageCount; ++s) {
    out[2 + static_cast<int>(td3::phase_of(td3::Stage(s)))].second +=
        static_cast<double>(stage_cycles[s]);
  }
  return out;
}

IterationTime& IterationTime::operator+=(const IterationTime& o) {
  for (int s = 0; s < td3::kStageCount; ++s) stage_cycles[s] += o.stage_cycles[s];
  host_ps += o.host_ps;
  pcie_ps += o.pcie_ps;
  elapsed_ps += o.elapsed_ps;
  return *this;
}

namespace {

// The trace value that shows a unit's level (a buffer's occupancy), or -1.
int trace_value(Unit u) {
  switch (u) {
    case Unit::weight_buffer:
      return modules::kTraceWeightBytes;
    case Unit::intermediate_buffer:
      return modules::kTraceIntermediateBytes;
    case Unit::gradient_buffer:
      return modules::kTraceGradientBytes;
    default:
      return -1;
  }
}

std::unique_ptr<modules::Tracer> make_tracer(const Config& c, const std::string& path) {
  if (!c.trace.enabled) return nullptr;
  return std::make_unique<modules::Tracer>("tracer", path, modules::trace_units(),
                                           modules::trace_values());
}

}  // namespace

Td3liteTop::Td3liteTop(sc_core::sc_module_name name, const Config& config, td3::Datapath& datapath,
                       const std::string& trace_path)
    : sc_module(name),
      config_(config),
      datapath_(datapath),
      clock_(config.hw.clock_mhz),
      tracer_(make_tracer(config, trace_path)),
      controller_("controller", datapath, clock_, tracer_.get(),
                  config.hw.array.split == modules::Split::heads, config.hw.flow,
                  config.hw.weight_update),
      pcie_("pcie_bridge", config.hw.pcie, tracer_.get(), modules::kTracePcieUnit,
            modules::kTracePcieBytes) {
  modules::check_picosecond_resolution();
  for (int u = 0; u < modules::kUnitCount; ++u) {
    const Unit unit = static_cast<Unit>(u);
    units_[u] = make_unit(unit);
    modules_[u] = std::make_unique<modules::UnitModule>(modules::unit_name(unit), *units_[u],
                                                        clock_, tracer_.get(), trace_value(unit));
    controller_.units[u].bind(modules_[u]->socket);
    accounted_.push_back({modules::unit_name(unit), units_[u].get()});
  }
  pcie_.socket.bind(controller_.host);
  accounted_.push_back({pcie_.basename(), &pcie_});
  accounted_.push_back({controller_.basename(), &controller_.sequencer()});
  counts_at_mark_.resize(accounted_.size());
  training_counts_.resize(accounted_.size());

  // The weight buffer holds every network and the optimizer's state of the trained ones.
  const int states = config.td3.optimizer.kind == td3::OptimizerKind::adam ? 2 : 1;
  const int64_t word = sizeof(float);
  const std::array<int64_t, td3::kNetCount> params =
      td3::network_params(config.td3, datapath.obs_dim(), datapath.act_dim());
  for (int n = 0; n < td3::kNetCount; ++n) {
    const td3::Net net = static_cast<td3::Net>(n);
    const bool trained = net == td3::Net::actor || net == td3::Net::critic;
    unit<modules::BramBuffer>(Unit::weight_buffer)
        .reserve(td3::net_name(net), params[n] * word * (trained ? 1 + states : 1));
  }

  SC_HAS_PROCESS(Td3liteTop);
  SC_THREAD(host_thread);
}

std::unique_ptr<modules::UnitModel> Td3liteTop::make_unit(Unit u) {
  const HwConfig& hw = config_.hw;
  const char* const name = modules::unit_name(u);
  switch (u) {
    case Unit::systolic_array:
      return std::make_unique<modules::SystolicArray>(name, hw.array);
    case Unit::fp_bfp_converter:
      return std::make_unique<modules::FpBfpConverter>(name, hw.converter);
    case Unit::loss_unit:
      return std::make_unique<modules::FpUnit>(name, hw.loss_unit);
    case Unit::wuu:
      return std::make_unique<modules::FpUnit>(name, hw.wuu);
    case Unit::lfsr_noise:
      return std::make_unique<modules::LfsrNoise>(name, hw.noise);
    case Unit::hbm_replay_buffer:
      return std::make_unique<modules::HbmReplayBuffer>(name, hw.hbm, config_.td3.replay_capacity,
                                                        datapath_.obs_dim(), datapath_.act_dim(),
                                                        datapath_.replay());
    case Unit::weight_buffer:
      return std::make_unique<modules::BramBuffer>(name, hw.weight_buffer);
    case Unit::intermediate_buffer:
      return std::make_unique<modules::BramBuffer>(name, hw.intermediate_buffer);
    case Unit::gradient_buffer:
      return std::make_unique<modules::BramBuffer>(name, hw.gradient_buffer);
  }
  throw std::logic_error("td3lite_top: a unit without a module");
}

size_t Td3liteTop::accounted_index(const std::string& name) const {
  for (size_t i = 0; i < accounted_.size(); ++i) {
    if (accounted_[i].name == name) return i;
  }
  throw std::logic_error("td3lite_top: no unit named " + name);
}

void Td3liteTop::run(const std::function<void()>& body) {
  body_ = body;
  sc_core::sc_start();
  if (error_) std::rethrow_exception(error_);
}

void Td3liteTop::host_thread() {
  try {
    body_();
  } catch (...) {
    error_ = std::current_exception();
  }
  wait(local_);  // the host's last offset
  local_ = sc_core::SC_ZERO_TIME;
  body_end_ = sc_core::sc_time_stamp();
  wait(clock_.period());  // lets the tracer write what is due now
  sc_core::sc_stop();
}

void Td3liteTop::sync() {
  // The host runs ahead of the kernel by local_ (loosely timed) and annotates it on its next
  // transaction, whose target waits it out: in the sequential flow every request blocks, so that
  // is all the synchronisation there is. In the overlapped flow the host and the controller run
  // side by side, so the host yields at every command: the stage boundary a decision is served
  // at then depends on the two processes' times only.
  if (controller_.flow() == modules::Flow::overlapped) {
    wait(local_);
    local_ = sc_core::SC_ZERO_TIME;
  }
}

sc_time Td3liteTop::host_now() const {
  return sc_core::sc_time_stamp() + local_;
}

void Td3liteTop::begin_iteration(int64_t step) {
  if (tracer_) {
    const modules::TraceConfig& t = config_.trace;
    tracer_->set_active(step >= t.first_iteration && step < t.first_iteration + t.iterations);
  }
  trained_ = false;
}

std::vector<float> Td3liteTop::decide(const std::vector<float>& obs, bool random) {
  sc_time local = local_;
  pcie_.write(modules::Controller::kState, obs.data(), obs.size() * sizeof(float), local);
  std::vector<float> a(static_cast<size_t>(datapath_.act_dim()));
  pcie_.read(random ? modules::Controller::kRandom : modules::Controller::kAction, a.data(),
             a.size() * sizeof(float), local);
  local_ = local;
  sync();
  return a;
}

void Td3liteTop::host_step(double measured_seconds) {
  const double seconds =
      config_.hw.host.step_time == "measured" ? measured_seconds : config_.env.host_step_us * 1e-6;
  const uint64_t ps = static_cast<uint64_t>(std::llround(seconds * 1e12));
  const sc_time start = host_now();
  host_ps_ += ps;
  local_ += sc_time::from_value(ps);
  if (tracer_) {
    tracer_->busy(modules::kTraceHostUnit, start, start + sc_time::from_value(ps));
    tracer_->value(modules::kTracePhase, start, td3::kPhaseCount + 1);
    tracer_->value(modules::kTracePhase, start + sc_time::from_value(ps), 0);
  }
  sync();
}

void Td3liteTop::store(const std::vector<float>& s, const std::vector<float>& a, float r,
                       const std::vector<float>& s2, bool terminated) {
  const std::vector<float> t = td3::pack_transition(s, a, r, s2, terminated);
  sc_time local = local_;
  pcie_.write(modules::Controller::kTransition, t.data(), t.size() * sizeof(float), local);
  local_ = local;
  posted_ = true;
  sync();
}

void Td3liteTop::train() {
  const uint32_t go = 1;
  sc_time local = local_;
  pcie_.write(modules::Controller::kTrain, &go, sizeof go, local);
  local_ = local;
  trained_ = true;
  posted_ = true;
  sync();
}

IterationTime Td3liteTop::since_mark() {
  IterationTime t;
  const std::array<uint64_t, td3::kStageCount>& stages = controller_.stage_cycles();
  for (int s = 0; s < td3::kStageCount; ++s) t.stage_cycles[s] = stages[s] - stages_at_mark_[s];
  t.pcie_ps = pcie_.link_ps() - pcie_at_mark_;
  t.host_ps = host_ps_ - host_at_mark_;
  const sc_time now = host_now();
  t.elapsed_ps = (now - time_at_mark_).value();
  stages_at_mark_ = stages;
  pcie_at_mark_ = pcie_.link_ps();
  host_at_mark_ = host_ps_;
  time_at_mark_ = now;
  return t;
}

void Td3liteTop::add_actions_since_mark(bool training) {
  for (size_t u = 0; u < accounted_.size(); ++u) {
    const modules::Counts& now = accounted_[u].unit->stats().counts();
    if (training) {
      for (int c = 0; c < modules::kCounterCount; ++c) {
        training_counts_[u][c] += now[c] - counts_at_mark_[u][c];
      }
    }
    counts_at_mark_[u] = now;
  }
}

void Td3liteTop::end_iteration() {
  const IterationTime t = since_mark();
  last_ = t;
  all_total_ += t;
  ++all_iterations_;
  if (trained_) {
    training_total_ += t;
    ++training_iterations_;
  }
  add_actions_since_mark(trained_);
  last_trained_ = trained_;
}

void Td3liteTop::fence() {
  // Only posted commands (store, train) can still be running; a fence after another, with
  // nothing posted between, costs no round trip, so that a run stopped and resumed at a
  // checkpoint (which fences more often there) keeps the timeline of the run that went on.
  if (controller_.flow() == modules::Flow::overlapped && posted_) {
    posted_ = false;
    uint32_t status = 0;
    sc_time local = local_;
    pcie_.read(modules::Controller::kFence, &status, sizeof status, local);
    local_ = local;
    sync();
  }
  const IterationTime t = since_mark();
  all_total_ += t;
  if (last_trained_) training_total_ += t;
  add_actions_since_mark(last_trained_);
}

double Td3liteTop::seconds(const IterationTime& t) const {
  return controller_.flow() == modules::Flow::overlapped ? t.elapsed_seconds()
                                                         : t.busy_seconds(clock_);
}

json Td3liteTop::save() const {
  json j;
  j["stage_cycles"] = controller_.stage_cycles();
  j["training_stage_cycles"] = training_total_.stage_cycles;
  j["training_host_ps"] = training_total_.host_ps;
  j["training_pcie_ps"] = training_total_.pcie_ps;
  j["training_elapsed_ps"] = training_total_.elapsed_ps;
  j["all_elapsed_ps"] = all_total_.elapsed_ps;
  j["training_iterations"] = training_iterations_;
  j["all_stage_cycles"] = all_total_.stage_cycles;
  j["all_host_ps"] = all_total_.host_ps;
  j["all_pcie_ps"] = all_total_.pcie_ps;
  j["all_iterations"] = all_iterations_;
  j["host_ps"] = host_ps_;
  j["pcie_ps"] = pcie_.link_ps();
  for (size_t u = 0; u < accounted_.size(); ++u) {
    const modules::UnitStats& stats = accounted_[u].unit->stats();
    std::map<std::string, uint64_t> actions = stats.actions(), training;
    for (const auto& [name, count] : actions) {
      training[name] = training_counts_[u][static_cast<size_t>(modules::counter_named(name))];
    }
    j["units"][accounted_[u].name] = {{"busy", stats.busy_cycles()}, {"actions", actions}};
    j["training_actions"][accounted_[u].name] = training;
  }
  return j;
}

void Td3liteTop::restore(const json& j) {
  // at(), not []: a const json has no value for a missing key, and a crafted checkpoint may lack
  // one (the trainer reports what at() throws).
  controller_.sequencer().restore_stage_cycles(j.at("stage_cycles"));
  training_total_.stage_cycles = j.at("training_stage_cycles");
  training_total_.host_ps = j.at("training_host_ps");
  training_total_.pcie_ps = j.at("training_pcie_ps");
  // Checkpoints from before the elapsed time was kept were sequential: their phases add up.
  const auto elapsed = [this](const IterationTime& t) {
    return t.host_ps + t.pcie_ps + t.accelerator_cycles() * clock_.period_ps();
  };
  training_total_.elapsed_ps = j.value("training_elapsed_ps", elapsed(training_total_));
  training_iterations_ = j.at("training_iterations");
  all_total_.stage_cycles = j.at("all_stage_cycles");
  all_total_.host_ps = j.at("all_host_ps");
  all_total_.pcie_ps = j.at("all_pcie_ps");
  all_total_.elapsed_ps = j.value("all_elapsed_ps", elapsed(all_total_));
  all_iterations_ = j.at("all_iterations");
  host_ps_ = j.at("host_ps");
  pcie_.restore_link_ps(j.at("pcie_ps"));
  using Named = std::map<std::string, uint64_t>;
  for (size_t u = 0; u < accounted_.size(); ++u) {
    const bool controller = accounted_[u].unit == &controller_.sequencer();
    if (controller && !j.at("units").contains(accounted_[u].name)) {
      // Checkpoints from before the controller was accounted: its busy cycles are its stages'.
      uint64_t busy = 0;
      for (uint64_t c : controller_.stage_cycles()) busy += c;
      controller_.sequencer().stats().restore(busy, {});
      continue;
    }
    const json& saved = j.at("units").at(accounted_[u].name);
    accounted_[u].unit->stats().restore(saved.at("busy"), saved.at("actions").get<Named>());
    // Checkpoints from before power was windowed have no training counts: they start from zero.
    const json& training = j.value("training_actions", json::object());
    modules::UnitStats counted;
    counted.restore(0, training.contains(accounted_[u].name)
                           ? training.at(accounted_[u].name).get<Named>()
                           : Named{});
    training_counts_[u] = counted.counts();
  }
  since_mark();  // the next iteration counts from the restored counters
  add_actions_since_mark(false);
}

}  // namespace td3sim
