#include "experiments/calibrate.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>

#include "config/yaml_file.h"
#include "experiments/calibration_rows.h"
#include "experiments/estimate_child.h"
#include "io/files.h"

namespace td3sim {

namespace fs = std::filesystem;
using json = nlohmann::json;

using namespace calibration_rows;

namespace {

// The fit's state and its memory of estimates.
// Seconds as m:ss.
std::string clock_text(double seconds) {
  const long s = std::lround(seconds);
  char text[32];
  std::snprintf(text, sizeof text, "%ld:%02ld", s / 60, s % 60);
  return text;
}

class Calibration {
 public:
  Calibration(const CalibrationConfig& c, const std::string& binary, int jobs)
      : c_(c), binary_(binary), jobs_(std::max(1, jobs)) {
    paper_ = read_yaml_file(c.paper, "paper tables");
  }

  double paper(const std::string& design, const std::string& row) const {
    const char* table = std::find(kTable3Rows.begin(), kTable3Rows.end(), row) != kTable3Rows.end()
                            ? "table3"
                            : "table4";
    return paper_[table]["paper"][row][design].as<double>(NAN);
  }

  // Parameter values from the search's coordinates u in [0, 1].
  double value(size_t i, double u) const {
    const CalibrationConfig::Free& p = c_.free[i];
    const double v = p.log ? p.lo * std::pow(p.hi / p.lo, u) : p.lo + u * (p.hi - p.lo);
    return p.integer ? std::round(v) : std::stod(format_value(v, false));
  }
  double coordinate(size_t i, double v) const {
    const CalibrationConfig::Free& p = c_.free[i];
    return p.log ? std::log(v / p.lo) / std::log(p.hi / p.lo) : (v - p.lo) / (p.hi - p.lo);
  }

  std::string args(const CalibrationConfig::Design& d, const std::vector<double>& values,
                   const std::vector<Override>& extra = {}) const {
    std::string a = "--cpu-iterations 0 --env " + shell_quote(c_.env) + " -n " +
                    std::to_string(c_.iterations) + " --hw " + shell_quote(c_.base) +
                    " --variant " + shell_quote(d.variant);
    for (const auto& r : c_.readings) a += " --set " + shell_quote(r.key_path + "=" + r.value);
    for (const auto& r : d.readings) a += " --set " + shell_quote(r.key_path + "=" + r.value);
    for (size_t i = 0; i < c_.free.size(); ++i) {
      const auto& p = c_.free[i];
      if (p.applies_to(d.name)) {
        a += " --set " + shell_quote(p.key + "=" + format_value(values[i], p.integer));
      }
    }
    for (const auto& r : extra) a += " --set " + shell_quote(r.key_path + "=" + r.value);
    return a;
  }

  // The estimates of every design at `values` with `extra` settings last.
  std::vector<json> estimate_with(const std::vector<double>& values,
                                  const std::vector<Override>& extra) {
    std::vector<std::pair<std::string, std::string>> todo;
    for (const auto& d : c_.designs) todo.emplace_back(args(d, values, extra), d.name);
    run_children(todo);
    std::vector<json> out;
    for (const auto& t : todo) out.push_back(cache_.at(t.first));
    return out;
  }

  // The estimates of `designs` at each of `points`, `jobs` children at a time.
  void estimate(const std::vector<std::vector<double>>& points,
                const std::vector<size_t>& designs) {
    std::vector<std::pair<std::string, std::string>> todo;  // args, design
    std::set<std::string> queued;
    for (const auto& p : points) {
      for (size_t d : designs) {
        const std::string a = args(c_.designs[d], p);
        if (!cache_.count(a) && queued.insert(a).second) todo.emplace_back(a, c_.designs[d].name);
      }
    }
    run_children(todo);
  }

