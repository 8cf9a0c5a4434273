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

double IterationTime::busy_seconds(double clock_mhz) const {
  return static_cast<double>(accelerator_cycles()) / (clock_mhz * 1e6) +
         static_cast<double>(host_ps + pcie_ps) * 1e-12;
}

std::vector<std::string> IterationTime::phase_names() {
  std::vector<std::string> names = {"host", "pcie"};
  for (int p = 0; p < td3::kPhaseCount; ++p) names.push_back(td3::phase_name(td3::Phase(p)));
  return names;
}

std::vector<std::pair<std::string, double>> IterationTime::phase_cycles(double clock_mhz) const {
  auto cycles = [clock_mhz](uint64_t ps) { return static_cast<double>(ps) * clock_mhz / 1e6; };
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

std::unique_ptr<modules::Tracer> make_tracer(const Config& c, const std::string& path) {
  if (!c.trace.enabled) return nullptr;
  return std::make_unique<modules::Tracer>("tracer", path, modules::trace_units(),
                                           modules::trace_values());
}

int64_t params(const std::vector<td3::Dense<float>*>& layers) {
  int64_t n = 0;
  for (const td3::Dense<float>* d : layers) n += d->w.size() + d->b.size();
  return n;
}

std::vector<td3::Dense<float>*> pointers(td3::Stack<float>& s) {
  std::vector<td3::Dense<float>*> v;
  for (td3::Dense<float>& d : s.layers()) v.push_back(&d);
  return v;
}

}  // namespace

Td3liteTop::Td3liteTop(sc_core::sc_module_name name, const Config& config, td3::Agent& agent,
                       const std::string& trace_path)
    : sc_module(name),
      config_(config),
      agent_(agent),
      clock_(config.hw.clock_mhz),
      tracer_(make_tracer(config, trace_path)),
      array_("systolic_array", config.hw.array, clock_),
      converter_("fp_bfp_converter", config.hw.converter, clock_),
      loss_unit_("loss_unit", config.hw.loss_unit, clock_),
      wuu_("wuu", config.hw.wuu, clock_),
      noise_("lfsr_noise", config.hw.noise, clock_),
      hbm_("hbm_replay_buffer", config.hw.hbm, clock_, agent.replay()),
      weight_buffer_("weight_buffer", config.hw.weight_buffer, clock_, tracer_.get(),
                     modules::kTraceWeightBytes),
      intermediate_buffer_("intermediate_buffer", config.hw.intermediate_buffer, clock_,
                           tracer_.get(), modules::kTraceIntermediateBytes),
      gradient_buffer_("gradient_buffer", config.hw.gradient_buffer, clock_, tracer_.get(),
                       modules::kTraceGradientBytes),
      controller_("controller", agent, clock_, tracer_.get(),
                  config.hw.array.split == modules::Split::heads, config.hw.flow),
      pcie_("pcie_bridge", config.hw.pcie, tracer_.get(), modules::kTracePcieUnit,
            modules::kTracePcieBytes) {
  modules::check_picosecond_resolution();
  // The units' target sockets, in the order of modules::Unit.
  modules::UnitTargetSocketBase* const targets[modules::kUnitCount] = {
      &array_.socket,          &converter_.socket,
      &loss_unit_.socket,      &wuu_.socket,
      &noise_.socket,          &hbm_.socket,
      &weight_buffer_.socket,  &intermediate_buffer_.socket,
      &gradient_buffer_.socket};
  for (int u = 0; u < modules::kUnitCount; ++u) controller_.units[u].bind(*targets[u]);
  pcie_.socket.bind(controller_.host);

  // Every unit that counts, by name, in the order of modules::Unit, then the bridge: what the
  // report, the resources and the power are built from.
  modules::Accounted* const accounted[modules::kUnitCount] = {
      &array_,         &converter_,           &loss_unit_,      &wuu_, &noise_, &hbm_,
      &weight_buffer_, &intermediate_buffer_, &gradient_buffer_};
  for (int u = 0; u < modules::kUnitCount; ++u) {
    units_.push_back({modules::unit_name(static_cast<Unit>(u)), accounted[u]});
  }
  units_.push_back({pcie_.basename(), &pcie_});
  counts_at_mark_.resize(units_.size());
  training_counts_.resize(units_.size());

  // The weight buffer holds every network and the optimizer's state of the trained ones.
  const int states = config.td3.optimizer.kind == td3::OptimizerKind::adam ? 2 : 1;
  const int64_t word = sizeof(float);
  weight_buffer_.reserve("actor", params(pointers(agent.actor())) * word * (1 + states));
  weight_buffer_.reserve("actor_target", params(pointers(agent.actor_target())) * word);
  weight_buffer_.reserve("critic", params(agent.critic().layers()) * word * (1 + states));
  weight_buffer_.reserve("critic_target", params(agent.critic_target().layers()) * word);

  tlm_utils::tlm_quantumkeeper::set_global_quantum(clock_.time(config.hw.quantum_cycles));
  qk_.reset();
  SC_HAS_PROCESS(Td3liteTop);
  SC_THREAD(host_thread);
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
  qk_.sync();
  body_end_ = sc_core::sc_time_stamp();
  wait(clock_.period());  // lets the tracer write what is due now
  sc_core::sc_stop();
}

