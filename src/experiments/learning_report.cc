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

using namespace report_detail;

namespace fs = std::filesystem;

namespace {

struct Cell {
  struct Run {
    int64_t seed;  // k of the run's directory seed<k>
    double value;  // its learning performance
    double final;  // its final performance; NaN when its eval.csv has none
  };
  std::vector<Run> runs;
  // After finish(): the runs by seed, and their learning and (finite) final performances in that
  // order. The order is the directories' names, not the order a file system lists them in, so a
  // report's resamples, hence its intervals, are the same on every machine.
  std::vector<double> values, finals;
  int64_t steps = 0;
  void finish() {
    std::sort(runs.begin(), runs.end(), [](const Run& a, const Run& b) { return a.seed < b.seed; });
    values.clear();
    finals.clear();
    for (const Run& r : runs) {
      values.push_back(r.value);
      if (std::isfinite(r.final)) finals.push_back(r.final);
    }
  }
  double mean() const {
    double s = 0;
    for (double v : values) s += v;
    return values.empty() ? NAN : s / values.size();
  }
  double std_dev() const {  // sample standard deviation (n − 1); 0 for one seed
    if (values.size() < 2) return 0.0;
    const double m = mean();
    double s = 0;
    for (double v : values) s += (v - m) * (v - m);
    return std::sqrt(s / (values.size() - 1));
  }
};

// A robot's two arms with the seeds paired: the learning performances of the seeds both cells
// have, in seed order.
stats::Arms paired_arms(const Cell& variant, const Cell& base) {
  stats::Arms arms;
  auto b = base.runs.begin();
  for (const Cell::Run& v : variant.runs) {
    while (b != base.runs.end() && b->seed < v.seed) ++b;
    if (b != base.runs.end() && b->seed == v.seed) {
      arms.variant.push_back(v.value);
      arms.base.push_back(b->value);
    }
  }
  return arms;
}

// The final performance of a run: the mean return of its last kFinalEvaluations evaluations
// (eval.csv), beside the paper's max over evaluations; NaN without evaluations.
constexpr int kFinalEvaluations = 5;
double final_performance(const fs::path& run) {
  std::istringstream in(read_if_regular((run / "eval.csv").string()).value_or(""));
  std::string line;
  std::vector<double> returns;
  if (!std::getline(in, line)) return NAN;  // the header: step,mean_return,...
  while (std::getline(in, line)) {
    const size_t comma = line.find(',');
    if (comma == std::string::npos) continue;
    try {
      returns.push_back(std::stod(line.substr(comma + 1)));
    } catch (const std::exception&) {
      return NAN;  // a line cut short
    }
  }
  if (returns.empty()) return NAN;
  const size_t n = std::min<size_t>(returns.size(), kFinalEvaluations);
  return stats::mean(
      std::vector<double>(returns.end() - static_cast<std::ptrdiff_t>(n), returns.end()));
}

std::string interval(const stats::Interval& i, const char* format = "%.1f") {
  return i.known() ? "[" + number(i.low, format) + ", " + number(i.high, format) + "]" : "[–]";
}

std::string change(double v, double base) {
  if (!std::isfinite(v) || !std::isfinite(base) || base == 0) return "";
  return " (" + number(100.0 * (v - base) / std::abs(base), "%+.1f") + "%)";
}

// The statistics of one table: per cell the learning performance and the final performance with
// their 95% bootstrap intervals over seeds, the change against TD3-ori with its interval, the
// paper's change and the verdict; per variant the same for the average change over the robots
// that have both arms. Appends the same figures to `csv`.
template <class PaperValue>
std::string statistics_section(const std::string& table, const YAML::Node& t,
                               const std::map<std::string, std::map<std::string, Cell>>& results,
                               const std::vector<std::string>& columns,
                               const PaperValue& paper_value, std::string* csv) {
  std::string md =
      "## Statistics at this budget\n\n"
      "95% intervals by the percentile bootstrap over seeds (" +
      std::to_string(stats::kResamples) +
      " resamples, seeded per cell); final: the mean return of the last " +
      std::to_string(kFinalEvaluations) +
      " evaluations of each run; change: of the mean learning performance against TD3-ori on "
      "the same robot, with the two arms resampled independently. Verdict on the paper's "
      "change: *agrees* when the interval lies wholly on the paper's side of zero, "
      "*contradicts* when wholly on the other, *inconclusive* when it holds zero or an arm has "
      "fewer than " +
      std::to_string(stats::kMinSeeds) +
      " seeds (below that a percentile-bootstrap interval covers far less than 95%: about 60% "
      "at 2 seeds for normal values, 85% at 5; an arm with fewer shows its mean alone). "
      "\"paper in CI\": whether the paper's change lies in the interval. Paired: the same "
      "change over the seeds both arms have, each resample drawing a seed for both of its runs "
      "(a sweep's runs of one seed share their random start transitions, and their initial "
      "weights where the networks have the same shapes); a secondary analysis beside the "
      "unpaired one, which is the verdict.\n\n"
      "| env | variant | seeds | learning perf. [95% CI] | final perf. [95% CI] "
      "| change [95% CI] | paper | paper in CI | verdict | paired (seeds) [95% CI] "
      "| paired verdict |\n"
      "|---|---|---:|---|---|---|---:|---|---|---|---|\n";
  auto csv_number = [](double v) { return std::isfinite(v) ? number(v, "%.6g") : std::string(); };
  std::map<std::string, std::vector<stats::Arms>> arms, paired;  // per variant, over robots
  std::map<std::string, std::vector<double>> paper_changes;
  for (const std::string& env : env::env_names()) {
    if (!t["paper"][env].IsDefined()) continue;
    const auto found = results.find(env);
    if (found == results.end()) continue;
    const auto& cells = found->second;
    const auto base = cells.find("td3_ori");
    for (const std::string& v : columns) {
      const auto it = cells.find(v);
      if (it == cells.end()) continue;
      const Cell& c = it->second;
      const std::string key = table + "/" + env + "/" + v;
      const stats::Interval ci = stats::bootstrap_mean(c.values, stats::seed_of(key));
      const stats::Interval final_ci =
          stats::bootstrap_mean(c.finals, stats::seed_of(key + "/final"));
      std::string row = "| " + env + " | " + v + " | " + std::to_string(c.values.size()) + " | " +
                        number(c.mean()) + " " + interval(ci) + " | " +
                        number(stats::mean(c.finals)) + " " + interval(final_ci) + " |";
      std::string tail = ",,,,,";
      if (v != "td3_ori" && base != cells.end()) {
        const stats::Arms a{c.values, base->second.values};
        const double measured = stats::change_pct(c.mean(), base->second.mean());
        const stats::Interval change =
            stats::bootstrap_change({a}, stats::seed_of(key + "/change"));
        const double paper = stats::change_pct(paper_value(env, v), paper_value(env, "td3_ori"));
        const stats::Verdict verdict = stats::verdict(change, paper);
        row += " " + number(measured, "%+.1f") + "% " + interval(change, "%+.1f") + " | " +
               number(paper, "%+.1f") + "% | " +
               (change.known() ? (change.contains(paper) ? "yes" : "no") : "–") + " | " +
               stats::to_string(verdict) + " |";
        tail = "," + csv_number(measured) + "," + csv_number(change.low) + "," +
               csv_number(change.high) + "," + csv_number(paper) + "," +
               (change.known() ? (change.contains(paper) ? "yes" : "no") : "") + "," +
               stats::to_string(verdict);
        const stats::Arms pairs = paired_arms(c, base->second);
        const stats::Interval paired_change =
            stats::bootstrap_change_paired({pairs}, stats::seed_of(key + "/paired"));
        const double paired_measured =
            stats::change_pct(stats::mean(pairs.variant), stats::mean(pairs.base));
        const stats::Verdict paired_verdict = stats::verdict(paired_change, paper);
        row += " " + number(paired_measured, "%+.1f") + "% (" + std::to_string(pairs.base.size()) +
               ") " + interval(paired_change, "%+.1f") + " | " + stats::to_string(paired_verdict) +
               " |";
        tail += "," + std::to_string(pairs.base.size()) + "," + csv_number(paired_measured) + "," +
                csv_number(paired_change.low) + "," + csv_number(paired_change.high) + "," +
                stats::to_string(paired_verdict);
        if (std::isfinite(paper)) {
          arms[v].push_back(a);
          paired[v].push_back(pairs);
          paper_changes[v].push_back(paper);
        }
      } else {
        row += " | | | | | |";
        tail += ",,,,,";
      }
      md += row + "\n";
      *csv += table + "," + env + "," + v + "," + std::to_string(c.values.size()) + "," +
              csv_number(c.mean()) + "," + csv_number(ci.low) + "," + csv_number(ci.high) + "," +
              csv_number(stats::mean(c.finals)) + "," + csv_number(final_ci.low) + "," +
              csv_number(final_ci.high) + tail + "\n";
    }
  }
  md +=
      "\nPer variant, the change averaged over the robots that have both arms, beside the "
      "paper's average over the same robots:\n\n"
      "| variant | robots | change [95% CI] | paper | paper in CI | verdict "
      "| paired [95% CI] | paired verdict |\n"
      "|---|---:|---|---:|---|---|---|---|\n";
  for (const std::string& v : columns) {
    const auto a = arms.find(v);
    if (a == arms.end()) continue;
    const std::string key = table + "/average/" + v;
    std::vector<double> measured;
    for (const stats::Arms& arm : a->second) {
      measured.push_back(stats::change_pct(stats::mean(arm.variant), stats::mean(arm.base)));
    }
    const stats::Interval change = stats::bootstrap_change(a->second, stats::seed_of(key));
    const double paper = stats::mean(paper_changes[v]);
    const stats::Verdict verdict = stats::verdict(change, paper);
    const std::string in = change.known() ? (change.contains(paper) ? "yes" : "no") : "";
    const std::vector<stats::Arms>& pairs = paired[v];
    std::vector<double> paired_measured;
    size_t paired_seeds = 0;
    for (const stats::Arms& arm : pairs) {
      paired_measured.push_back(stats::change_pct(stats::mean(arm.variant), stats::mean(arm.base)));
      paired_seeds += arm.base.size();
    }
    const stats::Interval paired_change =
        stats::bootstrap_change_paired(pairs, stats::seed_of(key + "/paired"));
    const stats::Verdict paired_verdict = stats::verdict(paired_change, paper);
    md += "| " + v + " | " + std::to_string(a->second.size()) + " | " +
          number(stats::mean(measured), "%+.1f") + "% " + interval(change, "%+.1f") + " | " +
          number(paper, "%+.1f") + "% | " + (in.empty() ? "–" : in) + " | " +
          stats::to_string(verdict) + " | " + number(stats::mean(paired_measured), "%+.1f") + "% " +
          interval(paired_change, "%+.1f") + " | " + stats::to_string(paired_verdict) + " |\n";
    *csv += table + ",average," + v + "," + std::to_string(a->second.size()) + ",,,,,,," +
            csv_number(stats::mean(measured)) + "," + csv_number(change.low) + "," +
            csv_number(change.high) + "," + csv_number(paper) + "," + in + "," +
            stats::to_string(verdict) + "," + std::to_string(paired_seeds) + "," +
            csv_number(stats::mean(paired_measured)) + "," + csv_number(paired_change.low) + "," +
            csv_number(paired_change.high) + "," + stats::to_string(paired_verdict) + "\n";
  }
  return md;
}

}  // namespace