  // Runs the estimates `todo` (args, design) that are not remembered yet, `jobs` at a time.
  void run_children(std::vector<std::pair<std::string, std::string>> todo) {
    todo.erase(std::remove_if(todo.begin(), todo.end(),
                              [this](const auto& t) { return cache_.count(t.first) > 0; }),
               todo.end());
    std::atomic<size_t> next{0};
    std::mutex mutex;
    std::string error;
    auto work = [&] {
      for (size_t i; (i = next++) < todo.size();) {
        try {
          json r = estimate_in_child(binary_, todo[i].first,
                                     "calibrate " + c_.name + ": estimate of " + todo[i].second);
          std::lock_guard<std::mutex> lock(mutex);
          cache_[todo[i].first] = std::move(r);
        } catch (const std::exception& e) {
          std::lock_guard<std::mutex> lock(mutex);
          if (error.empty()) error = e.what();
        }
      }
    };
    std::vector<std::thread> threads;
    for (int j = 0; j < std::min<int>(jobs_, static_cast<int>(todo.size())); ++j)
      threads.emplace_back(work);
    for (auto& t : threads) t.join();
    estimates_ += todo.size();
    if (!error.empty()) throw ConfigError(error);
  }

  const json& report(size_t design, const std::vector<double>& values) const {
    return cache_.at(args(c_.designs[design], values));
  }

  // The objective over `designs`: the cells' squared log errors, plus for every violated
  // constraint among those designs 10⁴·(its log violation)²: a 1% violation costs as much as a
  // cell off by 100%.
  double cost(const std::vector<double>& values, const std::vector<size_t>& designs) const {
    double sum = 0;
    for (size_t d : designs) {
      const json& r = report(d, values);
      for (const std::string& row : c_.rows) {
        const double e = std::log(row_of(r, row) / paper(c_.designs[d].name, row));
        sum += e * e;
      }
    }
    return sum + penalty(values, designs);
  }

  double penalty(const std::vector<double>& values, const std::vector<size_t>& designs) const {
    double sum = 0;
    auto violated = [&sum](double excess) {  // excess > 0: by how much, in log
      sum += 1e4 * excess * excess;
    };
    for (size_t d : designs) {
      const json& r = report(d, values);
      if (c_.fits) {
        for (const auto& [k, used] : r["resources"]["total"].items()) {
          const double cap = r["resources"]["capacity"].value(k, INFINITY);
          if (used.get<double>() > cap) violated(std::log(used.get<double>() / cap));
        }
        const json& clock = r["clock"];  // and Vitis builds it
        if (!clock["builds"].get<bool>()) {
          violated(std::log(clock["minimum_mhz"].get<double>() / clock["fmax_mhz"].get<double>()));
        }
      }
    }
    for (const auto& o : c_.orders) {
      if (!o.hard) continue;
      const size_t l = index(o.left_design), r = index(o.right_design);
      if (std::find(designs.begin(), designs.end(), l) == designs.end() ||
          std::find(designs.begin(), designs.end(), r) == designs.end()) {
        continue;
      }
      const double a = row_of(report(l, values), o.left_row);
      const double b = row_of(report(r, values), o.right_row);
      if (o.strict ? !(a < b) : !(a <= b)) violated(std::log(a / b) + 1e-3);
    }
    return sum;
  }

  bool holds(const CalibrationConfig::Order& o, const std::vector<double>& values) const {
    const double a = row_of(report(index(o.left_design), values), o.left_row);
    const double b = row_of(report(index(o.right_design), values), o.right_row);
    return o.strict ? a < b : a <= b;
  }

  size_t index(const std::string& design) const {
    for (size_t i = 0; i < c_.designs.size(); ++i) {
      if (c_.designs[i].name == design) return i;
    }
    throw std::logic_error("calibrate: no design " + design);
  }

