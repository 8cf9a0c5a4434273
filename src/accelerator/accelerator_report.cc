// The accelerator's side of summary.json: FIPS, time by phase and by unit, utilisation, buffers,
// resources and power, all built from the top's one list of units (Accelerator::accounted_).
#include "accelerator/accelerator.h"

#include <cstdio>

#include "modules/units/bram_buffer.h"
#include "modules/units/hbm_replay_buffer.h"
#include "modules/units/systolic_array.h"

namespace td3sim {

using json = nlohmann::json;
using modules::Unit;

double Accelerator::fips() const {
  const Window& w = fips_window();
  const double s = seconds(w.time);
  return s > 0 ? static_cast<double>(w.iterations) / s : 0.0;
}

json Accelerator::report(Gemms gemms) const {
  const double n = static_cast<double>(std::max<int64_t>(training_.iterations, 1));
  const IterationTime& totals = training_.time;
  json r;
  r["clock_mhz"] = clock_.mhz();  // the clock it ran at
  const modules::Closure c = closure();
  r["clock"] = {{"requested_mhz", c.requested_mhz},
                {"fmax_mhz", c.fmax_mhz},
                {"achieved_mhz", c.achieved_mhz},
                {"limit", c.limit},
                {"scheduled_ns", c.scheduled_ns},
                {"datapath_ns", c.datapath_ns},
                {"levels", c.levels},
                {"congestion", c.congestion},
                {"lut_utilisation", c.lut_utilisation},
                {"minimum_mhz", c.minimum_mhz},
                {"builds", c.builds()},
                {"refusal", c.refusal()},
                {"implemented", clock_.mhz() == c.achieved_mhz},
                {"describe", c.describe()}};
  r["training_iterations"] = training_.iterations;
  r["fips"] = fips();
  // What FIPS (and power) was measured on: the steady state's whole policy periods, or every
  // training iteration while there was less than one period.
  const Window& window = fips_window();
  r["fips_window"] = {{"steady", steady()},
                      {"iterations", window.iterations},
                      {"left_out", training_.iterations - window.iterations},
                      {"period", config_.td3.policy_delay}};
  r["flow"] = overlapped() ? "overlapped" : "sequential";
  // The steady state's iteration: 1 / FIPS.
  r["seconds_per_iteration"] =
      window.iterations > 0 ? seconds(window.time) / static_cast<double>(window.iterations) : 0.0;
  // The busy time of all phases, summed: the elapsed time in the sequential flow, more than it in
  // the overlapped one (the difference is the overlap).
  r["busy_seconds_per_iteration"] = totals.busy_seconds(clock_) / n;
  // Every iteration (random start steps too), and the SystemC kernel's own clock: the two agree
  // when every cycle the model spends is accounted to a phase.
  r["all_iterations"] = {{"count", all_iterations_}, {"seconds", seconds(all_total_)}};
  r["kernel_seconds"] = static_cast<double>(end_ps_) * 1e-12;
  json phases, stages;
  double total = 0;
  for (const auto& [name, cycles] : totals.phase_cycles(clock_)) {
    phases[name] = cycles / n;
    total += cycles / n;
  }
  for (int s = 0; s < td3::kStageCount; ++s) {
    stages[td3::stage_name(td3::Stage(s))] = static_cast<double>(totals.stage_cycles[s]) / n;
  }
  r["cycles_per_iteration"] = {{"total", total}, {"by_phase", phases}, {"by_stage", stages}};
  json seconds;
  for (const auto& [name, cycles] : totals.phase_cycles(clock_)) {
    seconds[name] = clock_.seconds(cycles / n);
  }
  r["seconds_per_iteration_by_phase"] = seconds;

  // Units: cumulative over the whole run (random start steps included); busy cycles of the
  // PCIe bridge are picoseconds.
  json units;
  for (const Entry& e : accounted_) {
    json u;
    u["busy"] = e.unit->stats().busy_cycles();
    u["busy_unit"] = e.unit == static_cast<const modules::Accounted*>(&pcie_) ? "ps" : "cycles";
    for (const auto& [action, count] : e.unit->stats().actions()) u["actions"][action] = count;
    units[e.name] = u;
  }
  r["units"] = units;
  const modules::SystolicArray& array = unit<modules::SystolicArray>(Unit::systolic_array);
  const uint64_t macs = array.stats().action(modules::Counter::macs_fp32) +
                        array.stats().action(modules::Counter::macs_bfp);
  const double pe = static_cast<double>(array.pe_count());
  const uint64_t array_busy = array.stats().busy_cycles();
  const modules::Counts& array_training = training_.counts[accounted_index(array.name())];
  // The training iterations' MACs, and the FIPS these PEs would reach if every one of them did a
  // useful MAC on every cycle and nothing else took time: the ceiling of any schedule.
  const double macs_per_iteration =
      static_cast<double>(of(array_training, modules::Counter::macs_fp32) +
                          of(array_training, modules::Counter::macs_bfp)) /
      n;
  const double peak_fips = macs_per_iteration > 0 ? pe * clock_.hz() / macs_per_iteration : 0.0;
  r["array"] = {
      {"pe_count", array.pe_count()},
      {"macs", macs},
      {"utilisation_while_busy", array_busy ? static_cast<double>(macs) / (pe * array_busy) : 0.0},
      {"macs_per_iteration", macs_per_iteration},
      {"peak_fips", peak_fips},
      {"share_of_peak", peak_fips > 0 ? fips() / peak_fips : 0.0},
  };
  json buffers;
  for (const Unit u : {Unit::weight_buffer, Unit::intermediate_buffer, Unit::gradient_buffer}) {
    const modules::BramBuffer* b = &unit<modules::BramBuffer>(u);
    buffers[b->name()] = {{"capacity_bytes", b->capacity_bytes()},
                          {"reserved_bytes", b->reserved_bytes()},
                          {"peak_bytes", b->peak_bytes()},
                          {"bram36", b->bram36()},
                          {"uram288", b->uram288()}};
  }
  r["buffers"] = buffers;
  const modules::HbmReplayBuffer& hbm = unit<modules::HbmReplayBuffer>(Unit::hbm_replay_buffer);
  r["hbm"] = {{"storage_bytes", hbm.storage_bytes()}, {"occupancy_bytes", hbm.occupancy_bytes()}};
  r["resources"] = resources();
  r["power"] = power();
  if (gemms == Gemms::included) {
    r["gemms"] = gemm_report();
    r["waits"] = wait_report();
  }
  return r;
}

json Accelerator::gemm_report() const {
  const double n = static_cast<double>(std::max<int64_t>(training_.iterations, 1));
  const double pe =
      static_cast<double>(unit<modules::SystolicArray>(Unit::systolic_array).pe_count());
  json rows = json::array();
  for (const GemmRow& row : gemm_rows_) {
    const td3::GemmOp& g = row.first.op;
    const double macs = static_cast<double>(g.m * g.k * g.n) * static_cast<double>(row.count);
    json units;
    for (int u = 0; u < modules::kUnitCount; ++u) {
      if (row.unit_cycles[u] > 0) {
        units[modules::unit_name(Unit(u))] = static_cast<double>(row.unit_cycles[u]) / n;
      }
    }
    int bound = 0;  // the unit that bound it most often
    for (int u = 1; u < modules::kUnitCount; ++u) {
      if (row.bound[u] > row.bound[bound]) bound = u;
    }
    const char* kind = g.kind == td3::GemmKind::forward    ? "forward"
                       : g.kind == td3::GemmKind::backward ? "backward"
                                                           : "gradient";
    // Built in place: an initializer list would copy every value once more.
    json& r = rows.emplace_back(json::object());
    r["stage"] = row.first.stage >= 0 ? td3::stage_name(td3::Stage(row.first.stage)) : "";
    r["net"] = td3::net_name(g.net);
    r["kind"] = kind;
    r["head"] = g.head;
    r["m"] = g.m;
    r["k"] = g.k;
    r["n"] = g.n;
    r["format_a"] = numerics::to_string(g.format.left);
    r["format_b"] = numerics::to_string(g.format.right);
    r["per_iteration"] = static_cast<double>(row.count) / n;
    r["cycles_per_iteration"] = static_cast<double>(row.cycles) / n;
    r["cycles_each"] = row.count ? static_cast<double>(row.cycles) / row.count : 0.0;
    r["utilisation"] = row.cycles ? macs / (pe * static_cast<double>(row.cycles)) : 0.0;
    r["bytes_per_iteration"] = static_cast<double>(row.bytes) / n;
    r["unit_cycles_per_iteration"] = std::move(units);
    r["bound"] = modules::unit_name(Unit(bound));
  }
  return rows;
}

json Accelerator::wait_report() const {
  const double n = static_cast<double>(std::max<int64_t>(training_.iterations, 1));
  json waits = json::object();
  for (int u = 0; u < modules::kUnitCount; ++u) {
    double total = 0;
    json on = json::object();
    for (int b = 0; b < modules::kUnitCount; ++b) {
      if (waits_[u][b] == 0) continue;
      on[modules::unit_name(Unit(b))] = static_cast<double>(waits_[u][b]) / n;
      total += static_cast<double>(waits_[u][b]) / n;
    }
    if (!on.empty())
      waits[modules::unit_name(Unit(u))] = {{"cycles_per_iteration", total}, {"on", on}};
  }
  return waits;
}

numerics::NumberFormat Accelerator::pe_format() const {
  return config_.td3.numerics.widest();
}

modules::Costing Accelerator::costing() const {
  return {config_.hw.resources, config_.hw.energy, pe_format()};
}

std::vector<std::pair<std::string, modules::Resources>> Accelerator::resource_parts() const {
  const modules::Costing k = costing();
  std::vector<std::pair<std::string, modules::Resources>> parts;
  for (const Entry& e : accounted_) parts.emplace_back(e.name, e.unit->resources(k));
  parts.emplace_back("shell", config_.hw.resources.shell);
  return parts;
}

modules::Closure Accelerator::closure() const {
  modules::Resources total;
  for (const auto& part : resource_parts()) total += part.second;
  const modules::SystolicArray& array = unit<modules::SystolicArray>(Unit::systolic_array);
  return modules::close_timing(config_.hw.timing, config_.hw.clock_mhz,
                               total.lut / config_.hw.device.capacity.lut,
                               array.combinational_levels(costing()));
}

json Accelerator::resources() const {
  const auto parts = resource_parts();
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

std::string design_misfit(const json& resources) {
  if (resources.value("fits", true)) return "";
  std::string over;
  for (const auto& name : resources["over_capacity"]) {
    char part[64];
    std::snprintf(part, sizeof part, "%s%s %.0f%%", over.empty() ? "" : ", ",
                  name.get<std::string>().c_str(),
                  100.0 * resources["utilisation"][name.get<std::string>()].get<double>());
    over += part;
  }
  return "the design does not fit the " + resources["device"].get<std::string>() + ": " + over +
         " of its capacity";
}

json Accelerator::power() const {
  const modules::Costing k = costing();
  const modules::EnergyCosts& e = config_.hw.energy;
  const Window& window = fips_window();
  const double seconds = this->seconds(window.time);
  json units, actions;  // watts by unit, and the actions of the window they are charged for
  double dynamic = 0;
  for (size_t u = 0; u < accounted_.size(); ++u) {
    const double pj = accounted_[u].unit->energy_pj(window.counts[u], k);
    const double w = seconds > 0 ? pj * 1e-12 / seconds : 0.0;
    units[accounted_[u].name] = w;
    dynamic += w;
    for (const auto& [name, count] : accounted_[u].unit->stats().actions()) {
      actions[accounted_[u].name][name] =
          window.counts[u][static_cast<size_t>(modules::counter_named(name))];
    }
  }
  const double total = e.static_w + dynamic;
  return {{"static_w", e.static_w},
          {"dynamic_w", dynamic},
          {"total_w", total},
          {"units_w", units},
          {"actions", actions},
          {"seconds", seconds},
          {"fips_per_w", total > 0 ? fips() / total : 0.0}};
}

}  // namespace td3sim
