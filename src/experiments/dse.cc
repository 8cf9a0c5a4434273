#include "experiments/dse.h"

#include <spdlog/spdlog.h>

#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "config/config.h"
#include "experiments/estimate_child.h"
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

std::string run_dse(const DseConfig& d, const std::string& binary) {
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
  std::vector<size_t> index(d.grid.size(), 0);
  size_t total = 1;
  for (const auto& [keys, values] : d.grid) total *= values.size();
  for (bool more = true; more;) {
    Point p;
    std::string cmd = "--cpu-iterations 0 --env " + shell_quote(d.env) + " --variant " +
                      shell_quote(d.variant) + " -n " + std::to_string(d.iterations);
    if (!d.hw.empty()) cmd += " --hw " + shell_quote(d.hw);
    for (const auto& [k, v] : d.set) cmd += " --set " + shell_quote(k + "=" + v);
    std::string label;
    for (size_t g = 0; g < d.grid.size(); ++g) {
      const std::string& v = d.grid[g].second[index[g]];
      p.values.push_back(v);
      label += (label.empty() ? "" : ", ") + d.grid[g].first + "=" + v;
      for (const std::string& k : grid_keys(d.grid[g].first)) {
        cmd += " --set " + shell_quote(k + "=" + v);
      }
    }
    spdlog::info("dse {}: point {} of {}: {}", d.name, points.size() + 1, total, label);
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
  return path;
}

}  // namespace td3sim
