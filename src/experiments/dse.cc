#include "experiments/dse.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>

#include "accelerator/engine.h"
#include "config/config.h"
#include "env_bridge/environment.h"
#include "io/run_dir.h"

namespace td3sim {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

// One CSV field: quoted (and its quotes doubled) when it holds a comma, a quote or a newline.
std::string csv_field(const std::string& v) {
  if (v.find_first_of(",\"\n\r") == std::string::npos) return v;
  std::string q = "\"";
  for (const char c : v) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

}  // namespace

std::string run_dse(const DseConfig& d) {
  // The folder for the results first: a DSE that cannot write them must not run its points.
  fs::create_directories(d.out);
  const std::string path = (fs::path(d.out) / (d.name + ".csv")).string();
  if (fs::exists(path) && !fs::is_regular_file(path)) {
    throw ConfigError("dse " + d.name + ": " + path +
                      " exists and is not a file (allowed: a "
                      "file the results can replace)");
  }
  struct Point {
    std::vector<std::string> values;
    double fips = 0, watts = 0, fips_per_w = 0, ff = 0, lut = 0, bram = 0, dsp = 0;
    bool fits = false, pareto = false;
  };
  std::vector<Point> points;
  // Each point's config, composed as `td3sim estimate --env --variant --hw --set` composes it.
  const std::string run_config = default_config_path();
  Includes includes;
  includes.env = find_named_config(run_config, "envs", d.env, "dse " + d.name + ": env");
  includes.td3 = find_named_config(run_config, "td3", d.variant, "dse " + d.name + ": variant");
  if (!d.hw.empty()) {
    includes.hw = find_named_config(run_config, "hw", d.hw, "dse " + d.name + ": hw");
  }
  std::set<std::string> environments;  // the environment models already loaded
  std::vector<size_t> index(d.grid.size(), 0);
  size_t total = 1;
  for (const auto& [keys, values] : d.grid) total *= values.size();
  const auto start = std::chrono::steady_clock::now();
  for (bool more = true; more;) {
    Point p;
    std::vector<Override> overrides;
    for (const auto& [k, v] : d.set) overrides.push_back({k, v, "dse " + d.name + ": set: " + k});
    std::string label;
    for (size_t g = 0; g < d.grid.size(); ++g) {
      const std::string& v = d.grid[g].second[index[g]];
      p.values.push_back(v);
      label += (label.empty() ? "" : ", ") + d.grid[g].first + "=" + v;
      for (const std::string& k : grid_keys(d.grid[g].first)) {
        overrides.push_back({k, v, "dse " + d.name + ": grid: " + k});
      }
    }
    spdlog::debug("dse {}: point {} of {}: {}", d.name, points.size() + 1, total, label);
    json r;
    try {
      const Config c = load_config(run_config, overrides, includes);
      // A bad environment model fails here as in `estimate` (the timing needs only its
      // dimensions), each model once.
      if (environments.insert(c.env.name + "\n" + c.env.model).second) {
        env::Environment::make(c.env);
      }
      r = timing_estimate(c, c.td3.batch_size, d.iterations);
    } catch (const std::exception& e) {
      throw ConfigError("dse " + d.name + ": point " + label + ": " + e.what());
    }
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
  for (const auto& [k, v] : d.grid) csv += csv_field(k) + ",";
  csv += "fips,power_w,fips_per_w,ff,lut,bram36,dsp,fits,pareto_fips_dsp\n";
  for (const Point& p : points) {
    for (const std::string& v : p.values) csv += csv_field(v) + ",";
    char row[256];
    std::snprintf(row, sizeof row, "%.6g,%.6g,%.6g,%.0f,%.0f,%.0f,%.0f,%d,%d\n", p.fips, p.watts,
                  p.fips_per_w, p.ff, p.lut, p.bram, p.dsp, p.fits ? 1 : 0, p.pareto ? 1 : 0);
    csv += row;
  }
  write_file_atomic(path, csv);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  spdlog::info("dse {}: {} points in {:.2f} s ({:.0f} per second)", d.name, points.size(), seconds,
               static_cast<double>(points.size()) / std::max(seconds, 1e-9));
  return path;
}

}  // namespace td3sim
