// `td3sim calibrate`: a small fit whose optimum is known, its leave-one-design-out table, the
// check that a folder holds what calibrate writes, and the refusal of bad calibration files.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "cli/cli_helpers.h"

namespace td3sim::cli {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

const std::string kPaper = std::string(TD3SIM_CONFIGS) + "/paper/tables.yaml";

// A calibration file in `dir` with the given body after the common head.
fs::path write_file(const fs::path& dir, const std::string& body) {
  fs::create_directories(dir);
  const fs::path file = dir / "calibration.yaml";
  std::ofstream(file) << "name: tiny\nenv: hopper\niterations: 2\nbase: u50/base\npaper: " << kPaper
                      << "\nout: out\n"
                      << body;
  return file;
}

// A fit whose out: is inside the shipped configs goes to reports/calibration/NAME instead,
// unless --in-place; --check still reads the file's own out.
TEST(Calibrate, NeverReplacesShippedConfigsUnlessAsked) {
  const fs::path dir = fresh_dir("calibrate_shipped");
  fs::create_directories(dir);
  const fs::path shipped = fs::path(TD3SIM_CONFIGS) / "hw" / "never_written_by_a_test";
  const fs::path file = dir / "calibration.yaml";
  std::ofstream(file) << "name: shipped_tiny\nenv: hopper\niterations: 2\nbase: u50/base\npaper: "
                      << kPaper << "\nout: " << shipped.string()
                      << "\nrows: [bram36]\ndesigns:\n  bfp12: {variant: bfp12}\n"
                         "free:\n  hw.resources.shell.bram36: [0, 1000, 100]\ntolerance: 0.01\n";
  const fs::path redirected = fs::current_path() / "reports" / "calibration" / "shipped_tiny";
  fs::remove_all(redirected);
  const Result r = run("calibrate " + file.string() + " --no-leave-one-out");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("which holds shipped configs; writing reports/calibration/shipped_tiny "
                       "instead (--in-place replaces the shipped ones)"),
            std::string::npos)
      << r.out;
  EXPECT_FALSE(fs::exists(shipped));
  EXPECT_TRUE(fs::exists(redirected / "calibration.json"));
  fs::remove_all(redirected);
  expect_refused("calibrate " + file.string() + " --in-place --out " + dir.string(), "--out");
}

