// `td3sim run` end to end on a tiny config: the run directory's files, determinism, and
// bit-exact resume (after a planned stop and after SIGINT).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "cli/run_results.h"
#include "experiments/statistics.h"

namespace td3sim {
namespace {

namespace fs = std::filesystem;
using testing_support::expect_same_results;
using testing_support::read;
using testing_support::shell;

int run(const std::string& args) {
  return shell(std::string(TD3SIM_BINARY) + " --log-level warn " + args + " 2>/dev/null");
}

// A small but complete configuration: Hopper, TD3lite's numerics and sharing, tiny networks.
std::string tiny(const fs::path& out, int steps) {
  return "run --env hopper --variant bfp12_ts1 --seed 3 --out " + out.string() + " --steps " +
         std::to_string(steps) +
         " --set td3.hidden=[24,24] --set td3.critic.shared_width=20 --set td3.critic.subset=16"
         " --set td3.batch_size=16 --set td3.start_steps=100 --set td3.replay_capacity=5000"
         " --set run.eval_every=150 --set run.eval_episodes=2 --set run.checkpoint_every=0"
         " --set run.progress_seconds=0";
}

fs::path fresh(const std::string& name) {
  const fs::path dir = fs::path(testing::TempDir()) / ("run_" + name);
  fs::remove_all(dir);
  return dir;
}

TEST(Run, WritesMetricsEvalSummaryAndCheckpoint) {
  const fs::path dir = fresh("files");
  ASSERT_EQ(run(tiny(dir, 450)), 0);
  const std::string eval = read(dir / "eval.csv");
  EXPECT_EQ(eval.rfind("step,mean_return,", 0), 0u);
  EXPECT_EQ(std::count(eval.begin(), eval.end(), '\n'), 1 + 4) << "steps 0, 150, 300, 450";
  const std::string metrics = read(dir / "metrics.csv");
  EXPECT_GT(std::count(metrics.begin(), metrics.end(), '\n'), 3);
  const auto summary = nlohmann::json::parse(read(dir / "summary.json"));
  EXPECT_EQ(summary["steps"], 450);
  EXPECT_EQ(summary["train_iterations"], 350);
  EXPECT_EQ(summary["evaluations"], 4);
  EXPECT_TRUE(summary["learning_performance"].is_number());
  EXPECT_TRUE(fs::exists(dir / "checkpoint" / "manifest.json"));
  EXPECT_TRUE(fs::exists(dir / "checkpoint" / "critic_l0_w.npy"));
  EXPECT_TRUE(fs::exists(dir / "config.yaml"));
}

// td3.threads 2 runs the twin critics' heads on two threads: separate critics and a shared
// TS trunk learn bit for bit what one thread learns.
TEST(Run, TwoThreadsLearnExactlyWhatOneThreadLearns) {
  for (const char* variant : {"td3_ori", "bfp12_ts1"}) {
    const fs::path one = fresh(std::string("threads1_") + variant),
                   two = fresh(std::string("threads2_") + variant);
    std::string args = tiny(one, 500) + " --model functional --set run.checkpoint_every=500";
    args.replace(args.find("bfp12_ts1"), 9, variant);
    ASSERT_EQ(run(args), 0);
    std::string args2 = args;
    args2.replace(args2.find(one.string()), one.string().size(), two.string());
    ASSERT_EQ(run(args2 + " --set td3.threads=2"), 0);
    expect_same_results(one, two, false);
  }
}

// A resume after any stop is bit-identical to a run that never stopped, in every model and
// flow: every file, the accelerator's cycles and figures included. The overlapped flow (the
// default hardware's) keeps training in flight across the host's steps; a stop between two
// fences checkpoints the last fence and the resume recomputes the steps since.
struct Flow {
  const char* name;
  const char* options;
};
const Flow kFlows[] = {{"overlapped", ""},  // the default hardware, configs/hw/u50/td3lite.yaml
                       {"sequential", " --set hw.flow=sequential"},
                       {"functional", " --model functional"}};

class Resume : public testing::TestWithParam<Flow> {};

// The budget ends at step 437, between two evaluations (every 150 steps), and at 300, on one;
// with a replay buffer of 400 transitions, the steps after 400 overwrite the oldest (in the
// overlapped flow, rows the checkpoint of step 300 must still hold as they were).
TEST_P(Resume, AfterABudgetStopIsBitExact) {
  const Flow& flow = GetParam();
  for (const std::string replay : {"", " --set td3.replay_capacity=400"}) {
    SCOPED_TRACE(replay.empty() ? "a replay buffer larger than the run" : replay);
    const std::string options = flow.options + replay;
    const fs::path straight = fresh(std::string("straight_") + flow.name);
    ASSERT_EQ(run(tiny(straight, 600) + options), 0);
    for (const int stop : {437, 300}) {
      const fs::path split = fresh(std::string("split_") + flow.name + std::to_string(stop));
      ASSERT_EQ(run(tiny(split, stop) + options), 0);
      ASSERT_EQ(run("run --resume " + split.string() + " --steps 600"), 0);
      SCOPED_TRACE("stopped at " + std::to_string(stop));
      expect_same_results(straight, split, std::string(flow.name) != "functional");
    }
    EXPECT_NE(read(straight / "eval.csv"), "") << "non-empty comparison";
  }
}

// SIGINT and SIGTERM at an arbitrary step: the signal lands once the evaluation of step 1050 is
// on disk (eval.csv is appended row by row), between two fences and well before the run's end,
// whatever the machine's load. A signal timed by the clock raced the run on a fast machine.
TEST_P(Resume, AfterSigintAndSigtermIsBitExact) {
  const Flow& flow = GetParam();
  const int steps = 2500;
  const fs::path straight = fresh(std::string("sig_straight_") + flow.name);
  ASSERT_EQ(run(tiny(straight, steps) + flow.options), 0);
  for (const char* signal : {"INT", "TERM"}) {
    SCOPED_TRACE(std::string("SIG") + signal);
    const fs::path stopped = fresh(std::string("sig_") + signal + flow.name);
    const std::string eval = (stopped / "eval.csv").string();
    const int rows = 1 + 1050 / 150 + 1;  // the header and steps 0, 150, ..., 1050
    EXPECT_EQ(shell("sh -c '" + std::string(TD3SIM_BINARY) + " --log-level warn " +
                    tiny(stopped, steps) + flow.options + " 2>/dev/null & pid=$!; " +
                    "while kill -0 $pid 2>/dev/null && [ $(cat " + eval +
                    " 2>/dev/null | wc -l) -lt " + std::to_string(rows) +
                    " ]; do sleep 0.01; done; kill -s " + signal + " $pid 2>/dev/null; wait $pid'"),
              130);
    const auto summary = nlohmann::json::parse(read(stopped / "summary.json"));
    const int stop = summary["steps"].get<int>();
    ASSERT_LT(stop, steps) << "the run was not interrupted";
    ASSERT_GE(stop, 1050) << "stopped after the evaluation it waited for";
    const int checkpoint =
        nlohmann::json::parse(read(stopped / "checkpoint" / "manifest.json"))["state"]["step"]
            .get<int>();
    if (std::string(flow.name) == "overlapped" && stop % 150 != 0) {
      EXPECT_LT(checkpoint, stop) << "checkpointed at the last fence, an evaluation";
      EXPECT_EQ(checkpoint % 150, 0);
    } else {
      EXPECT_EQ(checkpoint, stop);
    }
    ASSERT_EQ(run("run --resume " + stopped.string()), 0);
    expect_same_results(straight, stopped, std::string(flow.name) != "functional");
  }
}

// kill -9 leaves the last periodic checkpoint, taken at a fence, so it resumes bit for bit too.
// The kill lands once the first periodic checkpoint is on disk (its manifest is written last and
// atomically), well before the run's end, whatever the machine's load.
TEST_P(Resume, AfterKill9IsBitExact) {
  const Flow& flow = GetParam();
  const int steps = 2500;
  const std::string every = " --set run.checkpoint_every=500";
  const fs::path straight = fresh(std::string("kill_straight_") + flow.name);
  ASSERT_EQ(run(tiny(straight, steps) + flow.options + every), 0);
  const fs::path killed = fresh(std::string("killed_") + flow.name);
  const std::string manifest = (killed / "checkpoint" / "manifest.json").string();
  EXPECT_EQ(shell("sh -c '" + std::string(TD3SIM_BINARY) + " --log-level warn " +
                  tiny(killed, steps) + flow.options + every + " 2>/dev/null & pid=$!; " +
                  "while kill -0 $pid 2>/dev/null && [ ! -s " + manifest +
                  " ]; do sleep 0.01; done; kill -9 $pid 2>/dev/null; wait $pid'"),
            128 + 9);
  ASSERT_FALSE(fs::exists(killed / "summary.json")) << "the run was not killed";
  ASSERT_EQ(run("run --resume " + killed.string()), 0);
  expect_same_results(straight, killed, std::string(flow.name) != "functional");
}

INSTANTIATE_TEST_SUITE_P(Run, Resume, testing::ValuesIn(kFlows),
                         [](const auto& info) { return std::string(info.param.name); });

// Every variant of the paper's Tables I and II trains (a few iterations, tiny batch) and learns
// something different from the others.
TEST(Run, EveryVariantTrains) {
  std::set<std::string> weights;
  int variants = 0;
  for (const auto& e : fs::directory_iterator(fs::path(TD3SIM_CONFIGS) / "td3")) {
    const std::string name = e.path().stem().string();
    const fs::path dir = fresh("variant_" + name);
    ASSERT_EQ(
        run("run --env walker2d --variant " + name + " --steps 60 --out " + dir.string() +
            " --set td3.start_steps=30 --set td3.batch_size=8 --set td3.hidden=[32,32]"
            " --set run.eval_every=60 --set run.eval_episodes=1 --set run.progress_seconds=0"),
        0)
        << name;
    const auto summary = nlohmann::json::parse(read(dir / "summary.json"));
    EXPECT_EQ(summary["train_iterations"], 30) << name;
    weights.insert(read(dir / "checkpoint" / "critic_l0_w.npy"));
    ++variants;
  }
  EXPECT_EQ(variants, 14);
  EXPECT_EQ(weights.size(), static_cast<size_t>(variants)) << "variants must differ";
}

// ROOT/NAME.yaml: a sweep on Hopper with tiny networks, its runs in ROOT/NAME; `budget` gives its
// variants, seeds and steps (and episodes).
std::string tiny_sweep(const fs::path& root, const std::string& name, const std::string& budget,
                       int start_steps) {
  const fs::path f = root / (name + ".yaml");
  std::ofstream(f) << "name: " << name << "\nenvs: [hopper]\n"
                   << budget << "\nout: " << (root / name).string()
                   << "\nset:\n  td3.hidden: [16, 16]\n  td3.batch_size: 16\n"
                   << "  td3.start_steps: " << start_steps << "\n  run.eval_every: 100\n"
                   << "  run.eval_episodes: 1\n  run.progress_seconds: 0\n"
                   // Runs cut short where the straight run does not fence: in the overlapped
                   // flow the cut drains the pipeline, so only the sequential flow's cycles
                   // come out the same (docs/accelerator.md, "Overlapped flow").
                   << "  hw.flow: sequential\n";
  return f.string();
}

// A sweep runs every (env, variant, seed), skips what is done, and resumes what was cut short:
// a budget raised after a first sweep gives the same runs as one straight sweep.
TEST(Sweep, RunsSkipsAndResumesBitForBit) {
  const fs::path root = fresh("sweep");
  fs::create_directories(root);
  auto sweep_file = [&](const std::string& name, int steps) {
    return tiny_sweep(
        root, name, "variants: [td3_ori, bfp12]\nseeds: [3]\nsteps: " + std::to_string(steps), 100);
  };
  ASSERT_EQ(run("sweep " + sweep_file("straight", 300) + " --jobs 2"), 0);
  ASSERT_EQ(run("sweep " + sweep_file("grown", 150) + " --jobs 2"), 0);
  ASSERT_EQ(run("sweep " + sweep_file("grown", 300) + " --jobs 2"), 0);  // resumes both
  for (const char* variant : {"td3_ori", "bfp12"}) {
    const fs::path a = root / "straight" / "hopper" / variant / "seed3";
    const fs::path b = root / "grown" / "hopper" / variant / "seed3";
    EXPECT_EQ(nlohmann::json::parse(read(b / "summary.json"))["steps"], 300) << variant;
    expect_same_results(a, b);
  }
  const auto before = fs::last_write_time(root / "straight/hopper/td3_ori/seed3/summary.json");
  ASSERT_EQ(run("sweep " + sweep_file("straight", 300)), 0);  // nothing left to do
  EXPECT_EQ(fs::last_write_time(root / "straight/hopper/td3_ori/seed3/summary.json"), before);
  EXPECT_EQ(run("sweep /nonexistent/sweep.yaml"), 2);
}

// An episode budget (the paper's protocol counts episodes) ends each run when its N-th training
// episode ends, well before the step cap; raised, it resumes the runs bit for bit.
TEST(Sweep, EpisodeBudgetEndsRunsAndGrowsBitForBit) {
  const fs::path root = fresh("sweep_episodes");
  fs::create_directories(root);
  auto sweep_file = [&](const std::string& name, int episodes) {
    return tiny_sweep(
        root, name,
        "variants: [td3_ori]\nseeds: [1]\nsteps: 100000\nepisodes: " + std::to_string(episodes),
        50);
  };
  ASSERT_EQ(run("sweep " + sweep_file("straight", 6)), 0);
  ASSERT_EQ(run("sweep " + sweep_file("grown", 3)), 0);
  const fs::path grown = root / "grown" / "hopper" / "td3_ori" / "seed1";
  EXPECT_EQ(nlohmann::json::parse(read(grown / "summary.json"))["episodes"], 3);
  ASSERT_EQ(run("sweep " + sweep_file("grown", 6)), 0);  // resumes to 6 episodes
  const fs::path straight = root / "straight" / "hopper" / "td3_ori" / "seed1";
  const auto summary = nlohmann::json::parse(read(straight / "summary.json"));
  EXPECT_EQ(summary["episodes"], 6);
  EXPECT_LT(summary["steps"].get<int>(), 100000);
  const std::string metrics = read(straight / "metrics.csv");
  EXPECT_EQ(std::count(metrics.begin(), metrics.end(), '\n'), 1 + 6) << metrics;
  expect_same_results(straight, grown);
  EXPECT_EQ(run("sweep " + sweep_file("bad", 0)), 2);  // episodes must be >= 1
}

// The report: mean ± sample std over seeds, the change against TD3-ori, the paper beside; and
// the transcribed paper values reproduce the paper's own "average loss" row of Table II.
// A finished Hopper run of 300 steps as a sweep leaves it: RUNS/hopper/VARIANT/seedK/summary.json.
fs::path write_hopper_run(const fs::path& runs, const std::string& variant, int seed,
                          double performance) {
  const fs::path dir = runs / "hopper" / variant / ("seed" + std::to_string(seed));
  fs::create_directories(dir);
  std::ofstream(dir / "summary.json")
      << nlohmann::json{{"env", "hopper"}, {"learning_performance", performance}, {"steps", 300}};
  return dir;
}

TEST(Report, TablesFromRunsBesideThePaper) {
  const fs::path runs = fresh("report_runs"), out = fresh("report_out");
  auto fake_run = [&](const std::string& variant, int seed, double performance) {
    const fs::path dir = write_hopper_run(runs, variant, seed, performance);
    // Six evaluations: the final performance is the mean of the last five, 90.
    std::ofstream(dir / "eval.csv") << "step,mean_return,std_return\n0,1000,0\n100,70,0\n"
                                       "200,80,0\n300,90,0\n400,100,0\n500,110,0\n";
  };
  const double ori[] = {100, 200, 100, 200, 150};  // mean 150, sample std 50
  for (int seed = 0; seed < 5; ++seed) fake_run("td3_ori", seed, ori[seed]);
  fake_run("bfp12", 0, 120);
  ASSERT_EQ(run("report " + runs.string() + " --out " + out.string()), 0);
  const std::string t2 = read(out / "table2.md");
  EXPECT_NE(t2.find("| hopper | td3sim | 150.0 ± 50.0 (5) | 120.0 ± 0.0 (1) (-20.0%) | – |"),
            std::string::npos)
      << t2;
  EXPECT_NE(read(out / "table1.csv").find("table1,hopper,bfp12,td3sim,1,300,120,0,-20"),
            std::string::npos);
  // The paper's Table II: average loss -20%, -2.2%, -5.7%, -29.4%, -32.3%, -30.8%, -46.2%,
  // -44.9% (BFP12 prints -20% for -20.3%).
  EXPECT_NE(t2.find("| | paper |  | -20.3% | -2.2% | -5.7% | -29.4% | -32.3% | -30.8% | -46.2% | "
                    "-44.9% |"),
            std::string::npos)
      << t2;
  // The statistics: with fewer than stats::kMinSeeds BFP12 seeds, no interval and no verdict.
  EXPECT_NE(t2.find("| hopper | bfp12 | 1 | 120.0 [–] | 90.0 [–] | -20.0% [–] | -19.0% | – | "
                    "inconclusive |"),
            std::string::npos)
      << t2;
  // With five BFP12 seeds at 60: every resampled change lies in [-70%, -40%] (a resampled
  // TD3-ori mean lies in [100, 200]), wholly on the paper's side of zero but away from its -19%.
  for (int seed = 0; seed < 5; ++seed) fake_run("bfp12", seed, 60);
  ASSERT_EQ(run("report " + runs.string() + " --out " + out.string()), 0);
  const std::string stats2 = read(out / "table2.md");
  EXPECT_NE(stats2.find("| hopper | td3_ori | 5 | 150.0 ["), std::string::npos) << stats2;
  EXPECT_NE(stats2.find("| hopper | bfp12 | 5 | 60.0 [60.0, 60.0] | 90.0 [90.0, 90.0] | -60.0% ["),
            std::string::npos)
      << stats2;
  EXPECT_NE(stats2.find("] | -19.0% | no | agrees |"), std::string::npos) << stats2;
  const std::string stats_csv = read(out / "table2_stats.csv");
  const size_t average = stats_csv.find("table2,average,bfp12,1,,,,,,,-60,");
  ASSERT_NE(average, std::string::npos) << stats_csv;
  // ... and beside it the paired change over the 5 seeds both arms have, which agrees too.
  const size_t paired = stats_csv.find(",-19.005,no,agrees,5,-60,", average);
  EXPECT_LT(paired, stats_csv.find('\n', average)) << stats_csv;
  EXPECT_EQ(stats_csv.substr(stats_csv.find('\n', average) - 7, 7), ",agrees") << stats_csv;
  EXPECT_EQ(run("report /nonexistent/runs"), 2);
  // Tables III and IV come with every report: the five U50 designs through the model, one CSV
  // row per cell (docs/calibration.md and its test hold the values).
  const std::string t3 = read(out / "table3.csv"), t4 = read(out / "table4.csv");
  for (const char* t : {"table3_stats.csv", "table4_stats.csv"}) {
    EXPECT_FALSE(fs::exists(out / t)) << t << ": Tables III and IV have no learning statistics";
  }
  for (const char* d : {"td3_ori", "ts1", "bfp24", "bfp12", "td3lite"}) {
    for (const char* row : {"fips,", "power_w,", "fips_per_w,"}) {
      EXPECT_NE(t3.find(std::string("\n") + row + d + ","), std::string::npos) << row << d;
    }
    for (const char* row : {"ff,", "lut,", "bram36,", "dsp,"}) {
      EXPECT_NE(t4.find(std::string("\n") + row + d + ","), std::string::npos) << row << d;
    }
  }
  EXPECT_EQ(t3.find("this_cpu"), std::string::npos) << "this CPU is timed when asked" << t3;
  // Each design's power, split: static plus every module's dynamic power is the total.
  for (const char* d : {"td3_ori", "ts1", "bfp24", "bfp12", "td3lite"}) {
    double parts = 0, dynamic_parts = 0;
    size_t at = 0;
    int modules = 0;
    const std::string suffix = std::string(",") + d + ",";
    while ((at = t3.find("\ndynamic_w.", at + 1)) != std::string::npos) {
      const size_t comma = t3.find(',', at);
      if (t3.compare(comma, suffix.size(), suffix) != 0) continue;
      dynamic_parts += std::stod(t3.substr(t3.find(',', comma + suffix.size()) + 1));
      ++modules;
    }
    auto value = [&](const std::string& row) {
      const size_t r = t3.find("\n" + row + suffix);
      EXPECT_NE(r, std::string::npos) << row << d;
      return std::stod(t3.substr(t3.find(',', r + 1 + row.size() + suffix.size()) + 1));
    };
    parts = value("static_w") + dynamic_parts;
    EXPECT_GE(modules, 9) << d;
    EXPECT_NEAR(dynamic_parts, value("dynamic_w"), 1e-4) << d;
    EXPECT_NEAR(parts, value("power_w"), 1e-4) << d;
  }
  EXPECT_NE(read(out / "table3.md")
                .find("This CPU was not timed (`td3sim report "
                      "--cpu-iterations 300`"),
            std::string::npos);
  // Each design's peak (its PEs all busy on every cycle) bounds the FIPS its schedule reaches.
  const auto csv_value = [&](const std::string& row, const std::string& design) -> double {
    const size_t at = t3.find("\n" + row + "," + design + ",");
    EXPECT_NE(at, std::string::npos) << row << design;
    if (at == std::string::npos) return NAN;
    const size_t value = t3.find(',', t3.find(',', at + row.size() + 2) + 1) + 1;
    return std::stod(t3.substr(value));
  };
  for (const char* d : {"td3_ori", "bfp24", "bfp12"}) {
    EXPECT_GT(csv_value("peak_fips", d), csv_value("fips", d)) << d;
    EXPECT_GT(csv_value("pe_count", d), 0) << d;
  }
  EXPECT_NE(read(out / "table3.md").find("| PEs; their peak FIPS"), std::string::npos);
  // Each design's clock, and what sets it: TD3lite the paper's 160 MHz.
  EXPECT_EQ(csv_value("clock_mhz", "td3lite"), 160);
  for (const char* d : {"td3_ori", "ts1", "bfp24", "bfp12"})
    EXPECT_LE(csv_value("clock_mhz", d), 160);
  EXPECT_NE(read(out / "table3.md").find("| clock, MHz (what sets it; f_max) |"),
            std::string::npos);
  EXPECT_NE(read(out / "table4.md").find("| fits the Alveo U50 | yes | yes |"), std::string::npos);
}

// The report takes a cell's runs in seed order (seed2 before seed10), whatever order the file
// system lists them in, so its intervals are the same on every machine; and it pairs a variant's
// seeds with TD3-ori's by name.
TEST(Report, IntervalsFollowSeedOrderAndPairBySeed) {
  const fs::path runs = fresh("report_order_runs"), out = fresh("report_order_out");
  auto fake_run = [&](const std::string& variant, int seed, double performance) {
    write_hopper_run(runs, variant, seed, performance);
  };
  // Created out of order; numerically, seeds 0, 1, 2, 3, 10 hold 100, 250, 130, 90, 400.
  const std::vector<std::pair<int, double>> ori = {
      {10, 400}, {2, 130}, {0, 100}, {3, 90}, {1, 250}};
  for (const auto& [seed, value] : ori) fake_run("td3_ori", seed, value);
  for (const int seed : {4, 10, 3, 2, 1, 0}) fake_run("bfp12", seed, 0.5 * (seed + 1) * 100);
  ASSERT_EQ(run("report " + runs.string() + " --out " + out.string()), 0);
  const stats::Interval expected =
      stats::bootstrap_mean({100, 250, 130, 90, 400}, stats::seed_of("table1/hopper/td3_ori"));
  char prefix[160];
  std::snprintf(prefix, sizeof prefix, "table1,hopper,td3_ori,5,194,%.6g,%.6g,", expected.low,
                expected.high);
  const std::string stats_csv = read(out / "table1_stats.csv");
  EXPECT_NE(stats_csv.find(prefix), std::string::npos) << prefix << "\n" << stats_csv;
  // BFP12's seed 4 has no TD3-ori run: 5 pairs, of 6 BFP12 seeds.
  const auto fields = [](const std::string& line) {
    std::vector<std::string> out(1);
    for (const char c : line) {
      if (c == ',') {
        out.emplace_back();
      } else {
        out.back().push_back(c);
      }
    }
    return out;
  };
  const std::vector<std::string> header = fields(stats_csv.substr(0, stats_csv.find('\n')));
  const size_t column =
      static_cast<size_t>(std::find(header.begin(), header.end(), "paired_seeds") - header.begin());
  ASSERT_LT(column, header.size());
  const size_t bfp12 = stats_csv.find("table1,hopper,bfp12,6,");
  ASSERT_NE(bfp12, std::string::npos) << stats_csv;
  const std::vector<std::string> row =
      fields(stats_csv.substr(bfp12, stats_csv.find('\n', bfp12) - bfp12));
  ASSERT_EQ(row.size(), header.size());
  EXPECT_EQ(row[column], "5");
}

// Table III's CPU baseline can include the PyTorch peer, measured on this machine by the
// report itself (python3-torch, which the test setup installs).
TEST(Report, MeasuresThePyTorchPeerWhenAsked) {
  const fs::path out = fresh("report_torch");
  ASSERT_EQ(run("report --out " + out.string() + " -n 1 --torch 20 --cpu-iterations 20"), 0);
  const std::string t3 = read(out / "table3.csv");
  // This CPU's baseline, asked for: its row and its conditions.
  EXPECT_NE(t3.find("\nfips,this_cpu,td3_ori,"), std::string::npos) << t3;
  const nlohmann::json cpu = nlohmann::json::parse(read(out / "this_cpu.json"));
  EXPECT_EQ(cpu["iterations"], 20);
  EXPECT_NE(read(out / "table3.md").find(" FIPS per CPU second ("), std::string::npos);
  const std::string key = "\ntorch_training_iterations_per_s,this_cpu,td3_ori,";
  const size_t at = t3.find(key);
  ASSERT_NE(at, std::string::npos) << t3;
  EXPECT_GT(std::stod(t3.substr(at + key.size())), 0.0) << t3;
  EXPECT_NE(read(out / "table3.md").find("bench/torch_td3.py measured now: 20 iterations"),
            std::string::npos);
  EXPECT_EQ(run("report --out " + out.string() + " --torch 0"), 2);
  EXPECT_EQ(run("report --out " + out.string() + " --torch 5 --torch-its 100"), 2);
}

TEST(Run, RefusesBadResumeDirectory) {
  EXPECT_EQ(run("run --resume /nonexistent/run"), 2);
}

}  // namespace
}  // namespace td3sim
