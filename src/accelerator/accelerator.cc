#include "accelerator/accelerator.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>

#include "modules/units.h"

namespace td3sim {

using json = nlohmann::json;
using modules::Unit;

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

Accelerator::Accelerator(const Config& config, td3::Datapath& datapath)
    : config_(config),
      clock_(config.hw.achieved_mhz > 0 ? config.hw.achieved_mhz : config.hw.clock_mhz),
      pcie_(config.hw.pcie) {
  for (int u = 0; u < modules::kUnitCount; ++u) {
    units_[u] = make_unit(static_cast<Unit>(u), datapath);
    accounted_.push_back({units_[u]->name(), units_[u].get()});
  }
  accounted_.push_back({"pcie_bridge", &pcie_});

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
}

std::unique_ptr<modules::UnitModel> Accelerator::make_unit(Unit u, td3::Datapath& datapath) const {
  const HwConfig& hw = config_.hw;
  const modules::UnitContext context{config_.td3.replay_capacity, datapath.obs_dim(),
                                     datapath.act_dim(), datapath.replay()};
  switch (u) {  // each entry of the unit table: Model(name, hw.section, context)
#define TD3SIM_MAKE_UNIT(name, model, section) \
  case Unit::name:                             \
    return std::make_unique<modules::model>(#name, hw.section, context);
    TD3SIM_UNITS(TD3SIM_MAKE_UNIT)
#undef TD3SIM_MAKE_UNIT
  }
  throw std::logic_error("accelerator: a unit without a model");
}

void Accelerator::attach(modules::Sequencer& controller) {
  controller_ = &controller;
  accounted_.push_back({"controller", &controller});
  link_index_ = accounted_index("pcie_bridge");
  for (size_t u = 0; u < accounted_.size(); ++u) {  // the link counts on the host's side
    live_counts_.push_back(u == link_index_ ? nullptr : &accounted_[u].unit->stats().counts());
  }
  reset_period();
  training_.counts = steady_.counts = period_.counts;
  controller.observe_commands(this);
}

void Accelerator::Window::add(const IterationTime& t, const std::vector<modules::Counts>& c) {
  time += t;
  for (size_t u = 0; u < counts.size(); ++u) {
    for (int k = 0; k < modules::kCounterCount; ++k) counts[u][k] += c[u][k];
  }
}

void Accelerator::reset_period() {  // in place: it runs once a period
  period_.time = IterationTime{};
  period_.iterations = 0;
  period_.counts.assign(accounted_.size(), modules::Counts{});
}

size_t Accelerator::accounted_index(const std::string& name) const {
  for (size_t i = 0; i < accounted_.size(); ++i) {
    if (accounted_[i].name == name) return i;
  }
  throw std::logic_error("accelerator: no unit named " + name);
}

IterationTime Accelerator::since_mark(uint64_t now_ps) {
  IterationTime t;
  t.pcie_ps = pcie_.link_ps() - pcie_at_mark_;
  t.host_ps = host_ps_ - host_at_mark_;
  t.elapsed_ps = now_ps - time_at_mark_;
  pcie_at_mark_ = pcie_.link_ps();
  host_at_mark_ = host_ps_;
  time_at_mark_ = now_ps;
  return t;
}

modules::Counts Accelerator::link_actions_since_mark() {
  modules::Counts since{};
  const modules::Counts& now = pcie_.stats().counts();
  for (int c = 0; c < modules::kCounterCount; ++c) {
    since[c] = now[c] - link_at_mark_[c];
  }
  link_at_mark_ = now;
  return since;
}

void Accelerator::counts_now(std::vector<modules::Counts>& now) const {
  for (size_t u = 0; u < live_counts_.size(); ++u) {
    now[u] = live_counts_[u] ? *live_counts_[u] : modules::Counts{};
  }
}

Accelerator::Pending& Accelerator::pending(int64_t step) {
  if (pending_.empty() || step < pending_.front().record.step ||
      step > pending_.back().record.step) {
    throw std::logic_error("accelerator: a command for a step not in flight");
  }
  return pending_[static_cast<size_t>(step - pending_.front().record.step)];
}

// Commands come several to an iteration, and thousands of iterations to a DSE design: their
// records reuse the memory of those before (spare_, open_ beyond open_depth_).
void Accelerator::command_begins(modules::Command c) {
  // Whose step: a decision opens the next one; a store is the last decision's step; a training
  // iteration the last store's.
  int64_t step = stored_step_;
  if (c == modules::Command::decide) {
    Pending p;
    if (!spare_.empty()) {
      p = std::move(spare_.back());
      spare_.pop_back();
    }
    p.record = StepRecord{};
    p.record.step = step = next_step_++;
    p.counts.assign(accounted_.size(), modules::Counts{});
    p.gemms.clear();
    p.host_done = p.trained = p.stored = p.train_done = false;
    pending_.push_back(std::move(p));
  } else if (c == modules::Command::store) {
    step = stored_step_ = next_step_ - 1;
  }
  if (open_depth_ == open_.size()) {
    open_.push_back({c,
                     step,
                     std::vector<modules::Counts>(accounted_.size()),
                     std::vector<modules::Counts>(accounted_.size()),
                     {},
                     {}});
  }
  Open& o = open_[open_depth_++];
  o.command = c;
  o.step = step;
  counts_now(o.at);
  std::fill(o.inner.begin(), o.inner.end(), modules::Counts{});
  o.stages_at = controller_->stage_cycles();
  o.inner_stages = {};
}

void Accelerator::command_ends(modules::Command c) {
  if (open_depth_ == 0 || open_[open_depth_ - 1].command != c) {
    throw std::logic_error("accelerator: a command ended that did not begin");
  }
  const Open& o = open_[--open_depth_];
  Open* outer = open_depth_ > 0 ? &open_[open_depth_ - 1] : nullptr;
  Pending& p = pending(o.step);
  // Its own work: the counters' change, less that of the commands inside it; it is also work
  // done inside the command around it.
  for (size_t u = 0; u < live_counts_.size(); ++u) {
    if (!live_counts_[u]) continue;
    const modules::Counts& now = *live_counts_[u];
    for (int k = 0; k < modules::kCounterCount; ++k) {
      const uint64_t own = now[k] - o.at[u][k] - o.inner[u][k];
      p.counts[u][k] += own;
      if (outer) outer->inner[u][k] += own;
    }
  }
  std::array<uint64_t, td3::kStageCount> stages = controller_->stage_cycles();
  for (int s = 0; s < td3::kStageCount; ++s) {
    stages[s] -= o.stages_at[s] + o.inner_stages[s];
    if (outer) outer->inner_stages[s] += stages[s];
  }
  for (int s = 0; s < td3::kStageCount; ++s) p.record.time.stage_cycles[s] += stages[s];
  if (c == modules::Command::store) p.stored = true;
  if (c == modules::Command::train) p.train_done = true;
  commit_completed();
}

void Accelerator::gemm_timed(const modules::GemmTiming& t) {
  if (open_depth_ == 0) throw std::logic_error("accelerator: a GEMM outside a command");
  pending(open_[open_depth_ - 1].step).gemms.push_back(t);
}

void Accelerator::add_gemm(const modules::GemmTiming& t, uint64_t count, uint64_t cycles,
                           int64_t bytes,
                           const std::array<uint64_t, modules::kUnitCount>& unit_cycles,
                           const std::array<uint64_t, modules::kUnitCount>& bound) {
  const td3::GemmOp& g = t.op;
  const std::array<int64_t, 7> key = {
      t.stage, static_cast<int64_t>(g.kind), static_cast<int64_t>(g.net), g.m, g.k, g.n, g.head};
  auto [it, added] = gemm_index_.emplace(key, gemm_rows_.size());
  if (added) gemm_rows_.push_back({t, 0, 0, 0, {}, {}});
  GemmRow& row = gemm_rows_[it->second];
  row.count += count;
  row.cycles += cycles;
  row.bytes += bytes;
  for (int u = 0; u < modules::kUnitCount; ++u) {
    row.unit_cycles[u] += unit_cycles[u];
    row.bound[u] += bound[u];
  }
}

uint64_t Accelerator::host_step(double measured_seconds) {
  const double seconds =
      config_.hw.host.step_time == "measured" ? measured_seconds : config_.env.host_step_us * 1e-6;
  const uint64_t ps = static_cast<uint64_t>(std::llround(seconds * 1e12));
  host_ps_ += ps;
  return ps;
}

void Accelerator::end_iteration(bool trained, uint64_t now_ps) {
  last_ = since_mark(now_ps);
  last_trained_ = trained;
  ++all_iterations_;
  // The host's side of the oldest iteration it has not ended yet.
  auto it =
      std::find_if(pending_.begin(), pending_.end(), [](const Pending& p) { return !p.host_done; });
  if (it == pending_.end()) throw std::logic_error("accelerator: an iteration without a decision");
  it->host_done = true;
  it->trained = trained;
  it->record.time.host_ps = last_.host_ps;
  it->record.time.pcie_ps = last_.pcie_ps;
  it->record.time.elapsed_ps = last_.elapsed_ps;
  const modules::Counts link = link_actions_since_mark();
  for (int k = 0; k < modules::kCounterCount; ++k) it->counts[link_index_][k] += link[k];
  commit_completed();
}

void Accelerator::commit_completed() {
  while (!pending_.empty()) {
    const Pending& p = pending_.front();
    if (!p.host_done || !p.stored || (p.trained && !p.train_done)) return;
    commit(p.record, p.trained, p.counts, p.gemms);
    spare_.push_back(std::move(pending_.front()));
    pending_.erase(pending_.begin());
  }
}

void Accelerator::commit(StepRecord record, bool trained,
                         const std::vector<modules::Counts>& counts,
                         const std::vector<modules::GemmTiming>& gemms) {
  all_total_ += record.time;
  if (trained) {
    training_.add(record.time, counts);
    record.training_index = ++training_.iterations;
    for (const modules::GemmTiming& g : gemms) {
      std::array<uint64_t, modules::kUnitCount> bound{};
      const int b = modules::index(g.bound());
      bound[b] = 1;
      add_gemm(g, 1, g.cycles, g.bytes, g.unit_cycles, bound);
      for (int u = 0; u < modules::kUnitCount; ++u) {
        if (g.unit_cycles[u] > 0) waits_[u][b] += g.cycles - g.unit_cycles[u];
      }
    }
    if (refilling_) {
      refilling_ = false;
    } else {
      period_.add(record.time, counts);
      if (++period_.iterations == config_.td3.policy_delay) {
        steady_.add(period_.time, period_.counts);
        steady_.iterations += period_.iterations;
        reset_period();
      }
    }
  }
  if (keep_records_) records_.push_back(record);
}

std::vector<StepRecord> Accelerator::take_records() {
  std::vector<StepRecord> out;
  out.swap(records_);
  return out;
}

void Accelerator::fence(uint64_t now_ps) {
  // The controller is idle: every iteration the host has ended is done.
  commit_completed();
  if (!pending_.empty()) throw std::logic_error("accelerator: a fence with work in flight");
  const IterationTime t = since_mark(now_ps);
  const modules::Counts link = link_actions_since_mark();
  all_total_ += t;
  if (last_trained_) {
    training_.time += t;
    for (int k = 0; k < modules::kCounterCount; ++k) training_.counts[link_index_][k] += link[k];
  }
  // A drain (the overlapped flow): the period it cut is not steady, and neither is the iteration
  // after it, which has no training to run beside. Sequentially nothing was in flight.
  if (overlapped()) {
    reset_period();
    refilling_ = true;
  }
}

double Accelerator::seconds(const IterationTime& t) const {
  return overlapped() ? t.elapsed_seconds() : t.busy_seconds(clock_);
}

namespace {

using Named = std::map<std::string, uint64_t>;

Named named(const modules::UnitStats& stats, const modules::Counts& counts) {
  Named out;
  for (const auto& [name, count] : stats.actions()) {
    out[name] = counts[static_cast<size_t>(modules::counter_named(name))];
  }
  return out;
}

modules::Counts counts_of(const Named& actions) {
  modules::UnitStats counted;
  counted.restore(0, actions);
  return counted.counts();
}

}  // namespace

json Accelerator::save() const {
  json j;
  j["stage_cycles"] = controller_->stage_cycles();
  j["training_stage_cycles"] = training_.time.stage_cycles;
  j["training_host_ps"] = training_.time.host_ps;
  j["training_pcie_ps"] = training_.time.pcie_ps;
  j["training_elapsed_ps"] = training_.time.elapsed_ps;
  j["all_elapsed_ps"] = all_total_.elapsed_ps;
  j["training_iterations"] = training_.iterations;
  j["all_stage_cycles"] = all_total_.stage_cycles;
  j["all_host_ps"] = all_total_.host_ps;
  j["all_pcie_ps"] = all_total_.pcie_ps;
  j["all_iterations"] = all_iterations_;
  j["host_ps"] = host_ps_;
  j["pcie_ps"] = pcie_.link_ps();
  // A checkpoint follows a fence: nothing is in flight. The steady window, and the period in
  // progress with whether the next iteration refills (a sequential run carries them on).
  j["steady"] = save_window(steady_);
  j["period"] = save_window(period_);
  j["refilling"] = refilling_;
  json gemms = json::array();
  for (const GemmRow& row : gemm_rows_) {
    const td3::GemmOp& g = row.first.op;
    gemms.push_back({{"key",
                      {row.first.stage, static_cast<int>(g.kind), static_cast<int>(g.net), g.m, g.k,
                       g.n, g.head}},
                     {"count", row.count},
                     {"cycles", row.cycles},
                     {"bytes", row.bytes},
                     {"unit_cycles", row.unit_cycles},
                     {"bound", row.bound}});
  }
  j["gemms"] = gemms;
  j["waits"] = waits_;
  for (size_t u = 0; u < accounted_.size(); ++u) {
    const modules::UnitStats& stats = accounted_[u].unit->stats();
    j["units"][accounted_[u].name] = {{"busy", stats.busy_cycles()}, {"actions", stats.actions()}};
    j["training_actions"][accounted_[u].name] = named(stats, training_.counts[u]);
  }
  return j;
}

void Accelerator::restore(const json& j, uint64_t now_ps) {
  // at(), not []: a const json has no value for a missing key, and a crafted checkpoint may lack
  // one (the trainer reports what at() throws).
  controller_->restore_stage_cycles(j.at("stage_cycles"));
  IterationTime& training = training_.time;
  training.stage_cycles = j.at("training_stage_cycles");
  training.host_ps = j.at("training_host_ps");
  training.pcie_ps = j.at("training_pcie_ps");
  // Checkpoints from before the elapsed time was kept were sequential: their phases add up.
  const auto elapsed = [this](const IterationTime& t) {
    return t.host_ps + t.pcie_ps + t.accelerator_cycles() * clock_.period_ps();
  };
  training.elapsed_ps = j.value("training_elapsed_ps", elapsed(training));
  training_.iterations = j.at("training_iterations");
  all_total_.stage_cycles = j.at("all_stage_cycles");
  all_total_.host_ps = j.at("all_host_ps");
  all_total_.pcie_ps = j.at("all_pcie_ps");
  all_total_.elapsed_ps = j.value("all_elapsed_ps", elapsed(all_total_));
  all_iterations_ = j.at("all_iterations");
  host_ps_ = j.at("host_ps");
  pcie_.restore_link_ps(j.at("pcie_ps"));
  // Checkpoints from before the steady window: it starts at the resume.
  steady_ = restore_window(j.value("steady", json::object()));
  period_ = restore_window(j.value("period", json::object()));
  refilling_ = j.value("refilling", true);
  // Checkpoints from before the GEMM table: it starts at the resume. A row's formats are the
  // run's (the config's numerics for its kind).
  gemm_rows_.clear();
  gemm_index_.clear();
  for (const json& row : j.value("gemms", json::array())) {
    const std::array<int64_t, 7> key = row.at("key");
    modules::GemmTiming t;
    t.stage = static_cast<int>(key[0]);
    t.op.kind = static_cast<td3::GemmKind>(key[1]);
    t.op.net = static_cast<td3::Net>(key[2]);
    t.op.m = key[3];
    t.op.k = key[4];
    t.op.n = key[5];
    t.op.head = static_cast<int>(key[6]);
    const numerics::GemmFormats f = config_.td3.numerics.gemm_formats();
    t.op.format = t.op.kind == td3::GemmKind::forward    ? f.forward
                  : t.op.kind == td3::GemmKind::backward ? f.backward
                                                         : f.gradient;
    add_gemm(t, row.at("count"), row.at("cycles"), row.at("bytes"), row.at("unit_cycles"),
             row.at("bound"));
  }
  waits_ = j.value("waits", decltype(waits_){});
  for (size_t u = 0; u < accounted_.size(); ++u) {
    const bool controller = accounted_[u].unit == controller_;
    if (controller && !j.at("units").contains(accounted_[u].name)) {
      // Checkpoints from before the controller was accounted: its busy cycles are its stages'.
      uint64_t busy = 0;
      for (uint64_t c : controller_->stage_cycles()) busy += c;
      controller_->stats().restore(busy, {});
      continue;
    }
    const json& saved = j.at("units").at(accounted_[u].name);
    accounted_[u].unit->stats().restore(saved.at("busy"), saved.at("actions").get<Named>());
    // Checkpoints from before power was windowed have no training counts: they start from zero.
    const json& counted = j.value("training_actions", json::object());
    training_.counts[u] = counts_of(counted.value(accounted_[u].name, Named{}));
  }
  pending_.clear();
  open_depth_ = 0;
  next_step_ = all_iterations_;
  stored_step_ = next_step_ - 1;
  since_mark(now_ps);  // the next iteration counts from the restored counters
  link_actions_since_mark();
}

json Accelerator::save_window(const Window& w) const {
  json j = {{"stage_cycles", w.time.stage_cycles}, {"host_ps", w.time.host_ps},
            {"pcie_ps", w.time.pcie_ps},           {"elapsed_ps", w.time.elapsed_ps},
            {"iterations", w.iterations},          {"actions", json::object()}};
  for (size_t u = 0; u < accounted_.size(); ++u) {
    j["actions"][accounted_[u].name] = named(accounted_[u].unit->stats(), w.counts[u]);
  }
  return j;
}

Accelerator::Window Accelerator::restore_window(const json& j) const {
  Window w{IterationTime{}, 0, std::vector<modules::Counts>(accounted_.size())};
  if (j.empty()) return w;
  w.time.stage_cycles = j.at("stage_cycles");
  w.time.host_ps = j.at("host_ps");
  w.time.pcie_ps = j.at("pcie_ps");
  w.time.elapsed_ps = j.at("elapsed_ps");
  w.iterations = j.at("iterations");
  for (size_t u = 0; u < accounted_.size(); ++u) {
    w.counts[u] = counts_of(j.at("actions").value(accounted_[u].name, Named{}));
  }
  return w;
}

}  // namespace td3sim
