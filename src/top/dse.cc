#include "top/dse.h"

#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "top/config.h"
#include "top/estimate_child.h"
#include "top/run_dir.h"

namespace td3sim {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

constexpr int64_t kMaxIterations = 1000000000;  // estimate -n
constexpr size_t kMaxPoints = 10000;

// "k1,k2": the keys one grid axis sets together (an empty key stays, for load_config to refuse).
std::vector<std::string> split_keys(const std::string& keys) {
  std::vector<std::string> out;
  for (size_t start = 0;;) {
    const size_t comma = keys.find(',', start);
    out.push_back(keys.substr(start, comma - start));
    if (comma == std::string::npos) return out;
    start = comma + 1;
  }
}

}  // namespace

DseConfig load_dse(const std::string& path) {
  const KeyFile f(path, "DSE file",
                  {"name", "env", "variant", "hw", "iterations", "set", "grid", "out"});
  DseConfig d;
  d.name = f.file_name("name", fs::path(path).stem().string());
  d.env = f.choice("env", env::env_names(), "hopper");
  d.variant = f.text("variant", "bfp12_ts1");
  d.hw = f.text("hw", "");
  d.out = f.file_name("out", "reports");
  d.iterations = f.integer("iterations", 1, kMaxIterations, 20);
  const std::vector<Override> set = f.settings("set");
  for (const Override& o : set) d.set.emplace_back(o.key_path, o.value);
  const std::vector<KeyFile::Axis> axes = f.lists("grid");
  size_t points = 1;
  for (const KeyFile::Axis& a : axes) {
    points *= a.values.size();
    if (points > kMaxPoints) {
      throw ConfigError(a.where + ": grid: more than " + std::to_string(kMaxPoints) +
                        " points (allowed: at most " + std::to_string(kMaxPoints) +
                        ", the product of the lists' lengths)");
    }
    d.grid.emplace_back(a.key, a.values);
  }

  // Every point's config, loaded as its `td3sim estimate` will load it.
  const std::string run_config = default_config_path();
  Includes includes;
  includes.env =
      find_named_config(run_config, "envs", d.env, f.where("env") + ": env: '" + d.env + "'");
  includes.td3 = find_named_config(run_config, "td3", d.variant,
                                   f.where("variant") + ": variant: '" + d.variant + "'");
  if (!d.hw.empty()) {
    includes.hw = find_named_config(run_config, "hw", d.hw, f.where("hw") + ": hw: '" + d.hw + "'");
  }
  std::vector<size_t> index(axes.size(), 0);
  for (bool more = true; more;) {
    std::vector<Override> overrides = set;
    for (size_t g = 0; g < axes.size(); ++g) {
      for (const std::string& k : split_keys(axes[g].key)) {
        overrides.push_back({k, axes[g].values[index[g]], axes[g].where});
      }
    }
    load_config(run_config, overrides, includes);
    more = false;
    for (size_t g = axes.size(); g-- > 0;) {
      if (++index[g] < axes[g].values.size()) {
        more = true;
        break;
      }
      index[g] = 0;
    }
  }
  return d;
}

std::string run_dse(const DseConfig& d, const std::string& binary) {
  struct Point {
    std::vector<std::string> values;
    double fips = 0, watts = 0, fips_per_w = 0, ff = 0, lut = 0, bram = 0, dsp = 0;
    bool fits = false, pareto = false;
  };
  std::vector<Point> points;
  std::vector<size_t> index(d.grid.size(), 0);
  for (bool more = true; more;) {
    Point p;
    std::string cmd = "--env " + shell_quote(d.env) + " --variant " + shell_quote(d.variant) +
                      " -n " + std::to_string(d.iterations);
    if (!d.hw.empty()) cmd += " --hw " + shell_quote(d.hw);
    for (const auto& [k, v] : d.set) cmd += " --set " + shell_quote(k + "=" + v);
    std::string label;
    for (size_t g = 0; g < d.grid.size(); ++g) {
      const std::string& v = d.grid[g].second[index[g]];
      p.values.push_back(v);
      label += (label.empty() ? "" : ", ") + d.grid[g].first + "=" + v;
      for (const std::string& k : split_keys(d.grid[g].first)) {
        cmd += " --set " + shell_quote(k + "=" + v);
      }
    }
    std::fprintf(stderr, "dse %s: point %zu: %s\n", d.name.c_str(), points.size() + 1,
                 label.c_str());
    const json r = estimate_in_child(binary, cmd, "dse " + d.name + ": point " + label);
    p.fips = r["fips"];
    p.watts = r["power"]["total_w"];
    p.fips_per_w = r["power"]["fips_per_w"];
    p.ff = r["resources"]["total"]["ff"];
    p.lut = r["resources"]["total"]["lut"];
    p.bram = r["resources"]["total"]["bram36"];
    p.dsp = r["resources"]["total"]["dsp"];
    p.fits = r["resources"]["fits"];
    points.push_back(p);
    // Next combination (the last key fastest).
    more = false;
    for (size_t g = d.grid.size(); g-- > 0;) {
      if (++index[g] < d.grid[g].second.size()) {
        more = true;
        break;
      }
      index[g] = 0;
    }
  }
  for (Point& p : points) {
    p.pareto = true;
    for (const Point& q : points) {
      if (q.fips >= p.fips && q.dsp <= p.dsp && (q.fips > p.fips || q.dsp < p.dsp))
        p.pareto = false;
    }
  }
  std::string csv;
  for (const auto& [k, v] : d.grid) csv += "\"" + k + "\",";
  csv += "fips,power_w,fips_per_w,ff,lut,bram36,dsp,fits,pareto_fips_dsp\n";
  for (const Point& p : points) {
    for (const std::string& v : p.values) csv += v + ",";
    char row[256];
    std::snprintf(row, sizeof row, "%.6g,%.6g,%.6g,%.0f,%.0f,%.0f,%.0f,%d,%d\n", p.fips, p.watts,
                  p.fips_per_w, p.ff, p.lut, p.bram, p.dsp, p.fits ? 1 : 0, p.pareto ? 1 : 0);
    csv += row;
  }
  fs::create_directories(d.out);
  const std::string path = (fs::path(d.out) / (d.name + ".csv")).string();
  write_file_atomic(path, csv);
  return path;
}

}  // namespace td3sim
