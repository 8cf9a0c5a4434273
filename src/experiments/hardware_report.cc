#include "experiments/report.h"
#include "experiments/report_util.h"

#include <yaml-cpp/yaml.h>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "config/config.h"
#include "config/yaml_file.h"
#include "env_bridge/environment.h"
#include "experiments/estimate_child.h"
#include "experiments/statistics.h"
#include "io/files.h"
#include "io/run_dir.h"
namespace td3sim {

namespace fs = std::filesystem;
using namespace report_detail;

namespace {

nlohmann::json estimate_design(const std::string& binary, const std::string& design,
                               const std::string& variant, int iterations, int cpu_iterations) {
  spdlog::info("report: estimating {} ({})", design, variant);
  // TD3-ori's estimate also measures this machine's CPU baseline when asked (the table's "this
  // CPU"); the model's numbers need only the timing-only mode, which gives them exactly.
  const std::string mode = design == "td3_ori" && cpu_iterations > 0
                               ? " --cpu-iterations " + std::to_string(cpu_iterations)
                               : " --timing-only";
  return estimate_in_child(binary,
                           "--env hopper -n " + std::to_string(iterations) + " --hw " +
                               shell_quote("u50/" + design) + " --variant " + shell_quote(variant) +
                               mode,
                           "report: estimate of u50/" + design);
}

double row_value(const nlohmann::json& r, const std::string& row) {
  if (row == "fips") return r["fips"];
  if (row == "power_w") return r["power"]["total_w"];
  if (row == "fips_per_w") return r["power"]["fips_per_w"];
  return r["resources"]["total"][row];
}

// Tables III and IV as the report reads them, checked before any design is estimated: each a
// map with a title, its columns, each design's variant, and rows the model gives (fips,
// power_w, fips_per_w or a resource), each a map of numbers.
void check_hardware_tables(const YAML::Node& paper, const std::string& file) {
  const std::set<std::string> rows = {"fips", "power_w", "fips_per_w", "ff",
                                      "lut",  "bram36",  "dsp",        "uram"};
  for (const char* name : {"table3", "table4"}) {
    const YAML::Node t = paper[name];
    const auto where = [&](const YAML::Node& n) {
      return file + (n.Mark().is_null() ? "" : ":" + std::to_string(n.Mark().line + 1)) + ": " +
             name;
    };
    if (!t.IsMap() || !t["title"].IsScalar() || !t["columns"].IsSequence() ||
        !t["variants"].IsMap() || !t["paper"].IsMap()) {
      throw ConfigError(where(t) +
                        ": expected a map of title, columns (a list), variants and "
                        "paper (maps)");
    }
    for (const auto& c : t["columns"]) {
      if (!c.IsScalar()) throw ConfigError(where(c) + ": columns: expected design names");
    }
    for (const auto& v : t["variants"]) {
      if (!v.second.IsScalar()) {
        throw ConfigError(where(v.second) + ": variants: expected a variant name per design");
      }
    }
    for (const auto& row : t["paper"]) {
      const std::string r = row.first.Scalar();
      if (!rows.count(r) || !row.second.IsMap()) {
        throw ConfigError(where(row.first) + ": paper: row '" + printable(r, 40) +
                          "' (allowed: a map of numbers for fips, power_w, fips_per_w, ff, lut, "
                          "bram36, dsp or uram)");
      }
      for (const auto& cell : row.second) {
        double v = 0;
        if (!cell.second.IsScalar() || !YAML::convert<double>::decode(cell.second, v)) {
          throw ConfigError(where(cell.second) + ": paper: " + r + ": expected a number, got " +
                            printable(YAML::Dump(cell.second), 40));
        }
      }
    }
  }
}

const char* row_format(const std::string& row) {
  return row == "fips" || row == "bram36" || row == "dsp" || row == "ff" || row == "lut" ? "%.0f"
                                                                                         : "%.2f";
}

}  // namespace

TorchPeer measure_torch_peer(const std::string& script, int iterations) {
  std::ifstream cpuinfo("/proc/cpuinfo");
  const std::string flags((std::istreambuf_iterator<char>(cpuinfo)), {});
  const bool avx512 = flags.find(" avx512f") != std::string::npos;
  const std::string env = std::string("env OMP_WAIT_POLICY=passive ") +
                          (avx512 ? "OPENBLAS_CORETYPE=SkylakeX " : "") + "/usr/bin/python3 " +
                          shell_quote(script) + " --obs 11 --act 3 --warmup 20 --iterations " +
                          std::to_string(iterations);
  TorchPeer best;
  for (int threads : {1, 2}) {
    const std::string out = run_child(env + " --threads " + std::to_string(threads),
                                      "report --torch: the PyTorch peer " + script);
    // "torch obs=11 act=3 threads=T iterations/s=R cpu_iterations/s=... blas=B core=C ..."
    const auto field = [&out](const std::string& key) {
      const size_t at = out.rfind(" " + key + "=");
      if (at == std::string::npos) return std::string();
      const size_t from = at + key.size() + 2;
      return out.substr(from, out.find_first_of(" \n", from) - from);
    };
    const std::string rate = field("iterations/s");
    if (rate.empty()) {
      throw ConfigError("report --torch: the PyTorch peer printed no iterations/s: " +
                        out.substr(0, out.find('\n')));
    }
    const double its = std::stod(rate);
    if (its > best.iterations_per_s) {
      best.iterations_per_s = its;
      best.how = "bench/torch_td3.py measured now: " + std::to_string(iterations) +
                 " iterations, the faster of 1 and 2 threads (" + std::to_string(threads) + "), " +
                 field("blas") + " " + field("core");
    }
  }
  return best;
}

namespace {

ReportResult hardware_report(const std::string& out_dir, const std::string& paper_file,
                             const std::string& binary, int iterations, int cpu_iterations,
                             const TorchPeer& torch) {
  const YAML::Node paper = read_yaml_file(paper_file, "paper tables");
  check_hardware_tables(paper, paper_file);
  fs::create_directories(out_dir);
  ReportResult out;
  std::map<std::string, nlohmann::json> runs;  // design -> estimate
  for (const char* name : {"table3", "table4"}) {
    const YAML::Node t = paper[name];
    if (!t || !t["variants"] || !t["paper"]) {
      throw ConfigError(paper_file + ": " + name + ": expected title, columns, variants, paper");
    }
    std::vector<std::string> designs;
    for (const auto& c : t["columns"]) {
      const std::string d = c.Scalar();
      if (!t["variants"][d]) continue;
      designs.push_back(d);
      if (!runs.count(d))
        runs[d] = estimate_design(binary, d, t["variants"][d].Scalar(), iterations, cpu_iterations);
    }
    const bool table3 = std::string(name) == "table3";
    std::string md = "# " + t["title"].as<std::string>() + "\n\n";
    md += "td3sim's model of the calibrated Alveo U50 designs (`configs/hw/u50/`, Hopper, " +
          std::to_string(iterations) +
          " full iterations each, power over those iterations) against the paper; each cell: model "
          "(paper, change). "
          "docs/calibration.md explains the fit.\n\n| |";
    std::string csv = "row,design,variant,model,paper,change_pct\n";
    if (table3) md += " CPU (paper) | GPU (paper) | this CPU, golden fp32 |";
    for (const std::string& d : designs) md += " " + d + " |";
    md += "\n|---|";
    if (table3) md += "---|---|---|";
    for (size_t i = 0; i < designs.size(); ++i) md += "---|";
    md += "\n";
    const bool cpu_timed = runs.count("td3_ori") && runs["td3_ori"].contains("this_cpu");
    const nlohmann::json cpu = cpu_timed ? runs["td3_ori"]["this_cpu"] : nlohmann::json::object();
    const double cpu_fips = cpu_timed ? cpu["fips"].get<double>() : NAN;
    for (const auto& row : t["paper"]) {
      const std::string r = row.first.Scalar();
      md += "| " + r + " |";
      if (table3) {
        md += " " + number(row.second["cpu"].as<double>(NAN), row_format(r)) + " | " +
              number(row.second["gpu"].as<double>(NAN), row_format(r)) + " | " +
              (r == "fips" ? number(cpu_fips, "%.0f") : std::string("–")) + " |";
        for (const char* platform : {"cpu", "gpu"}) {  // the paper's own, no model
          csv += r + "," + platform + ",,," + number(row.second[platform].as<double>(NAN), "%.6g") +
                 ",\n";
        }
      }
      for (const std::string& d : designs) {
        const double model = row_value(runs[d], r);
        const double p = row.second[d].as<double>(NAN);
        md += " " + number(model, row_format(r)) + " (" + number(p, row_format(r)) + ", " +
              number(100.0 * (model - p) / p, "%+.1f") + "%) |";
        csv += r + "," + d + "," + t["variants"][d].Scalar() + "," + number(model, "%.6g") + "," +
               number(p, "%.6g") + "," + number(100.0 * (model - p) / p, "%.2f") + "\n";
      }
      md += "\n";
    }
    if (table3) {
      if (cpu_timed) {
        md += "| speed-up over this CPU (golden fp32) | | | 1.00 |";
        for (const std::string& d : designs)
          md += " " + number(runs[d]["fips"].get<double>() / cpu_fips, "%.2f") + " |";
        md += "\n";
      }
      md += "| speed-up over the paper's CPU, GPU | | | |";
      const double pcpu = t["paper"]["fips"]["cpu"].as<double>(NAN);
      const double pgpu = t["paper"]["fips"]["gpu"].as<double>(NAN);
      for (const std::string& d : designs) {
        const double f = runs[d]["fips"].get<double>();
        md += " " + number(f / pcpu, "%.1f") + "×, " + number(f / pgpu, "%.1f") + "× |";
      }
      // The paper's own ratios (its text: TD3lite 21× its CPU, 8× its GPU).
      md += "\n| the paper's speed-up over its CPU, GPU | | | |";
      for (const std::string& d : designs) {
        const double f = t["paper"]["fips"][d].as<double>(NAN);
        md += " " + number(f / pcpu, "%.1f") + "×, " + number(f / pgpu, "%.1f") + "× |";
      }
      md += "\n| PEs; their peak FIPS, every PE busy every cycle (share reached) | | | |";
      for (const std::string& d : designs) {
        const nlohmann::json& a = runs[d]["array"];
        md += " " + number(a["pe_count"].get<double>(), "%.0f") + "; " +
              number(a["peak_fips"].get<double>(), "%.0f") + " (" +
              number(100.0 * a["share_of_peak"].get<double>(), "%.1f") + "%) |";
        for (const char* key : {"pe_count", "peak_fips", "share_of_peak"}) {
          csv += std::string(key) + "," + d + "," + t["variants"][d].Scalar() + "," +
                 number(a[key].get<double>(), "%.6g") + ",,\n";
        }
      }
      // Power split: the static power and each module's dynamic power (model only).
      md += "\n| power: static + dynamic W (the largest dynamic part) | | | |";
      for (const std::string& d : designs) {
        const nlohmann::json& p = runs[d]["power"];
        std::string largest;
        double most = -1;
        for (const auto& [unit, w] : p["units_w"].items()) {
          csv += "dynamic_w." + unit + "," + d + "," + t["variants"][d].Scalar() + "," +
                 number(w.get<double>(), "%.6g") + ",,\n";
          if (w.get<double>() > most) most = w.get<double>(), largest = unit;
        }
        for (const char* key : {"static_w", "dynamic_w"}) {
          csv += std::string(key) + "," + d + "," + t["variants"][d].Scalar() + "," +
                 number(p[key].get<double>(), "%.6g") + ",,\n";
        }
        md += " " + number(p["static_w"].get<double>(), "%.2f") + " + " +
              number(p["dynamic_w"].get<double>(), "%.2f") + " (" + largest + " " +
              number(most, "%.2f") + ") |";
      }
      // The clock each design runs at and what sets it (docs/accelerator.md, "Timing closure");
      // the paper states 160 MHz for TD3lite.
      md += "\n| clock, MHz (what sets it; f_max) | | | |";
      for (const std::string& d : designs) {
        const nlohmann::json& c = runs[d]["clock"];
        md += " " + number(runs[d]["clock_mhz"].get<double>(), "%.0f") + " (" +
              c["limit"].get<std::string>() + "; " + number(c["fmax_mhz"].get<double>(), "%.1f") +
              ") |";
        csv += "clock_mhz," + d + "," + t["variants"][d].Scalar() + "," +
               number(runs[d]["clock_mhz"].get<double>(), "%.6g") + ",,\n";
      }
      if (cpu_timed) {
        md += "\n\nThis CPU: " + number(cpu_fips, "%.1f") + " FIPS per CPU second (" +
              number(cpu["wall_fips"].get<double>(), "%.1f") +
              " per wall second) for td3sim's fp32 golden agent (TD3-ori) on one thread, MuJoCo "
              "steps included, over " +
              number(cpu["iterations"].get<double>(), "%.0f") +
              " timed full iterations without the SystemC model; measured " +
              cpu["measured_at"].get<std::string>() + " on " + cpu["cpu"].get<std::string>() +
              " at a load average of " + number(cpu["load_average"].get<double>(), "%.2f") +
              " (this_cpu.json).";
        const std::string cpu_path = (fs::path(out_dir) / "this_cpu.json").string();
        write_file_atomic(cpu_path, cpu.dump(1) + "\n");
        out.written.push_back(cpu_path);
      } else {
        md +=
            "\n\nThis CPU was not timed (`td3sim report --cpu-iterations 300` times td3sim's "
            "fp32 golden agent on it).";
      }
      if (torch.iterations_per_s > 0) {
        md += " The PyTorch peer (" + torch.how + ") did " +
              number(torch.iterations_per_s, "%.1f") +
              " training iterations/s on random replay data, without environment steps.";
        csv += "torch_training_iterations_per_s,this_cpu,td3_ori," +
               number(torch.iterations_per_s, "%.6g") + ",,\n";
      }
      if (cpu_timed) csv += "fips,this_cpu,td3_ori," + number(cpu_fips, "%.6g") + ",,\n";
      md += " The paper's CPU is a Ryzen 7 3800X with PyTorch, its GPU an RTX 2070 Super.\n";
    } else {
      md += "| fits the " + runs.begin()->second["resources"]["device"].get<std::string>() + " |";
      for (const std::string& d : designs) {
        md += std::string(" ") + (runs[d]["resources"]["fits"].get<bool>() ? "yes" : "no") + " |";
      }
      md += "\n| uram (not in the paper) |";
      for (const std::string& d : designs) {
        md += " " + number(runs[d]["resources"]["total"]["uram"].get<double>(), "%.0f") + " |";
        csv += "uram," + d + "," + t["variants"][d].Scalar() + "," +
               number(runs[d]["resources"]["total"]["uram"].get<double>(), "%.6g") + ",,\n";
      }
      md += "\n";
    }
    const std::string md_path = (fs::path(out_dir) / (std::string(name) + ".md")).string();
    const std::string csv_path = (fs::path(out_dir) / (std::string(name) + ".csv")).string();
    write_file_atomic(md_path, md);
    write_file_atomic(csv_path, csv);
    out.written.push_back(md_path);
    out.written.push_back(csv_path);
  }
  return out;
}

}  // namespace

ReportResult write_hardware_report(const std::string& out_dir, const std::string& paper_file,
                                   const std::string& binary, int iterations, int cpu_iterations,
                                   const TorchPeer& torch) {
  return reading_paper(paper_file, [&] {
    return hardware_report(out_dir, paper_file, binary, iterations, cpu_iterations, torch);
  });
}

}  // namespace td3sim
