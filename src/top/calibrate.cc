#include "top/calibrate.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <atomic>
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

#include "top/estimate_child.h"
#include "top/files.h"
#include "top/yaml_file.h"

namespace td3sim {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

const std::vector<std::string> kTable3Rows = {"fips", "power_w", "fips_per_w"};
const std::vector<std::string> kTable4Rows = {"ff", "lut", "bram36", "dsp"};
const std::vector<std::string> kResourceRows = {"ff", "lut", "bram36", "dsp"};
const std::vector<std::string> kAllRows = {"fips", "power_w", "fips_per_w", "ff",
                                           "lut",  "bram36",  "dsp"};

bool is_resource(const std::string& row) {
  return std::find(kResourceRows.begin(), kResourceRows.end(), row) != kResourceRows.end();
}

// The value of one table row in an estimate's report; dynamic_w for the constraints.
double row_of(const json& r, const std::string& row) {
  if (row == "fips") return r["fips"];
  if (row == "power_w") return r["power"]["total_w"];
  if (row == "fips_per_w") return r["power"]["fips_per_w"];
  if (row == "dynamic_w") return r["power"]["dynamic_w"];
  return r["resources"]["total"][row];
}

std::string format_value(double v, bool integer) {
  char buf[64];
  if (integer) {
    std::snprintf(buf, sizeof buf, "%.0f", std::round(v));
  } else {
    std::snprintf(buf, sizeof buf, "%.6g", v);
  }
  return buf;
}

// [lo, hi, start] written as numbers; integer when all three are written without '.', 'e'.
CalibrationConfig::Free parse_free(const KeyFile::Axis& a,
                                   const std::vector<std::string>& designs) {
  const std::string allowed =
      " (allowed: [min, max, start], numbers with min <= start <= max; min > 0 searches on a log "
      "scale, and three integers an integer parameter)";
  CalibrationConfig::Free f;
  const size_t hw = a.key.rfind("hw.", 0) == 0 ? 0 : a.key.find(".hw.");
  const std::string bad = a.where + ": free." + a.key +
                          ": not a hardware key (allowed: hw.KEY, or D1+D2.hw.KEY for a value of "
                          "those designs alone, each one of the file's designs)";
  if (hw == std::string::npos) throw ConfigError(bad);
  f.key = a.key.substr(hw == 0 ? 0 : hw + 1);
  if (hw > 0) {
    std::stringstream s(a.key.substr(0, hw));
    for (std::string d; std::getline(s, d, '+');) {
      if (std::find(designs.begin(), designs.end(), d) == designs.end()) throw ConfigError(bad);
      f.designs.push_back(d);
    }
  }
  if (a.values.size() != 3) {
    throw ConfigError(a.where + ": free." + a.key + ": " + std::to_string(a.values.size()) +
                      " values" + allowed);
  }
  double v[3];
  bool integer = true;
  for (int i = 0; i < 3; ++i) {
    const std::string& s = a.values[i];
    size_t used = 0;
    try {
      v[i] = std::stod(s, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != s.size() || !std::isfinite(v[i])) {
      throw ConfigError(a.where + ": free." + a.key + ": '" + s + "' is not a number" + allowed);
    }
    integer = integer && s.find_first_of(".eE") == std::string::npos;
  }
  if (!(v[0] <= v[2] && v[2] <= v[1]) || v[0] == v[1]) {
    throw ConfigError(a.where + ": free." + a.key + ": [" + a.values[0] + ", " + a.values[1] +
                      ", " + a.values[2] + "]" + allowed);
  }
  f.lo = v[0];
  f.hi = v[1];
  f.start = v[2];
  f.integer = integer;
  f.log = v[0] > 0;
  return f;
}

CalibrationConfig::Order parse_order(const std::string& text, const std::string& where,
                                     const std::vector<std::string>& designs) {
  const std::string allowed =
      " (allowed: fits, or 'DESIGN.ROW < DESIGN.ROW' with < or <=, ROW one of fips, power_w, "
      "fips_per_w, dynamic_w, ff, lut, bram36, dsp)";
  CalibrationConfig::Order o;
  o.text = text;
  std::istringstream in(text);
  std::string left, op, right, rest;
  in >> left >> op >> right >> rest;
  if (left.empty() || right.empty() || !rest.empty() || (op != "<" && op != "<=")) {
    throw ConfigError(where + ": constraints: '" + text + "'" + allowed);
  }
  o.strict = op == "<";
  const std::vector<std::string> rows = {"fips", "power_w", "fips_per_w", "dynamic_w",
                                         "ff",   "lut",     "bram36",     "dsp"};
  auto split = [&](const std::string& s, std::string& design, std::string& row) {
    const size_t dot = s.find('.');
    design = s.substr(0, dot);
    row = dot == std::string::npos ? "" : s.substr(dot + 1);
    if (std::find(designs.begin(), designs.end(), design) == designs.end() ||
        std::find(rows.begin(), rows.end(), row) == rows.end()) {
      throw ConfigError(where + ": constraints: '" + text + "': '" + s +
                        "' is not DESIGN.ROW with one of the file's designs" + allowed);
    }
  };
  split(left, o.left_design, o.left_row);
  split(right, o.right_design, o.right_row);
  return o;
}

}  // namespace

bool CalibrationConfig::Free::applies_to(const std::string& design) const {
  return designs.empty() || std::find(designs.begin(), designs.end(), design) != designs.end();
}

std::string CalibrationConfig::Free::label() const {
  std::string l;
  for (const std::string& d : designs) l += (l.empty() ? "" : "+") + d;
  return l.empty() ? key : l + "." + key;
}

CalibrationConfig load_calibration(const std::string& path, const CalibrationOverrides& overrides) {
  const KeyFile f(
      path, "calibration file",
      {"name", "env", "iterations", "base", "paper", "out", "rows", "designs", "set", "free",
       "constraints", "directions", "alternatives", "max_evaluations", "tolerance"});
  CalibrationConfig c;
  c.path = path;
  {  // the same name in the written files wherever calibrate runs from
    const fs::path root = fs::weakly_canonical(fs::path(default_config_dir()) / "..");
    const fs::path full = fs::weakly_canonical(path);
    const fs::path rel = full.lexically_relative(root);
    c.shown = !rel.empty() && *rel.begin() != ".." ? rel.generic_string() : full.generic_string();
  }
  const fs::path folder = fs::path(path).parent_path();
  c.name = f.name(fs::path(path).stem().string());
  c.env = f.choice("env", env::env_names(), "hopper");
  if (!overrides.env.empty()) c.env = overrides.env;  // checked with the configs below
  c.iterations = f.integer("iterations", 1, 1000, 8);
  c.max_evaluations = f.integer("max_evaluations", 1, 1000000, 2000);
  if (f.has("tolerance")) {
    const std::string t = f.text("tolerance", "");
    size_t used = 0;
    try {
      c.tolerance = std::stod(t, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != t.size() || !(c.tolerance > 0 && c.tolerance <= 0.25)) {
      throw ConfigError(f.where("tolerance") + ": tolerance: '" + t +
                        "' (allowed: a number in (0, 0.25], the smallest step as a share of a "
                        "bound's width)");
    }
  }
  c.base = f.text("base", "u50/base");
  c.paper = (folder / f.text("paper", "../paper/tables.yaml")).lexically_normal().string();
  c.out = (folder / f.text("out", "../hw/u50")).lexically_normal().string();
  if (!overrides.out.empty()) c.out = fs::path(overrides.out).lexically_normal().string();
  c.rows = f.names("rows", {"fips", "power_w", "fips_per_w", "ff", "lut", "bram36", "dsp"});

  const YAML::Node paper = read_yaml_file(c.paper, "paper tables (" + f.where("paper") + ")");
  std::vector<std::string> columns;
  for (const auto& d : paper["table4"]["variants"]) columns.push_back(d.first.Scalar());

  // designs: NAME: {variant: V, set: {hw.KEY: VALUE}}, flattened by the reader.
  std::map<std::string, CalibrationConfig::Design*> by_name;
  for (const Override& o : f.settings("designs")) {
    const size_t dot = o.key_path.find('.');
    const std::string name = o.key_path.substr(0, dot);
    const std::string rest = dot == std::string::npos ? "" : o.key_path.substr(dot + 1);
    if (std::find(columns.begin(), columns.end(), name) == columns.end()) {
      throw ConfigError(o.source + ": designs." + name + ": not a column of " + c.paper +
                        "'s Table IV (allowed: " +
                        [&] {
                          std::string s;
                          for (const std::string& col : columns) s += (s.empty() ? "" : ", ") + col;
                          return s;
                        }() +
                        ")");
    }
    if (!by_name.count(name)) {
      c.designs.push_back({name, "", {}});
      by_name.clear();
      for (auto& d : c.designs) by_name[d.name] = &d;
    }
    CalibrationConfig::Design& d = *by_name[name];
    if (rest == "variant") {
      d.variant = o.value;
    } else if (rest.rfind("set.hw.", 0) == 0) {
      d.readings.push_back({rest.substr(4), o.value, o.source});
    } else {
      throw ConfigError(o.source + ": designs." + o.key_path +
                        ": unknown (allowed: designs.NAME.variant, designs.NAME.set.hw.KEY)");
    }
  }
  if (c.designs.empty()) {
    throw ConfigError(f.where("designs") +
                      ": designs: missing or empty (allowed: NAME: {variant: "
                      "V, set: {hw.KEY: VALUE}}, NAME a column of Table IV)");
  }
  std::vector<std::string> names;
  for (const auto& d : c.designs) {
    if (d.variant.empty()) {
      throw ConfigError(f.where("designs") + ": designs." + d.name + ".variant: missing");
    }
    names.push_back(d.name);
  }
  for (const Override& o : f.settings("set")) {
    if (o.key_path.rfind("hw.", 0) != 0) {
      throw ConfigError(o.source + ": set." + o.key_path +
                        ": not a hardware key (allowed: hw.KEY: VALUE)");
    }
    c.readings.push_back(o);
  }
  if (f.has("free")) {
    for (const KeyFile::Axis& a : f.lists("free")) c.free.push_back(parse_free(a, names));
  }
  if (f.has("constraints")) {
    for (const std::string& t : f.names("constraints", {})) {
      if (t == "fits") {
        c.fits = true;
      } else {
        c.orders.push_back(parse_order(t, f.where("constraints"), names));
      }
    }
  }
  if (f.has("directions")) {
    for (const std::string& t : f.names("directions", {})) {
      c.orders.push_back(parse_order(t, f.where("directions"), names));
      c.orders.back().hard = false;
    }
  }

  // alternatives: NAME: {hw.KEY: VALUE, ...}, flattened by the reader to NAME.hw.KEY.
  for (const Override& o : f.settings("alternatives")) {
    const size_t hw = o.key_path.find(".hw.");
    if (hw == std::string::npos || hw == 0) {
      throw ConfigError(o.source + ": alternatives." + o.key_path +
                        ": expected NAME: {hw.KEY: VALUE, ...} (NAME without dots)");
    }
    const std::string name = o.key_path.substr(0, hw);
    if (c.alternatives.empty() || c.alternatives.back().name != name) {
      c.alternatives.push_back({name, {}});
    }
    c.alternatives.back().settings.push_back({o.key_path.substr(hw + 1), o.value, o.source});
  }

  // Every design's config, loaded as its estimate will load it, at the free parameters' bounds.
  const std::string run_config = default_config_path();
  Includes includes;
  includes.env = overrides.env.empty()
                     ? find_named_config(run_config, "envs", c.env, f.where("env") + ": env")
                     : find_env_config(run_config, c.env, "--env");
  includes.hw = find_named_config(run_config, "hw", c.base, f.where("base") + ": base");
  for (const CalibrationConfig::Design& d : c.designs) {
    includes.td3 = find_named_config(run_config, "td3", d.variant,
                                     f.where("designs") + ": designs." + d.name + ".variant");
    for (const bool high : {false, true}) {
      std::vector<Override> o = c.readings;
      o.insert(o.end(), d.readings.begin(), d.readings.end());
      for (const auto& p : c.free) {
        if (p.applies_to(d.name)) {
          o.push_back({p.key, format_value(high ? p.hi : p.lo, p.integer),
                       f.where("free") + ": free." + p.label()});
        }
      }
      load_config(run_config, o, includes);
    }
    for (const auto& alternative : c.alternatives) {
      std::vector<Override> o = c.readings;
      o.insert(o.end(), d.readings.begin(), d.readings.end());
      o.insert(o.end(), alternative.settings.begin(), alternative.settings.end());
      load_config(run_config, o, includes);
    }
  }
  return c;
}

namespace {

// The fit's state and its memory of estimates.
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
      std::fprintf(stderr, "calibrate %s: %s: pass %d, cost %.6g, %lld evaluations\n",
                   c_.name.c_str(), label.c_str(), pass, best, static_cast<long long>(evaluations));
      if (!searching) break;
    }
    return values;
  }

  size_t estimates() const { return estimates_; }

 private:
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
    fitted = cal.fit(start, all, 0.25, "all designs");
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
    j["cells"][c.designs[d].name]["fits"] = r["resources"]["fits"];
  }
  j["summary"] = {{"cells", cells},
                  {"within_10_percent", within},
                  {"independent_cells", independent},
                  {"free_parameters", c.free.size()}};
  for (const auto& o : c.orders) {
    j[o.hard ? "constraints" : "directions"][o.text] = cal.holds(o, fitted);
  }
  if (c.fits) {
    bool all_fit = true;
    for (size_t d = 0; d < c.designs.size(); ++d) {
      all_fit = all_fit && cal.report(d, fitted)["resources"]["fits"].get<bool>();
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
      v = cal.fit(v, others, 1.0 / 16, "without " + c.designs[d].name);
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
       {"fips", "power_w", "fips_per_w", "ff", "lut", "bram36", "dsp", "dynamic_w"}) {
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
        "\n## Leave one design out\n\nEach column: fitted on the other designs (its own "
        "parameters at their start values), its cells predicted.\n\n| row |";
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
      md += "| " + alternative.name + " |";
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
