#include "top/dse.h"

#include <yaml-cpp/yaml.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "top/config.h"
#include "top/estimate_child.h"
#include "top/run_dir.h"

namespace td3sim {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

std::vector<std::string> split_keys(const std::string& keys) {
  std::vector<std::string> out;
  std::stringstream in(keys);
  for (std::string k; std::getline(in, k, ',');) out.push_back(k);
  return out;
}

}  // namespace

DseConfig load_dse(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw ConfigError(path + ": cannot open DSE file");
  } catch (const YAML::Exception& e) {
    throw ConfigError(path + ": malformed YAML: " + e.what());
  }
  auto text = [&](const char* key, const std::string& fallback) {
    const YAML::Node n = root[key];
    return n.IsDefined() && n.IsScalar() ? n.Scalar() : fallback;
  };
  for (const auto& entry : root) {
    const std::string k = entry.first.Scalar();
    if (k != "name" && k != "env" && k != "variant" && k != "hw" && k != "iterations" &&
        k != "set" && k != "grid" && k != "out") {
      throw ConfigError(path + ":" + std::to_string(entry.first.Mark().line + 1) + ": " + k +
                        ": unknown key (allowed: name, env, variant, hw, iterations, set, grid, "
                        "out)");
    }
  }
  DseConfig d;
  d.name = text("name", fs::path(path).stem().string());
  d.env = text("env", "hopper");
  d.variant = text("variant", "bfp12_ts1");
  d.hw = text("hw", "");
  d.out = text("out", "reports");
  const std::string iterations = text("iterations", "20");
  char* end = nullptr;
  d.iterations = std::strtoll(iterations.c_str(), &end, 10);
  if (*end != '\0' || d.iterations < 1) {
    throw ConfigError(path + ": iterations: '" + iterations + "' (allowed: an integer >= 1)");
  }
  if (const YAML::Node set = root["set"]; set.IsDefined() && set.IsMap()) {
    for (const auto& e : set) d.set.emplace_back(e.first.Scalar(), YAML::Dump(e.second));
  }
  const YAML::Node grid = root["grid"];
  if (!grid.IsDefined() || !grid.IsMap() || grid.size() == 0) {
    throw ConfigError(path + ": grid: expected a map of KEY: [values] (config keys to explore)");
  }
  for (const auto& e : grid) {
    if (!e.second.IsSequence() || e.second.size() == 0) {
      throw ConfigError(path + ":" + std::to_string(e.first.Mark().line + 1) + ": grid." +
                        e.first.Scalar() + ": expected a non-empty list of values");
    }
    std::vector<std::string> values;
    for (const auto& v : e.second) values.push_back(YAML::Dump(v));
    d.grid.emplace_back(e.first.Scalar(), values);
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