  // Coordinate search from `start` over the parameters that touch `designs`. Each parameter
  // has its own step, in units of its bounds' width (or of their log ratio): it tries one step up
  // and one down (both estimated at once) and keeps the better if it lowers the cost; a move
  // doubles that parameter's step (to at most 1/4) and a failure halves it. The search ends when
  // every step is below the file's tolerance, or at its budget of evaluations.
  std::vector<double> fit(std::vector<double> values, const std::vector<size_t>& designs,
                          double step, const std::string& label) {
    std::vector<size_t> params;
    for (size_t i = 0; i < c_.free.size(); ++i) {
      for (size_t d : designs) {
        if (c_.free[i].applies_to(c_.designs[d].name)) {
          params.push_back(i);
          break;
        }
      }
    }
    estimate({values}, designs);
    double best = cost(values, designs);
    int64_t evaluations = 1;
    std::vector<double> steps(c_.free.size(), step);
    for (int pass = 1; evaluations < c_.max_evaluations; ++pass) {
      bool searching = false;
      for (size_t i : params) {
        if (steps[i] < c_.tolerance) continue;
        searching = true;
        std::vector<size_t> touched;
        for (size_t d : designs) {
          if (c_.free[i].applies_to(c_.designs[d].name)) touched.push_back(d);
        }
        std::vector<std::vector<double>> trials;
        const double u = coordinate(i, values[i]);
        for (const double sign : {+1.0, -1.0}) {
          std::vector<double> t = values;
          t[i] = value(i, std::clamp(u + sign * steps[i], 0.0, 1.0));
          if (t[i] != values[i]) trials.push_back(t);
        }
        estimate(trials, touched);
        evaluations += static_cast<int64_t>(trials.size());
        bool moved = false;
        for (const auto& t : trials) {
          const double c = cost(t, designs);
          if (c < best) {
            best = c;
            values = t;
            moved = true;
          }
        }
        steps[i] = moved ? std::min(0.25, 2 * steps[i]) : steps[i] / 2;
      }
      std::fprintf(stderr,
                   "calibrate %s: %s: pass %d, cost %.6g, %lld evaluations (at most %lld), %s\n",
                   c_.name.c_str(), label.c_str(), pass, best, static_cast<long long>(evaluations),
                   static_cast<long long>(c_.max_evaluations), clock_text(elapsed()).c_str());
      if (!searching) break;
    }
    return values;
  }

  size_t estimates() const { return estimates_; }
  double elapsed() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
  }

 private:
  std::chrono::steady_clock::time_point started_ = std::chrono::steady_clock::now();
  const CalibrationConfig& c_;
  std::string binary_;
  int jobs_;
  YAML::Node paper_;
  std::map<std::string, json> cache_;
  size_t estimates_ = 0;
};

// A design's hardware config: the base, the readings and the fitted values, as nested YAML.
std::string design_yaml(const CalibrationConfig& c, const CalibrationConfig::Design& d,
                        const std::vector<double>& values) {
  // key path (without "hw.") -> YAML text, in the order: shared readings, the design's, fitted.
  std::vector<std::pair<std::vector<std::string>, std::string>> leaves;
  auto add = [&leaves](const std::string& key, const std::string& text) {
    std::vector<std::string> path;
    std::stringstream s(key.substr(3));
    for (std::string part; std::getline(s, part, '.');) path.push_back(part);
    for (auto& l : leaves) {
      if (l.first == path) {
        l.second = text;
        return;
      }
    }
    leaves.emplace_back(path, text);
  };
  for (const auto& r : c.readings) add(r.key_path, r.value);
  for (const auto& r : d.readings) add(r.key_path, r.value);
  for (size_t i = 0; i < c.free.size(); ++i) {
    const auto& p = c.free[i];
    if (p.applies_to(d.name)) add(p.key, format_value(values[i], p.integer));
  }
  // Group by path prefix, keeping the first appearance's order.
  YAML::Node root(YAML::NodeType::Map);
  for (const auto& [path, text] : leaves) {
    YAML::Node node = root;
    for (size_t i = 0; i + 1 < path.size(); ++i) {
      if (!node[path[i]]) node[path[i]] = YAML::Node(YAML::NodeType::Map);
      node.reset(node[path[i]]);
    }
    node[path.back()] = YAML::Load(text);
  }
  const std::string base =
      fs::path(find_named_config(default_config_path(), "hw", c.base, c.base)).string();
  std::string include = fs::relative(base, fs::absolute(c.out)).generic_string();
  YAML::Emitter out;
  out << YAML::BeginMap << YAML::Key << "include" << YAML::Value << include;
  for (const auto& kv : root) out << YAML::Key << kv.first << YAML::Value << kv.second;
  out << YAML::EndMap;
  return "# " + d.name + " on the calibrated device: pair with --variant " + d.variant +
         ".\n# Written by `td3sim calibrate " + c.shown +
         "` (docs/calibration.md): the base config, the\n# design's structural readings and the "
         "fitted values. Do not edit; change the calibration file and\n# rerun it.\n" +
         out.c_str() + "\n";
}

std::string percent(double model, double paper) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%+.1f%%", 100.0 * (model / paper - 1.0));
  return buf;
}

