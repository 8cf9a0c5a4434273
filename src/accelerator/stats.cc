#include "accelerator/stats.h"

#include <cstdio>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

namespace td3sim {

using json = nlohmann::json;

namespace {

// Descriptions by dotted pattern; `*` stands for one name (a unit, phase, stage, action or
// resource). The first pattern that matches a name describes it.
const std::vector<std::pair<const char*, const char*>> kDescriptions = {
    {"clock_mhz", "MHz: the clock the design ran at"},
    {"clock.requested_mhz", "MHz: hw.clock_mhz, the clock asked for"},
    {"clock.fmax_mhz", "MHz: the highest clock the design closes timing at"},
    {"clock.achieved_mhz", "MHz: the clock it would be implemented at (Vitis frequency scaling)"},
    {"clock.scheduled_ns", "ns: the scheduled path's delay"},
    {"clock.datapath_ns", "ns: the PEs' combinational path"},
    {"clock.levels", "logic levels of the PEs' combinational path"},
    {"clock.congestion", "the routing congestion factor from the LUT utilisation"},
    {"clock.lut_utilisation", "LUTs used over the device's"},
    {"clock.minimum_mhz", "MHz: the lowest clock the flow accepts"},
    {"clock.builds", "1 when the design builds at all (its clock is not refused)"},
    {"clock.implemented", "1 when it ran at its achieved clock"},
    {"training_iterations", "training iterations run"},
    {"fips", "training iterations per simulated second, in the steady state (fips_window)"},
    {"fips_window.steady", "1 when FIPS and power are over whole steady policy periods"},
    {"fips_window.iterations", "training iterations FIPS and power were measured on"},
    {"fips_window.left_out",
     "training iterations not counted (after the start or a fence, or in a cut period)"},
    {"fips_window.period", "iterations in one policy period (td3.policy_delay)"},
    {"seconds_per_iteration", "s: one steady-state training iteration (1 / fips)"},
    {"busy_seconds_per_iteration",
     "s per training iteration: every phase's busy time, summed (more than the elapsed time "
     "when they overlap)"},
    {"all_iterations.count", "full iterations, the random start steps included"},
    {"all_iterations.seconds", "s: their simulated time"},
    {"kernel_seconds", "s: the SystemC kernel's (or the plain engine's) time at the end"},
    {"cycles_per_iteration.total",
     "cycles per training iteration: the phases' busy cycles, summed"},
    {"cycles_per_iteration.by_phase.*",
     "cycles per training iteration this phase was busy (host and PCIe at the accelerator clock)"},
    {"cycles_per_iteration.by_stage.*", "cycles per training iteration in this controller stage"},
    {"seconds_per_iteration_by_phase.*", "s per training iteration this phase was busy"},
    {"units.*.busy",
     "cycles this unit was busy over the run, random start steps included "
     "(the PCIe bridge: picoseconds)"},
    {"units.*.actions.*", "actions of this kind over the run, random start steps included"},
    {"array.pe_count", "processing elements in all arrays"},
    {"array.macs", "multiply-accumulates over the run"},
    {"array.utilisation_while_busy", "MACs over PEs x busy cycles"},
    {"array.macs_per_iteration", "multiply-accumulates per training iteration"},
    {"array.peak_fips", "FIPS if every PE did a useful MAC every cycle and nothing else took time"},
    {"array.share_of_peak", "fips over peak_fips"},
    {"buffers.*.capacity_bytes", "bytes the buffer holds (its configured capacity)"},
    {"buffers.*.reserved_bytes", "bytes reserved in it for weights and optimizer state"},
    {"buffers.*.peak_bytes", "bytes: its peak occupancy over the run"},
    {"buffers.*.bram36", "BRAM36 blocks it takes"},
    {"buffers.*.uram288", "URAM288 blocks it takes"},
    {"hbm.storage_bytes", "bytes of replay storage in HBM"},
    {"hbm.occupancy_bytes", "bytes of it holding transitions at the end"},
    {"resources.units.*.*", "this module's resources of this kind"},
    {"resources.total.*", "the design's resources of this kind (the shell included)"},
    {"resources.capacity.*", "the device's resources of this kind"},
    {"resources.utilisation.*", "resources of this kind used over the device's"},
    {"resources.fits", "1 when every resource fits the device"},
    {"power.static_w", "W: static power (hw.energy.static_w)"},
    {"power.dynamic_w", "W: every module's dynamic power, summed"},
    {"power.total_w", "W: static plus dynamic"},
    {"power.units_w.*", "W: this module's dynamic power (its actions x energy per action / time)"},
    {"power.actions.*.*", "actions of this kind in the power window (FIPS's steady window)"},
    {"power.seconds", "s: the power window's simulated time"},
    {"power.fips_per_w", "FIPS per watt of the total power"},
    {"waits.*.cycles_per_iteration",
     "cycles per training iteration this unit, done with its part of a GEMM, waited for the "
     "slowest unit of that GEMM"},
    {"waits.*.on.*", "of those, the cycles it waited for this (the bounding) unit"},
    {"timing_only", "1 when the estimate timed the schedule without the training math"},
    {"speedup_over_this_cpu", "the modelled FIPS over this CPU's (estimate --cpu-iterations)"},
    {"this_cpu.*", "this CPU's baseline (estimate --cpu-iterations; see its conditions)"},
};

std::vector<std::string> split(const std::string& name) {
  std::vector<std::string> parts;
  std::stringstream in(name);
  for (std::string part; std::getline(in, part, '.');) parts.push_back(part);
  return parts;
}

bool matches(const std::vector<std::string>& pattern, const std::vector<std::string>& name) {
  if (pattern.size() != name.size()) return false;
  for (size_t i = 0; i < name.size(); ++i) {
    if (pattern[i] != "*" && pattern[i] != name[i]) return false;
  }
  return true;
}

std::string description_of(const std::string& name) {
  const std::vector<std::string> parts = split(name);
  for (const auto& [pattern, text] : kDescriptions) {
    if (matches(split(pattern), parts)) return text;
  }
  throw std::logic_error("stats: no description for " + name);
}

// Numbers and booleans into `out`, strings into `text`, under dotted names.
void flatten(const json& j, const std::string& name, json& out,
             std::vector<std::pair<std::string, std::string>>& text) {
  if (j.is_object()) {
    for (const auto& [key, value] : j.items()) {
      if (name.empty() && key == "gemms") continue;  // gemms.csv
      flatten(value, name.empty() ? key : name + "." + key, out, text);
    }
  } else if (j.is_number() || j.is_boolean()) {
    out[name] = {{"value", j.is_boolean() ? json(j.get<bool>() ? 1 : 0) : j},
                 {"description", description_of(name)}};
  } else if (j.is_string()) {
    if (!j.get<std::string>().empty()) text.emplace_back(name, j.get<std::string>());
  } else if (j.is_array() && !j.empty()) {
    std::string joined;
    for (const json& v : j) joined += (joined.empty() ? "" : ", ") + v.dump();
    text.emplace_back(name, joined);
  }
}

std::string number(const json& v) {
  if (v.is_number_integer() || v.is_number_unsigned()) return v.dump();
  char cell[32];
  std::snprintf(cell, sizeof cell, "%.10g", v.get<double>());
  return cell;
}

}  // namespace

json stats(const json& report) {
  json out = json::object();
  std::vector<std::pair<std::string, std::string>> text;
  flatten(report, "", out, text);
  return out;
}

std::string stats_text(const json& report) {
  json out = json::object();
  std::vector<std::pair<std::string, std::string>> text;
  flatten(report, "", out, text);
  std::string s =
      "# td3sim accelerator statistics: summary.json's \"accelerator\", one number a "
      "line (name value # description)\n";
  for (const auto& [name, value] : text) s += "# " + name + ": " + value + "\n";
  s += "\n";
  for (const auto& [name, entry] : out.items()) {
    char line[512];
    std::snprintf(line, sizeof line, "%-56s %20s  # %s\n", name.c_str(),
                  number(entry["value"]).c_str(), entry["description"].get<std::string>().c_str());
    s += line;
  }
  return s;
}

std::string gemms_csv(const json& report) {
  std::string s =
      "stage,net,kind,head,m,k,n,format_a,format_b,per_iteration,cycles_each,"
      "cycles_per_iteration,utilisation,bytes_per_iteration,bound";
  std::vector<std::string> units;
  for (const json& row : report.at("gemms")) {
    for (const auto& [unit, cycles] : row.at("unit_cycles_per_iteration").items()) {
      bool seen = false;
      for (const std::string& u : units) seen = seen || u == unit;
      if (!seen) units.push_back(unit);
    }
  }
  for (const std::string& u : units) s += ",cycles_per_iteration." + u;
  s += "\n";
  auto quoted = [](const std::string& v) { return "\"" + v + "\""; };
  for (const json& row : report.at("gemms")) {
    s += row.at("stage").get<std::string>() + "," + row.at("net").get<std::string>() + "," +
         row.at("kind").get<std::string>() + "," + row.at("head").dump() + "," +
         row.at("m").dump() + "," + row.at("k").dump() + "," + row.at("n").dump() + "," +
         quoted(row.at("format_a")) + "," + quoted(row.at("format_b")) + "," +
         number(row.at("per_iteration")) + "," + number(row.at("cycles_each")) + "," +
         number(row.at("cycles_per_iteration")) + "," + number(row.at("utilisation")) + "," +
         number(row.at("bytes_per_iteration")) + "," + row.at("bound").get<std::string>();
    const json& cycles = row.at("unit_cycles_per_iteration");
    for (const std::string& u : units) s += "," + (cycles.contains(u) ? number(cycles[u]) : "0");
    s += "\n";
  }
  return s;
}

}  // namespace td3sim