namespace {

ReportResult learning_report(const std::string& runs_dir, const std::string& out_dir,
                             const std::string& paper_file) {
  if (!fs::is_directory(runs_dir)) {
    throw ConfigError("report: '" + runs_dir + "' is not a directory of runs");
  }
  // results[env][variant]
  std::map<std::string, std::map<std::string, Cell>> results;
  ReportResult out;
  for (const auto& e : fs::recursive_directory_iterator(runs_dir)) {
    if (e.path().filename() != "summary.json") continue;
    const fs::path run = e.path().parent_path();
    const std::string seed = run.filename().string();
    const std::string variant = run.parent_path().filename().string();
    const std::string env = run.parent_path().parent_path().filename().string();
    // "seed<digits>", the digits an int64_t: any other folder is not a sweep's layout.
    int64_t seed_number = 0;
    if (seed.size() <= 4 || seed.rfind("seed", 0) != 0 ||
        !std::isdigit(static_cast<unsigned char>(seed[4]))) {
      continue;
    }
    const auto [end, ec] = std::from_chars(seed.data() + 4, seed.data() + seed.size(), seed_number);
    if (ec != std::errc() || end != seed.data() + seed.size()) continue;
    // A run whose summary cannot be read or is not a finished run's is left out, said once.
    const auto text = read_if_regular(e.path().string());
    const nlohmann::json s = text ? nlohmann::json::parse(*text, nullptr, false) : nlohmann::json();
    const auto field = [&](const char* key) {
      return s.is_object() && s.contains(key) ? s[key] : nlohmann::json();
    };
    if (!field("env").is_string() || !field("learning_performance").is_number() ||
        !field("steps").is_number_integer()) {
      spdlog::warn(
          "report: {} left out: not a finished run's summary (a run still writing, or "
          "a damaged file)",
          printable(e.path().string(), 200));
      continue;
    }
    if (field("env").get<std::string>() != env) continue;
    Cell& c = results[env][variant];
    c.runs.push_back(
        {seed_number, field("learning_performance").get<double>(), final_performance(run)});
    c.steps = std::max<int64_t>(c.steps, field("steps").get<int64_t>());
    ++out.runs;
  }
  for (auto& [env, cells] : results) {
    for (auto& [variant, c] : cells) c.finish();
  }

  const YAML::Node paper = read_yaml_file(paper_file, "paper tables");
  fs::create_directories(out_dir);
  for (const auto& table : paper) {
    const std::string name = table.first.Scalar();
    const YAML::Node t = table.second;
    if (t["variants"]) continue;  // a hardware table (III, IV): write_hardware_report's
    std::vector<std::string> columns;
    for (const auto& c : t["columns"]) columns.push_back(c.Scalar());
    auto paper_value = [&](const std::string& env, const std::string& variant) {
      const YAML::Node v = t["paper"][env][variant];
      return v.IsDefined() ? v.as<double>() : NAN;
    };
    std::string md = "# " + t["title"].Scalar() + "\n\n";
    md +=
        "Learning performance: the max over evaluations of the mean return (10 episodes), "
        "mean ± sample std over seeds (number of seeds); in brackets the change against TD3-ori "
        "of the same source. Paper: 10 runs of 5000 episodes.\n\n";
    std::string csv = "table,env,variant,source,seeds,steps,mean,std,change_pct\n";
    std::string stats_csv =
        "table,env,variant,seeds,mean,ci_low,ci_high,final_mean,final_ci_low,final_ci_high,"
        "change_pct,change_ci_low,change_ci_high,paper_change_pct,paper_in_interval,verdict,"
        "paired_seeds,paired_change_pct,paired_ci_low,paired_ci_high,paired_verdict\n";
    md += "| env | source |";
    for (const std::string& c : columns) md += " " + c + " |";
    md += "\n|---|---|";
    for (size_t i = 0; i < columns.size(); ++i) md += "---|";
    md += "\n";
    std::map<std::string, std::vector<double>> td3sim_changes, paper_changes;
    for (const std::string& env : env::env_names()) {
      if (!t["paper"][env].IsDefined()) continue;
      const auto& cells = results[env];
      auto ours = [&](const std::string& v) {
        const auto it = cells.find(v);
        return it == cells.end() ? Cell{} : it->second;
      };
      const double our_base = ours("td3_ori").mean(), paper_base = paper_value(env, "td3_ori");
      std::string row_ours = "| " + env + " | td3sim |", row_paper = "| | paper |";
      for (const std::string& v : columns) {
        const Cell c = ours(v);
        const double m = c.mean(), p = paper_value(env, v);
        row_ours += c.values.empty() ? " – |"
                                     : " " + number(m) + " ± " + number(c.std_dev()) + " (" +
                                           std::to_string(c.values.size()) + ")" +
                                           (v == "td3_ori" ? "" : change(m, our_base)) + " |";
        row_paper += " " + number(p, "%.2f") + (v == "td3_ori" ? "" : change(p, paper_base)) + " |";
        if (v != "td3_ori" && std::isfinite(m) && std::isfinite(our_base)) {
          td3sim_changes[v].push_back(100.0 * (m - our_base) / std::abs(our_base));
        }
        if (v != "td3_ori" && std::isfinite(p) && std::isfinite(paper_base)) {
          paper_changes[v].push_back(100.0 * (p - paper_base) / std::abs(paper_base));
        }
        if (!c.values.empty()) {
          csv += name + "," + env + "," + v + ",td3sim," + std::to_string(c.values.size()) + "," +
                 std::to_string(c.steps) + "," + number(m, "%.6g") + "," +
                 number(c.std_dev(), "%.6g") + "," +
                 (v == "td3_ori" || !std::isfinite(our_base)
                      ? std::string()
                      : number(100.0 * (m - our_base) / std::abs(our_base), "%.4g")) +
                 "\n";
        }
        if (std::isfinite(p)) {
          csv +=
              name + "," + env + "," + v + ",paper,10,," + number(p, "%.6g") + ",," +
              (v == "td3_ori" ? std::string()
                              : number(100.0 * (p - paper_base) / std::abs(paper_base), "%.4g")) +
              "\n";
        }
      }
      md += row_ours + "\n" + row_paper + "\n";
    }
    auto average = [](const std::vector<double>& v) {
      if (v.empty()) return std::string("–");
      double s = 0;
      for (double x : v) s += x;
      return number(s / v.size(), "%+.1f") + "%";
    };
    md += "| average change | td3sim |";
    for (const std::string& v : columns)
      md += " " + (v == "td3_ori" ? "" : average(td3sim_changes[v])) + " |";
    md += "\n| | paper |";
    for (const std::string& v : columns)
      md += " " + (v == "td3_ori" ? "" : average(paper_changes[v])) + " |";
    md += "\n\n" + statistics_section(name, t, results, columns, paper_value, &stats_csv);
    md += "\nRuns counted: " + std::to_string(out.runs) + " under `" + runs_dir + "`.\n";
    const std::string md_path = (fs::path(out_dir) / (name + ".md")).string();
    const std::string csv_path = (fs::path(out_dir) / (name + ".csv")).string();
    const std::string stats_path = (fs::path(out_dir) / (name + "_stats.csv")).string();
    write_file_atomic(md_path, md);
    write_file_atomic(csv_path, csv);
    write_file_atomic(stats_path, stats_csv);
    out.written.push_back(md_path);
    out.written.push_back(csv_path);
    out.written.push_back(stats_path);
  }
  return out;
}

}  // namespace

ReportResult write_learning_report(const std::string& runs_dir, const std::string& out_dir,
                                   const std::string& paper_file) {
  return reading_paper(paper_file, [&] { return learning_report(runs_dir, out_dir, paper_file); });
}

}  // namespace td3sim