std::string cell_text(double v, const std::string& row) {
  char buf[64];
  if (row == "ff" || row == "lut") {
    std::snprintf(buf, sizeof buf, "%.0fK", v / 1000.0);
  } else if (row == "power_w" || row == "dynamic_w" || row == "fips_per_w") {
    std::snprintf(buf, sizeof buf, "%.1f", v);
  } else {
    std::snprintf(buf, sizeof buf, "%.0f", v);
  }
  return buf;
}

// The paper's direction between every pair of designs in every row, against the model's: the
// sign of a − b in both (a tie is a direction too). {agree, total, the pairs that do not}.
json pairwise_directions(const json& cells, const std::vector<CalibrationConfig::Design>& designs) {
  auto sign = [](double x) { return (x > 0) - (x < 0); };
  int agree = 0, total = 0;
  json differ = json::array();
  for (const std::string& row : kAllRows) {
    for (size_t a = 0; a < designs.size(); ++a) {
      for (size_t b = a + 1; b < designs.size(); ++b) {
        const json& x = cells[designs[a].name][row];
        const json& y = cells[designs[b].name][row];
        const double paper = x["paper"].get<double>() - y["paper"].get<double>();
        const double model = x["model"].get<double>() - y["model"].get<double>();
        ++total;
        if (sign(paper) == sign(model)) {
          ++agree;
        } else {
          char text[160];
          std::snprintf(text, sizeof text, "%s: %s − %s: paper %+.4g, model %+.4g", row.c_str(),
                        designs[a].name.c_str(), designs[b].name.c_str(), paper, model);
          differ.push_back(text);
        }
      }
    }
  }
  return {{"agree", agree}, {"total", total}, {"differ", differ}};
}

// The rows where one constant, the same for every design, would put every cell within ±10% of
// the paper's: max · 0.9 <= min · 1.1. Their cells say little about the model.
std::vector<std::string> rows_a_constant_passes(const json& cells,
                                                const std::vector<CalibrationConfig::Design>& ds) {
  std::vector<std::string> out;
  for (const std::string& row : kAllRows) {
    double lo = INFINITY, hi = -INFINITY;
    for (const auto& d : ds) {
      const double p = cells[d.name][row]["paper"].get<double>();
      lo = std::min(lo, p);
      hi = std::max(hi, p);
    }
    if (hi * 0.9 <= lo * 1.1) out.push_back(row);
  }
  return out;
}

}  // namespace