void Td3liteTop::sync() {
  if (qk_.need_sync()) qk_.sync();
}

sc_time Td3liteTop::host_now() const {
  return sc_core::sc_time_stamp() + qk_.get_local_time();
}

void Td3liteTop::begin_iteration(int64_t step) {
  if (tracer_) {
    const modules::TraceConfig& t = config_.trace;
    tracer_->set_active(step >= t.first_iteration && step < t.first_iteration + t.iterations);
  }
  trained_ = false;
}

std::vector<float> Td3liteTop::decide(const std::vector<float>& obs, bool random) {
  sc_time local = qk_.get_local_time();
  pcie_.write(modules::Controller::kState, obs.data(), obs.size() * sizeof(float), local);
  std::vector<float> a(agent_.replay().act_dim());
  pcie_.read(random ? modules::Controller::kRandom : modules::Controller::kAction, a.data(),
             a.size() * sizeof(float), local);
  qk_.set(local);
  sync();
  return a;
}

void Td3liteTop::host_step(double measured_seconds) {
  const double seconds =
      config_.hw.host.step_time == "measured" ? measured_seconds : config_.env.host_step_us * 1e-6;
  const uint64_t ps = static_cast<uint64_t>(std::llround(seconds * 1e12));
  const sc_time start = host_now();
  host_ps_ += ps;
  qk_.inc(sc_time::from_value(ps));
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
  sc_time local = qk_.get_local_time();
  pcie_.write(modules::Controller::kTransition, t.data(), t.size() * sizeof(float), local);
  qk_.set(local);
  sync();
}