// The shell's BRAM adds to every design's BRAM, so fitting it alone to one design's BRAM cell
// must land on the paper's value to within a block; with two designs it lands between their
// two optima, and leaving one out predicts it from the other's.
TEST(Calibrate, FitsAKnownOptimumAndPredictsEachDesignFromTheOther) {
  const fs::path dir = fresh_dir("calibrate_fit");
  const fs::path file = write_file(dir,
                                   "rows: [bram36]\n"
                                   "designs:\n  bfp12: {variant: bfp12}\n"
                                   "  bfp24: {variant: bfp24}\n"
                                   "free:\n  hw.resources.shell.bram36: [0, 1000, 100]\n"
                                   "tolerance: 0.0005\n"
                                   "constraints: [\"bfp12.bram36 < bfp24.bram36\"]\n");
  const Result r = run("calibrate " + file.string() + " --jobs 2");
  ASSERT_EQ(r.code, 0) << r.err;
  // What it does, said as it goes: the fits that follow, each pass, the time left.
  EXPECT_NE(r.err.find("calibrate tiny: 3 fits: all 2 designs, then one without each design "
                       "(leave one out); each ends when every step is below 0.0005, or after "),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("calibrate tiny: fit 1 of 3, all designs: pass 1, cost "), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("calibrate tiny: fit 1 of 3 done at "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("calibrate tiny: fit 3 of 3, without bfp24: pass 1, "), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("calibrate tiny: fit 3 of 3 done at "), std::string::npos) << r.err;
  const json j = json::parse(read(dir / "out" / "calibration.json"));
  const double shell = j["fitted"]["hw.resources.shell.bram36"]["value"];
  const double e12 = j["cells"]["bfp12"]["bram36"]["error"],
               e24 = j["cells"]["bfp24"]["bram36"]["error"];
  // Between the two designs' own optima: one cell above the paper, the other below (or both on
  // it), and no integer step of the shell would lower the sum of squared log errors.
  EXPECT_LE(e12 * e24, 0) << e12 << " " << e24;
  const double m12 = j["cells"]["bfp12"]["bram36"]["model"],
               m24 = j["cells"]["bfp24"]["bram36"]["model"];
  auto cost = [&](double delta) {
    return std::pow(std::log((m12 + delta) / 512), 2) + std::pow(std::log((m24 + delta) / 601), 2);
  };
  EXPECT_LE(cost(0), cost(1) + 1e-12);
  EXPECT_LE(cost(0), cost(-1) + 1e-12);
  EXPECT_TRUE(j["constraints"]["bfp12.bram36 < bfp24.bram36"].get<bool>());
  EXPECT_EQ(j["summary"]["free_parameters"], 1);
  // Left out, a design is predicted with the shell fitted to the other design alone, which puts
  // the other's cell on the paper: the prediction moves by the other design's error.
  const double p12 = j["leave_one_out"]["bfp12"]["bram36"]["model"];
  const double p24 = j["leave_one_out"]["bfp24"]["bram36"]["model"];
  EXPECT_NEAR(p12, m12 - m24 + 601, 1.0);
  EXPECT_NEAR(p24, m24 - m12 + 512, 1.0);
  EXPECT_TRUE(j["summary"].contains("leave_one_out_median_error"));

  // The honest counts, against what the cells give: the pairwise directions (7 rows, one pair),
  // the rows one constant would pass (the paper's two values within 0.9/1.1 of each other:
  // power 24 and 25, FF 370K and 451K, LUT 490K and 551K, BRAM36 512 and 601; not FIPS, FIPS/W
  // or DSP, 2237 and 2899), the freedom (one value, no readings), and every cell within ±10%
  // either robust or named fragile.
  const json& dirs = j["pairwise_directions"];
  EXPECT_EQ(dirs["total"], 7);
  int agree = 0;
  for (const char* row : {"fips", "power_w", "fips_per_w", "ff", "lut", "bram36", "dsp"}) {
    auto sign = [](double x) { return (x > 0) - (x < 0); };
    const json &a = j["cells"]["bfp12"][row], &b = j["cells"]["bfp24"][row];
    agree += sign(a["paper"].get<double>() - b["paper"].get<double>()) ==
             sign(a["model"].get<double>() - b["model"].get<double>());
  }
  EXPECT_EQ(dirs["agree"], agree);
  EXPECT_EQ(dirs["differ"].size(), static_cast<size_t>(7 - agree));
  EXPECT_EQ(j["summary"]["rows_a_constant_passes"],
            json::array({"power_w", "ff", "lut", "bram36"}));
  EXPECT_EQ(j["summary"]["freedom"]["total"], 1);
  EXPECT_EQ(j["summary"]["freedom"]["discrete_readings"], 0);
  EXPECT_EQ(j["summary"]["robust_within_10_percent"].get<int>() +
                static_cast<int>(j["summary"]["fragile_cells"].size()),
            j["summary"]["within_10_percent"].get<int>());

  // The design configs are what calibrate writes: --check says so, and refuses an edited one.
  const std::string yaml = read(dir / "out" / "bfp12.yaml");
  EXPECT_NE(yaml.find("include: "), std::string::npos);
  EXPECT_NE(yaml.find("bram36: " + std::to_string(static_cast<int>(shell))), std::string::npos)
      << yaml;
  const Result check = run("calibrate " + file.string() + " --check");
  EXPECT_EQ(check.code, 0) << check.err;
  std::ofstream(dir / "out" / "bfp12.yaml", std::ios::app) << "# edited\n";
  const Result edited = run("calibrate " + file.string() + " --check");
  EXPECT_EQ(edited.code, 1);
  EXPECT_NE(edited.err.find("bfp12.yaml: is not what calibrate writes"), std::string::npos)
      << edited.err;
}

// --env and --out replace the file's env and out: the fit runs the other benchmark and writes
// the other folder, and the file's own out is left alone.
TEST(Calibrate, EnvAndOutOptionsReplaceTheFilesOwn) {
  const fs::path dir = fresh_dir("calibrate_env_out");
  const fs::path file = write_file(dir,
                                   "rows: [bram36]\ndesigns:\n  bfp12: {variant: bfp12}\n"
                                   "free:\n  hw.resources.shell.bram36: [0, 1000, 100]\n"
                                   "max_evaluations: 3\n");
  const fs::path elsewhere = dir / "elsewhere";
  const Result r = run("calibrate " + file.string() + " --env walker2d --out " +
                       elsewhere.string() + " --no-leave-one-out");
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(read(elsewhere / "calibration.json"));
  EXPECT_EQ(j["env"], "walker2d");
  EXPECT_TRUE(fs::exists(elsewhere / "bfp12.yaml"));
  EXPECT_FALSE(fs::exists(dir / "out"));
  const Result check = run("calibrate " + file.string() + " --env walker2d --out " +
                           elsewhere.string() + " --check");
  EXPECT_EQ(check.code, 0) << check.err;
  expect_refused("calibrate " + file.string() + " --env mars", "--env mars: unknown environment");
  expect_refused("calibrate " + file.string() + " --env mars", "walker2d");
}

TEST(Calibrate, BadCalibrationFilesNameTheProblem) {
  const fs::path dir = fresh_dir("calibrate_bad");
  const std::string designs = "rows: [dsp]\ndesigns:\n  bfp12: {variant: bfp12}\n";
  auto refused = [&](const std::string& body, const std::string& needle) {
    expect_refused("calibrate " + write_file(dir, body).string(), needle);
  };
  refused(designs + "colour: blue\n", "colour");
  refused("rows: [dsp]\ndesigns:\n  gpu: {variant: td3_ori}\n", "not a column");
  refused(designs + "free:\n  hw.array.dsp_share: [1, 0, 0.5]\n", "min <= start <= max");
  refused(designs + "free:\n  td3.batch_size: [1, 512, 256]\n", "not a hardware key");
  refused(designs + "free:\n  hw.array.colour: [0, 1, 0.5]\n", "colour");
  refused(designs + "constraints: [\"bfp12.dsp > bfp24.dsp\"]\n", "constraints");
  refused(designs + "constraints: [\"bfp12.speed < bfp12.dsp\"]\n", "DESIGN.ROW");
  refused("rows: [fips, speed]\ndesigns:\n  bfp12: {variant: bfp12}\n", "speed");
  refused("rows: [dsp]\ndesigns:\n  bfp12: {variant: nope}\n", "no such variant");
  refused(designs + "tolerance: 2\n", "tolerance");
  // A reading's alternative is a hardware setting; a what-if may also set the host's step.
  refused(designs + "alternatives:\n  fast_host: {env.host_step_us: 0}\n",
          "alternatives.fast_host");
  refused(designs + "what_if:\n  big: {td3.batch_size: 512}\n", "env.host_step_us");
  refused(
      designs + "alternatives:\n  a: {hw.flow: sequential}\nwhat_if:\n  a: {hw.flow: overlapped}\n",
      "named twice");
}

}  // namespace
}  // namespace td3sim::cli