CalibrateResult run_calibration(const CalibrationConfig& c, const CalibrateOptions& options,
                                const std::string& binary) {
  Calibration cal(c, binary, options.jobs);
  std::vector<size_t> all;
  for (size_t i = 0; i < c.designs.size(); ++i) all.push_back(i);
  std::vector<double> start;
  for (const auto& p : c.free) start.push_back(p.integer ? std::round(p.start) : p.start);
  const fs::path out(c.out);
  const fs::path record = out / "calibration.json";
  CalibrateResult result;

  std::vector<double> fitted = start;
  json recorded;
  if (options.check) {
    const auto text = read_if_regular(record.string());
    if (!text)
      throw ConfigError(record.string() + ": missing (run td3sim calibrate " + c.path + ")");
    try {
      recorded = json::parse(*text);
      for (size_t i = 0; i < c.free.size(); ++i) {
        fitted[i] = recorded.at("fitted").at(c.free[i].label()).at("value").get<double>();
      }
    } catch (const json::exception& e) {
      throw ConfigError(record.string() + ": does not match " + c.path + " (" + e.what() + ")");
    }
  } else {
    const size_t fits = 1 + (options.leave_one_out && c.designs.size() > 1 ? c.designs.size() : 0);
    std::fprintf(stderr,
                 "calibrate %s: %zu fit%s: all %zu designs%s; each ends when every step is below "
                 "%g, or after %lld evaluations\n",
                 c.name.c_str(), fits, fits == 1 ? "" : "s", c.designs.size(),
                 fits > 1 ? ", then one without each design (leave one out)" : "", c.tolerance,
                 static_cast<long long>(c.max_evaluations));
    fitted = cal.fit(start, all, 0.25, "fit 1 of " + std::to_string(fits) + ", all designs");
    if (fits > 1) {
      std::fprintf(stderr,
                   "calibrate %s: fit 1 of %zu done at %s; the %zu leave-one-out fits follow, "
                   "each from this fit's values\n",
                   c.name.c_str(), fits, clock_text(cal.elapsed()).c_str(), fits - 1);
    }
  }
  cal.estimate({fitted}, all);

  json j;
  j["calibration"] = c.shown;
  j["env"] = c.env;
  j["iterations"] = c.iterations;
  for (size_t i = 0; i < c.free.size(); ++i) {
    const auto& p = c.free[i];
    j["fitted"][p.label()] = {
        {"value", fitted[i]}, {"min", p.lo}, {"max", p.hi}, {"start", p.start}};
  }
  int cells = 0, independent = 0, within = 0;
  std::map<std::string, std::set<double>> seen;  // row -> resource values already counted
  for (size_t d = 0; d < c.designs.size(); ++d) {
    const json& r = cal.report(d, fitted);
    for (const std::string& row : kAllRows) {
      const double m = row_of(r, row), p = cal.paper(c.designs[d].name, row);
      const double error = m / p - 1.0;
      j["cells"][c.designs[d].name][row] = {{"model", m}, {"paper", p}, {"error", error}};
      ++cells;
      within += std::abs(error) <= 0.10;
      // fips_per_w is fips over power; a resource cell equal to another design's is a copy.
      if (row != "fips_per_w" && (!is_resource(row) || seen[row].insert(m).second)) ++independent;
    }
    j["cells"][c.designs[d].name]["dynamic_w"] = {{"model", row_of(r, "dynamic_w")}};
    j["cells"][c.designs[d].name]["clock_mhz"] = {{"model", row_of(r, "clock_mhz")}};
    j["cells"][c.designs[d].name]["clock"] = r["clock"]["describe"];
    j["cells"][c.designs[d].name]["fits"] = r["resources"]["fits"];
  }
  int readings = 0;
  for (const auto& a : c.alternatives) readings += a.reading;
  const std::vector<std::string> constant_rows = rows_a_constant_passes(j["cells"], c.designs);
  int beyond_constant = 0;
  for (const auto& d : c.designs) {
    for (const std::string& row : kAllRows) {
      const bool passed_by_constant =
          std::find(constant_rows.begin(), constant_rows.end(), row) != constant_rows.end();
      beyond_constant +=
          !passed_by_constant && std::abs(j["cells"][d.name][row]["error"].get<double>()) <= 0.10;
    }
  }
  j["summary"] = {{"cells", cells},
                  {"within_10_percent", within},
                  {"independent_cells", independent},
                  {"free_parameters", c.free.size()},
                  // Each reading with an alternative is one discrete value of the model's freedom.
                  {"freedom",
                   {{"continuous", c.free.size()},
                    {"discrete_readings", readings},
                    {"total", c.free.size() + readings}}},
                  {"rows_a_constant_passes", constant_rows},
                  {"within_10_percent_beyond_those_rows", beyond_constant}};
  j["pairwise_directions"] = pairwise_directions(j["cells"], c.designs);
  for (const auto& o : c.orders) {
    j[o.hard ? "constraints" : "directions"][o.text] = cal.holds(o, fitted);
  }
  if (c.fits) {
    bool all_fit = true;
    for (size_t d = 0; d < c.designs.size(); ++d) {
      const json& r = cal.report(d, fitted);
      all_fit = all_fit && r["resources"]["fits"].get<bool>() && r["clock"]["builds"].get<bool>();
    }
    j["constraints"]["fits"] = all_fit;
  }

  if (options.check) {
    for (size_t d = 0; d < c.designs.size(); ++d) {
      const fs::path file = out / (c.designs[d].name + ".yaml");
      if (read_if_regular(file.string()).value_or("") != design_yaml(c, c.designs[d], fitted)) {
        result.problems.push_back(file.string() +
                                  ": is not what calibrate writes from calibration.json");
      }
      for (const auto& [row, cell] : j["cells"][c.designs[d].name].items()) {
        if (!cell.is_object()) continue;
        const json& cells = recorded.contains("cells") ? recorded["cells"] : json();
        const json* then_cell = cells.is_object() && cells.contains(c.designs[d].name) &&
                                        cells[c.designs[d].name].is_object() &&
                                        cells[c.designs[d].name].contains(row)
                                    ? &cells[c.designs[d].name][row]
                                    : nullptr;
        if (!then_cell || !then_cell->is_object() || !then_cell->contains("model") ||
            !(*then_cell)["model"].is_number()) {
          result.problems.push_back(c.designs[d].name + "." + row +
                                    ": calibration.json records no model value");
          continue;
        }
        const double now = cell["model"], then = (*then_cell)["model"];
        if (std::abs(now - then) > 1e-9 * std::max(1.0, std::abs(then))) {
          result.problems.push_back(c.designs[d].name + "." + row + ": the model gives " +
                                    std::to_string(now) + ", calibration.json records " +
                                    std::to_string(then));
        }
      }
    }
    return result;
  }

  // Leave one design out: fit on the others from the full fit (the left-out design's own
  // parameters back at their start values, as a new design's would be) and predict its cells.
  if (options.leave_one_out && c.designs.size() > 1) {
    std::vector<double> errors;
    double loo_seconds = 0;  // the leave-one-out fits so far, for the time left
    for (size_t d = 0; d < c.designs.size(); ++d) {
      std::vector<size_t> others;
      for (size_t o : all) {
        if (o != d) others.push_back(o);
      }
      std::vector<double> v = fitted;
      for (size_t i = 0; i < c.free.size(); ++i) {
        if (!c.free[i].designs.empty() && c.free[i].applies_to(c.designs[d].name)) {
          // A value of some designs only: back to its start unless another design fixes it.
          bool shared = false;
          for (size_t o : others) shared = shared || c.free[i].applies_to(c.designs[o].name);
          if (!shared) v[i] = start[i];
        }
      }
      const double before = cal.elapsed();
      v = cal.fit(v, others, 1.0 / 16,
                  "fit " + std::to_string(d + 2) + " of " + std::to_string(c.designs.size() + 1) +
                      ", without " + c.designs[d].name);
      loo_seconds += cal.elapsed() - before;
      const size_t left = c.designs.size() - d - 1;
      std::fprintf(stderr, "calibrate %s: fit %zu of %zu done at %s; about %s left\n",
                   c.name.c_str(), d + 2, c.designs.size() + 1, clock_text(cal.elapsed()).c_str(),
                   clock_text(loo_seconds / static_cast<double>(d + 1) * left).c_str());
      cal.estimate({v}, {d});
      const json& r = cal.report(d, v);
      for (const std::string& row : c.rows) {
        const double m = row_of(r, row), p = cal.paper(c.designs[d].name, row);
        j["leave_one_out"][c.designs[d].name][row] = {
            {"model", m}, {"paper", p}, {"error", m / p - 1.0}};
        errors.push_back(std::abs(m / p - 1.0));
      }
    }
    std::sort(errors.begin(), errors.end());
    const size_t n = errors.size();
    j["summary"]["leave_one_out_median_error"] =
        n % 2 ? errors[n / 2] : 0.5 * (errors[n / 2 - 1] + errors[n / 2]);
  }
  // Robustness: a cell within ±10% is robust when it stays inside with any one integer value a
  // step up or down, or any one continuous value 2% up or down (within its bounds).
  {
    std::vector<std::vector<double>> points;
    for (size_t i = 0; i < c.free.size(); ++i) {
      const auto& p = c.free[i];
      for (const double sign : {-1.0, 1.0}) {
        std::vector<double> v = fitted;
        const double step = p.integer ? 1.0 : 0.02 * (fitted[i] != 0 ? std::abs(fitted[i]) : p.hi);
        v[i] = std::clamp(fitted[i] + sign * step, p.lo, p.hi);
        if (v[i] != fitted[i]) points.push_back(v);
      }
    }
    cal.estimate(points, all);
    int robust = 0;
    json fragile = json::array();
    for (size_t d = 0; d < c.designs.size(); ++d) {
      for (const std::string& row : kAllRows) {
        if (std::abs(j["cells"][c.designs[d].name][row]["error"].get<double>()) > 0.10) continue;
        bool inside = true;
        for (const auto& v : points) {
          const double m = row_of(cal.report(d, v), row), paper = cal.paper(c.designs[d].name, row);
          inside = inside && std::abs(m / paper - 1.0) <= 0.10;
        }
        robust += inside;
        if (!inside) fragile.push_back(c.designs[d].name + "." + row);
      }
    }
    j["summary"]["robust_within_10_percent"] = robust;
    j["summary"]["fragile_cells"] = fragile;
  }
  // Sensitivity: each reading's alternative at the fitted values, the change of every cell.
  for (const auto& alternative : c.alternatives) {
    const std::vector<json> r = cal.estimate_with(fitted, alternative.settings);
    for (size_t d = 0; d < c.designs.size(); ++d) {
      for (const std::string& row : kAllRows) {
        const double base = j["cells"][c.designs[d].name][row]["model"];
        j["sensitivity"][alternative.name][c.designs[d].name][row] = row_of(r[d], row) / base - 1;
      }
      j["sensitivity"][alternative.name][c.designs[d].name]["fits"] = r[d]["resources"]["fits"];
    }
  }
  j["summary"]["estimates"] = cal.estimates();

  // The tables.
  std::string md = "# Calibration `" + c.name + "`: the fit\n\nWritten by `td3sim calibrate " +
                   c.shown + "`. Each cell: model / paper (error).\n\n## Fitted values\n\n";
  md += "| parameter | value | bounds | start |\n|---|---|---|---|\n";
  for (size_t i = 0; i < c.free.size(); ++i) {
    const auto& p = c.free[i];
    md += "| `" + p.label() + "` | " + format_value(fitted[i], p.integer) + " | [" +
          format_value(p.lo, p.integer) + ", " + format_value(p.hi, p.integer) + "]" +
          (p.log ? " log" : "") + " | " + format_value(p.start, p.integer) + " |\n";
  }
  md += "\n## Cells\n\n| row |";
  for (const auto& d : c.designs) md += " " + d.name + " |";
  md += "\n|---|";
  for (size_t i = 0; i < c.designs.size(); ++i) md += "---|";
  md += "\n";
  for (const std::string row :
       {"fips", "power_w", "fips_per_w", "ff", "lut", "bram36", "dsp", "dynamic_w", "clock_mhz"}) {
    md += "| " + row +
          (std::find(c.rows.begin(), c.rows.end(), row) != c.rows.end() ? " (fitted)" : "") + " |";
    for (const auto& d : c.designs) {
      const json& cell = j["cells"][d.name][row];
      md += " " + cell_text(cell["model"], row);
      if (cell.contains("paper")) {
        const double e = cell["error"];
        md += " / " + cell_text(cell["paper"], row) + " (" + percent(cell["model"], cell["paper"]) +
              ")" + (std::abs(e) > 0.10 ? " ✗" : "");
      }
      md += " |";
    }
    md += "\n";
  }
  md += "| fits |";
  for (const auto& d : c.designs) md += j["cells"][d.name]["fits"].get<bool>() ? " yes |" : " no |";
  char line[256];
  std::snprintf(
      line, sizeof line,
      "\n\n**%d of %d cells within ±10%%**, from %zu free parameters; %d of the cells are "
      "independent (FIPS/W is FIPS over power; a resource cell equal to another "
      "design's is a copy).\n",
      within, cells, c.free.size(), independent);
  md += line;
  {
    const json& sum = j["summary"];
    std::string rows;
    for (const auto& r : sum["rows_a_constant_passes"])
      rows += (rows.empty() ? "" : ", ") + r.get<std::string>();
    md += "\n**Freedom counted:** " + std::to_string(sum["freedom"]["continuous"].get<int>()) +
          " continuous values and " +
          std::to_string(sum["freedom"]["discrete_readings"].get<int>()) +
          " discrete readings (each alternative below is one), " +
          std::to_string(sum["freedom"]["total"].get<int>()) + " in all.\n";
    if (!rows.empty()) {
      md += "\n**Rows one constant would pass:** " + rows +
            " (one value for every design puts all its cells within ±10%); " +
            std::to_string(sum["within_10_percent_beyond_those_rows"].get<int>()) +
            " cells within ±10% beyond them.\n";
    }
    if (sum.contains("robust_within_10_percent")) {
      std::string fragile;
      for (const auto& f : sum["fragile_cells"])
        fragile += (fragile.empty() ? "" : ", ") + f.get<std::string>();
      md += "\n**Robust:** " + std::to_string(sum["robust_within_10_percent"].get<int>()) +
            " of the " + std::to_string(within) +
            " cells within ±10% stay inside with any one integer value a step up or down, or any "
            "one continuous value 2% up or down" +
            (fragile.empty() ? "." : "; the others: " + fragile + ".") + "\n";
    }
    const json& dirs = j["pairwise_directions"];
    md +=
        "\n## Pairwise directions\n\nFor every row and every pair of designs, whether the model "
        "orders the pair as the paper does (the sign of the difference; a tie is a direction): **" +
        std::to_string(dirs["agree"].get<int>()) + " of " +
        std::to_string(dirs["total"].get<int>()) + "** agree. The others:\n\n";
    for (const auto& d : dirs["differ"]) md += "- " + d.get<std::string>() + "\n";
  }
  for (const char* kind : {"constraints", "directions"}) {
    if (!j.contains(kind)) continue;
    md += std::string("\n## ") +
          (kind == std::string("constraints") ? "Constraints (held by the fit)"
                                              : "Directions (reported, not enforced)") +
          "\n\n";
    for (const auto& [text, held] : j[kind].items()) {
      md += "- `" + text + "`: " + (held.get<bool>() ? "holds" : "**violated**") + "\n";
    }
  }
  if (j.contains("leave_one_out")) {
    md +=
        "\n## Leave one design out\n\nEach column: fitted on the other designs, its cells "
        "predicted. The values only the left-out design takes go back to their start values; "
        "the values it shares (with its twin, or with every design) are refit by the others "
        "from the full fit's values, so what it taught them reaches the refit only through "
        "that starting point.\n\n| row |";
    for (const auto& d : c.designs) md += " " + d.name + " |";
    md += "\n|---|";
    for (size_t i = 0; i < c.designs.size(); ++i) md += "---|";
    md += "\n";
    for (const std::string& row : c.rows) {
      md += "| " + row + " |";
      for (const auto& d : c.designs) {
        const json& cell = j["leave_one_out"][d.name][row];
        md += " " + cell_text(cell["model"], row) + " (" + percent(cell["model"], cell["paper"]) +
              ") |";
      }
      md += "\n";
    }
    std::snprintf(line, sizeof line, "\nMedian absolute error of the predictions: %.1f%%.\n",
                  100.0 * j["summary"]["leave_one_out_median_error"].get<double>());
    md += line;
  }

  if (j.contains("sensitivity")) {
    md +=
        "\n## Sensitivity to the readings\n\nEach row: one reading replaced by its alternative "
        "at the fitted values; the change of each cell, in %, for TD3-ori, TS1, BFP24, BFP12 "
        "and TD3lite in turn.\n\n| alternative | ";
    for (const std::string& row : kAllRows) md += row + " | ";
    md += "fits |\n|---|";
    for (size_t i = 0; i <= kAllRows.size(); ++i) md += "---|";
    md += "\n";
    for (const auto& alternative : c.alternatives) {
      const json& a = j["sensitivity"][alternative.name];
      md += "| " + alternative.name + (alternative.reading ? "" : " (what-if)") + " |";
      for (const std::string& row : kAllRows) {
        std::string cell;
        for (const auto& d : c.designs) {
          char buf[16];
          std::snprintf(buf, sizeof buf, "%+.0f", 100.0 * a[d.name][row].get<double>());
          cell += (cell.empty() ? "" : " / ") + std::string(buf);
        }
        md += " " + cell + " |";
      }
      std::string fits;
      for (const auto& d : c.designs) fits += a[d.name]["fits"].get<bool>() ? "y" : "n";
      md += " " + fits + " |\n";
    }
  }

  fs::create_directories(out);
  for (const auto& d : c.designs) {
    const std::string file = (out / (d.name + ".yaml")).string();
    write_file_atomic(file, design_yaml(c, d, fitted));
    result.written.push_back(file);
  }
  write_file_atomic(record.string(), j.dump(2) + "\n");
  result.written.push_back(record.string());
  const std::string md_file = (out / "calibration.md").string();
  write_file_atomic(md_file, md);
  result.written.push_back(md_file);
  return result;
}

}  // namespace td3sim