void Td3liteTop::train() {
  const uint32_t go = 1;
  sc_time local = qk_.get_local_time();
  pcie_.write(modules::Controller::kTrain, &go, sizeof go, local);
  qk_.set(local);
  trained_ = true;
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
  for (size_t u = 0; u < units_.size(); ++u) {
    const modules::Counts& now = units_[u].unit->stats().counts();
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
  if (controller_.flow() == modules::Flow::overlapped) {
    uint32_t status = 0;
    sc_time local = qk_.get_local_time();
    pcie_.read(modules::Controller::kFence, &status, sizeof status, local);
    qk_.set(local);
    sync();
  }
  const IterationTime t = since_mark();
  all_total_ += t;
  if (last_trained_) training_total_ += t;
  add_actions_since_mark(last_trained_);
}

double Td3liteTop::seconds(const IterationTime& t) const {
  return controller_.flow() == modules::Flow::overlapped ? t.elapsed_seconds()
                                                         : t.busy_seconds(config_.hw.clock_mhz);
}

double Td3liteTop::fips() const {
  const double s = seconds(training_total_);
  return s > 0 ? static_cast<double>(training_iterations_) / s : 0.0;
}

json Td3liteTop::report() const {
  const double mhz = config_.hw.clock_mhz;
  const double n = static_cast<double>(std::max<int64_t>(training_iterations_, 1));
  json r;
  r["clock_mhz"] = mhz;
  r["training_iterations"] = training_iterations_;
  r["fips"] = fips();
  r["flow"] = controller_.flow() == modules::Flow::overlapped ? "overlapped" : "sequential";
  r["seconds_per_iteration"] = seconds(training_total_) / n;
  // The busy time of all phases, summed: the elapsed time in the sequential flow, more than it in
  // the overlapped one (the difference is the overlap).
  r["busy_seconds_per_iteration"] = training_total_.busy_seconds(mhz) / n;
  // Every iteration (random start steps too), and the SystemC kernel's own clock: the two agree
  // when every cycle the model spends is accounted to a phase.
  r["all_iterations"] = {{"count", all_iterations_}, {"seconds", seconds(all_total_)}};
  r["kernel_seconds"] = body_end_.to_seconds();
  json phases, stages;
  double total = 0;
  for (const auto& [name, cycles] : training_total_.phase_cycles(mhz)) {
    phases[name] = cycles / n;
    total += cycles / n;
  }
  for (int s = 0; s < td3::kStageCount; ++s) {
    stages[td3::stage_name(td3::Stage(s))] =
        static_cast<double>(training_total_.stage_cycles[s]) / n;
  }
  r["cycles_per_iteration"] = {{"total", total}, {"by_phase", phases}, {"by_stage", stages}};
  json seconds;
  for (const auto& [name, cycles] : training_total_.phase_cycles(mhz)) {
    seconds[name] = cycles / n / (mhz * 1e6);
  }
  r["seconds_per_iteration_by_phase"] = seconds;

  // Units: cumulative over the whole run (random start steps included); busy cycles of the
  // PCIe bridge are picoseconds.
  json units;
  for (const Entry& e : units_) {
    json u;
    u["busy"] = e.unit->stats().busy_cycles();
    u["busy_unit"] = e.unit == &pcie_ ? "ps" : "cycles";
    for (const auto& [action, count] : e.unit->stats().actions()) u["actions"][action] = count;
    units[e.name] = u;
  }
  r["units"] = units;
  const uint64_t macs = array_.stats().action(modules::Counter::macs_fp32) +
                        array_.stats().action(modules::Counter::macs_bfp);
  const double pe = static_cast<double>(array_.pe_count());
  const uint64_t array_busy = array_.stats().busy_cycles();
  // The training iterations' MACs, and the FIPS these PEs would reach if every one of them did a
  // useful MAC on every cycle and nothing else took time: the ceiling of any schedule.
  const double macs_per_iteration =
      static_cast<double>(of(training_counts_[0], modules::Counter::macs_fp32) +
                          of(training_counts_[0], modules::Counter::macs_bfp)) /
      n;
  const double peak_fips = macs_per_iteration > 0 ? pe * mhz * 1e6 / macs_per_iteration : 0.0;
  r["array"] = {
      {"pe_count", array_.pe_count()},
      {"macs", macs},
      {"utilisation_while_busy", array_busy ? static_cast<double>(macs) / (pe * array_busy) : 0.0},
      {"macs_per_iteration", macs_per_iteration},
      {"peak_fips", peak_fips},
      {"share_of_peak", peak_fips > 0 ? fips() / peak_fips : 0.0},
  };
  json buffers;
  for (const modules::BramBuffer* b : {&weight_buffer_, &intermediate_buffer_, &gradient_buffer_}) {
    buffers[b->basename()] = {{"capacity_bytes", b->capacity_bytes()},
                              {"reserved_bytes", b->reserved_bytes()},
                              {"peak_bytes", b->peak_bytes()},
                              {"bram36", b->bram36()},
                              {"uram288", b->uram288()}};
  }
  r["buffers"] = buffers;
  r["hbm"] = {{"storage_bytes", hbm_.storage_bytes()}, {"occupancy_bytes", hbm_.occupancy_bytes()}};
  r["resources"] = resources();
  r["power"] = power();
  return r;
}

numerics::NumberFormat Td3liteTop::pe_format() const {
  return config_.td3.numerics.widest();
}

modules::Costing Td3liteTop::costing() const {
  return {config_.hw.resources, config_.hw.energy, pe_format()};
}

json Td3liteTop::resources() const {
  const modules::Costing k = costing();
  std::vector<std::pair<std::string, modules::Resources>> parts;
  for (const Entry& e : units_) parts.emplace_back(e.name, e.unit->resources(k));
  parts.emplace_back("controller", controller_.resources(k));
  parts.emplace_back("shell", config_.hw.resources.shell);
  auto as_json = [](const modules::Resources& r) {
    return json{
        {"ff", r.ff}, {"lut", r.lut}, {"bram36", r.bram36}, {"dsp", r.dsp}, {"uram", r.uram}};
  };
  json units;
  modules::Resources total;
  for (const auto& [name, r] : parts) {
    units[name] = as_json(r);
    total += r;
  }
  const modules::Resources& cap = config_.hw.device.capacity;
  json over = json::array();
  const std::pair<const char*, double> use[] = {{"ff", total.ff / cap.ff},
                                                {"lut", total.lut / cap.lut},
                                                {"bram36", total.bram36 / cap.bram36},
                                                {"dsp", total.dsp / cap.dsp},
                                                {"uram", cap.uram > 0 ? total.uram / cap.uram : 0}};
  json utilisation;
  for (const auto& [name, u] : use) {
    utilisation[name] = u;
    if (u > 1.0) over.push_back(name);
  }
  return {
      {"units", units},           {"total", as_json(total)},    {"device", config_.hw.device.name},
      {"capacity", as_json(cap)}, {"utilisation", utilisation}, {"fits", over.empty()},
      {"over_capacity", over}};
}

json Td3liteTop::power() const {
  const modules::Costing k = costing();
  const modules::EnergyCosts& e = config_.hw.energy;
  const double seconds = this->seconds(training_total_);
  json units;
  double dynamic = 0;
  for (size_t u = 0; u < units_.size(); ++u) {
    const double pj = units_[u].unit->energy_pj(training_counts_[u], k);
    const double w = seconds > 0 ? pj * 1e-12 / seconds : 0.0;
    units[units_[u].name] = w;
    dynamic += w;
  }
  const double total = e.static_w + dynamic;
  return {{"static_w", e.static_w},
          {"dynamic_w", dynamic},
          {"total_w", total},
          {"units_w", units},
          {"fips_per_w", total > 0 ? fips() / total : 0.0}};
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
  for (size_t u = 0; u < units_.size(); ++u) {
    const modules::UnitStats& stats = units_[u].unit->stats();
    std::map<std::string, uint64_t> actions = stats.actions(), training;
    for (const auto& [name, count] : actions) {
      training[name] = training_counts_[u][static_cast<size_t>(modules::counter_named(name))];
    }
    j["units"][units_[u].name] = {{"busy", stats.busy_cycles()}, {"actions", actions}};
    j["training_actions"][units_[u].name] = training;
  }
  return j;
}

void Td3liteTop::restore(const json& j) {
  controller_.restore_stage_cycles(j["stage_cycles"]);
  training_total_.stage_cycles = j["training_stage_cycles"];
  training_total_.host_ps = j["training_host_ps"];
  training_total_.pcie_ps = j["training_pcie_ps"];
  // Checkpoints from before the elapsed time was kept were sequential: their phases add up.
  const auto elapsed = [this](const IterationTime& t) {
    return t.host_ps + t.pcie_ps + t.accelerator_cycles() * clock_.period_ps();
  };
  training_total_.elapsed_ps = j.value("training_elapsed_ps", elapsed(training_total_));
  training_iterations_ = j["training_iterations"];
  all_total_.stage_cycles = j["all_stage_cycles"];
  all_total_.host_ps = j["all_host_ps"];
  all_total_.pcie_ps = j["all_pcie_ps"];
  all_total_.elapsed_ps = j.value("all_elapsed_ps", elapsed(all_total_));
  all_iterations_ = j["all_iterations"];
  host_ps_ = j["host_ps"];
  pcie_.restore_link_ps(j["pcie_ps"]);
  using Named = std::map<std::string, uint64_t>;
  for (size_t u = 0; u < units_.size(); ++u) {
    const json& saved = j["units"][units_[u].name];
    units_[u].unit->stats().restore(saved["busy"], saved["actions"].get<Named>());
    // Checkpoints from before power was windowed have no training counts: they start from zero.
    const json& training = j.value("training_actions", json::object());
    modules::UnitStats counted;
    counted.restore(
        0, training.contains(units_[u].name) ? training[units_[u].name].get<Named>() : Named{});
    training_counts_[u] = counted.counts();
  }
  since_mark();  // the next iteration counts from the restored counters
  add_actions_since_mark(false);
}

}  // namespace td3sim
