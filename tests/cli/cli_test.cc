// End-to-end: the td3sim binary on bad input (exit code 2, one line that names the problem) and
// on small rollouts (files written, results deterministic, nothing overwritten by accident).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "cli/cli_helpers.h"
#include "config/config.h"

namespace td3sim {
namespace {

namespace fs = std::filesystem;

using cli::expect_refused;
using cli::fresh_dir;
using cli::read;
using cli::Result;
using cli::run;

TEST(Cli, UnknownConfigKeyIsRefused) {
  expect_refused("rollout --set env.nmae=ant",
                 "td3sim: error: --set env.nmae=ant: env.nmae: unknown key (did you mean 'name'?");
}

TEST(Cli, WrongTypeIsRefused) {
  expect_refused("rollout --episodes three",
                 "--episodes three: rollout.episodes: 'three' is not an integer");
}

TEST(Cli, OutOfRangeIsRefused) {
  expect_refused("rollout --reset-noise -1",
                 "--reset-noise -1: env.reset_noise_scale: -1 is out of range (allowed: 0 to 10)");
}

TEST(Cli, MissingConfigFileIsRefused) {
  expect_refused("rollout --config /nonexistent/run.yaml",
                 "/nonexistent/run.yaml: cannot open config file");
}

TEST(Cli, MalformedYamlIsRefused) {
  const fs::path dir = fresh_dir("malformed");
  fs::create_directories(dir);
  std::ofstream(dir / "run.yaml") << "seed: {1\n";
  expect_refused("rollout --config " + (dir / "run.yaml").string(), "malformed YAML");
}

TEST(Cli, UnknownEnvironmentIsRefused) {
  expect_refused("rollout --env humanoid",
                 "--env humanoid: unknown environment 'humanoid' (allowed: hopper");
}

TEST(Cli, UnknownAcceleratorAndUnsizedArrayAreRefused) {
  expect_refused("estimate --hw nosuch",
                 "--hw nosuch: no such accelerator config (allowed: literal, u50/base");
  expect_refused("estimate --hw literal --set hw.array.count=0",
                 "hw.array.count: 0 (sized by the budget) needs hw.array.multiplier_budget > 0");
}

// `gemm`: one GEMM's cycles from the closed form, and with --pe-level the clocked PE model's cycles
// and sums checked against it, for each weight-loading scheme.
TEST(Cli, GemmChecksTheClosedFormOnThePeLevelModel) {
  for (const char* scheme :
       {"", " --double-buffer", " --double-buffer --pipelined-folds",
        " --double-buffer --pipelined-folds --add-latency 5 --mul-latency 4", " --add-latency 3"}) {
    const Result r =
        run(std::string("gemm --rows 4 --cols 4 --m 9 --k 10 --n 11 --pe-level") + scheme);
    EXPECT_EQ(r.code, 0) << scheme << r.err;
    EXPECT_NE(r.out.find("(equal to the closed form), sums equal the exact product"),
              std::string::npos)
        << scheme << r.out;
  }
  const Result paper = run("gemm --double-buffer --pipelined-folds");
  EXPECT_NE(paper.out.find("cycles 65582 "), std::string::npos) << paper.out;  // 16 + 255·256 + 286
  // The fp32 PE's pipeline on the same GEMM: the folds still follow every 256 cycles, the last
  // one drains the deeper column: 16 + 255·256 + (256 + 5·16 + 16 − 2 + 4).
  const Result fp32 = run("gemm --double-buffer --pipelined-folds --add-latency 5 --mul-latency 4");
  EXPECT_NE(fp32.out.find("cycles 65650 "), std::string::npos) << fp32.out;
  expect_refused("gemm --pipelined-folds", "--pipelined-folds: needs --double-buffer");
  expect_refused("estimate --hw literal --set hw.array.pipelined_folds=true",
                 "hw.array.pipelined_folds: true needs hw.array.double_buffer: true");
}

TEST(Cli, InvalidModelFileIsRefusedWithMuJoCosMessage) {
  const fs::path dir = fresh_dir("model");
  fs::create_directories(dir);
  std::ofstream(dir / "bad.xml") << "<mujoco><worldbody><geom type='nosuch'/></worldbody></mujoco>";
  expect_refused(
      "rollout --set env.model=" + (dir / "bad.xml").string() + " --out " + (dir / "run").string(),
      "MuJoCo says: ");
}

TEST(Cli, BadCommandLineIsRefused) {
  EXPECT_EQ(run("rollout --no-such-option").code, 2);
  EXPECT_EQ(run("nosuchcommand").code, 2);
  EXPECT_EQ(run("").code, 2);
  EXPECT_EQ(run("--log-level loud envs").code, 2);
}

TEST(Cli, HelpDescribesEveryOption) {
  const Result top = run("--help");
  EXPECT_EQ(top.code, 0);
  for (const char* s : {"envs", "rollout", "--log-level"}) {
    EXPECT_NE(top.out.find(s), std::string::npos) << s;
  }
  const Result help = run("rollout --help");
  EXPECT_EQ(help.code, 0);
  for (const char* s : {"--config", "--env", "--set", "--policy", "--episodes", "--seed",
                        "--reset-noise", "--out", "--force"}) {
    EXPECT_NE(help.out.find(s), std::string::npos) << s;
  }
}

TEST(Cli, EnvsListsDimensionsDtAndModel) {
  const Result r = run("envs");
  ASSERT_EQ(r.code, 0) << r.err;
  std::istringstream lines(r.out);
  std::string header, line;
  std::getline(lines, header);
  std::vector<std::string> rows;
  while (std::getline(lines, line)) rows.push_back(line);
  ASSERT_EQ(rows.size(), 5u) << r.out;
  auto fields = [](const std::string& row) {
    std::istringstream in(row);
    std::vector<std::string> f;
    for (std::string w; in >> w;) f.push_back(w);
    return f;
  };
  EXPECT_EQ(fields(rows[0])[0], "hopper");
  EXPECT_EQ(fields(rows[0])[1], "11");
  EXPECT_EQ(fields(rows[0])[2], "3");
  EXPECT_EQ(fields(rows[0])[3], "0.008");
  EXPECT_EQ(fields(rows[3])[0], "ant");
  EXPECT_EQ(fields(rows[3])[1], "111");
  EXPECT_EQ(fields(rows[3])[2], "8");
  EXPECT_EQ(fields(rows[3])[3], "0.050");
  EXPECT_TRUE(fs::exists(fields(rows[3])[5])) << rows[3];
}

TEST(Cli, RolloutWritesConfigAndCsvAndIsDeterministic) {
  const fs::path dir = fresh_dir("rollout");
  const std::string args =
      "rollout --env hopper --policy random --episodes 3 --seed 4 --out " + dir.string();
  const Result first = run(args);
  ASSERT_EQ(first.code, 0) << first.err;
  EXPECT_NE(first.out.find("episode 2: return"), std::string::npos) << first.out;
  const std::string csv = read(dir / "rollout.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 4) << csv;
  EXPECT_EQ(csv.rfind("episode,return,length,terminated,truncated,", 0), 0u);

  // The effective config reads back to the same run.
  const Config effective = load_config((dir / "config.yaml").string());
  EXPECT_EQ(effective.env.name, "hopper");
  EXPECT_EQ(effective.seed, 4u);
  EXPECT_EQ(effective.rollout.episodes, 3);
  EXPECT_EQ(effective.env.reset_noise_scale, 5e-3);

  // A second run into the same directory is refused and leaves the results alone ...
  const Result again = run(args);
  EXPECT_EQ(again.code, 2);
  EXPECT_NE(again.err.find("already holds results"), std::string::npos) << again.err;
  EXPECT_EQ(read(dir / "rollout.csv"), csv);
  // ... and with --force reproduces them bit for bit.
  ASSERT_EQ(run(args + " --force").code, 0);
  EXPECT_EQ(read(dir / "rollout.csv"), csv);
  // A different seed gives different returns.
  ASSERT_EQ(
      run("rollout --env hopper --episodes 3 --seed 5 --out " + dir.string() + " --force").code, 0);
  EXPECT_NE(read(dir / "rollout.csv"), csv);
}

TEST(Cli, SinePolicyWithoutResetNoiseMatchesAHandWrittenLoop) {
  // With no reset noise the sine rollout is fully determined by the model: replaying it through
  // the run config the binary wrote must give the same return.
  const fs::path dir = fresh_dir("sine");
  const Result r =
      run("rollout --env half_cheetah --policy sine --episodes 1 --reset-noise 0 "
          "--set env.max_episode_steps=50 --out " +
          dir.string());
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string csv = read(dir / "rollout.csv");
  std::istringstream in(csv.substr(csv.find('\n') + 1));
  std::string episode, ret, length;
  std::getline(in, episode, ',');
  std::getline(in, ret, ',');
  std::getline(in, length, ',');
  EXPECT_EQ(length, "50");

  env::EnvConfig c = load_config((dir / "config.yaml").string()).env;
  auto env = env::Environment::make(c);
  env->reset(0);
  double total = 0.0;
  for (int k = 0; k < 50; ++k) {
    std::vector<double> a(6);
    for (int i = 0; i < 6; ++i) a[i] = 0.5 * std::sin(0.01 * k + i);
    total += env->step(a).reward;
  }
  EXPECT_EQ(std::stod(ret), total);
}

// No silent pitfalls: a run that will train nothing, and a design that does not fit, say so
// at the start; a finished run ends with one line of what it reached.
TEST(Cli, RunWarnsOfNoTrainingAndOfADesignThatDoesNotFitAndEndsWithASummary) {
  const fs::path dir = fresh_dir("run_warnings");
  const std::string tiny =
      " --env hopper --steps 200 --set td3.hidden=[16,16] --set run.eval_episodes=1";
  const Result random = run("run" + tiny + " --out " + (dir / "random").string());
  ASSERT_EQ(random.code, 0) << random.err;
  EXPECT_NE(random.err.find("[warning] run: td3.start_steps is 25000 and the run stops at step "
                            "200: every step takes a random action and no training iteration runs"),
            std::string::npos)
      << random.err;
  EXPECT_EQ(random.err.find("does not fit"), std::string::npos) << "TD3lite on its own design";
  EXPECT_NE(random.out.find("\nlearning performance "), std::string::npos) << random.out;
  EXPECT_NE(random.out.find(" FIPS, "), std::string::npos) << random.out;
  EXPECT_NE(random.out.find("FIPS/W; fits the Alveo U50\n"), std::string::npos) << random.out;

  // fp32 PEs on TD3lite's design: over the U50's LUTs.
  const Result ori =
      run("run" + tiny + " --variant td3_ori --hw u50/td3lite --set td3.start_steps=100 --out " +
          (dir / "ori").string());
  ASSERT_EQ(ori.code, 0) << ori.err;
  EXPECT_EQ(ori.err.find("no training iteration runs"), std::string::npos) << ori.err;
  EXPECT_NE(ori.err.find("[warning] run: the design does not fit the Alveo U50: "),
            std::string::npos)
      << ori.err;
  EXPECT_NE(ori.out.find("DOES NOT FIT the Alveo U50\n"), std::string::npos) << ori.out;
  const Result estimate =
      run("estimate --env hopper --variant td3_ori --hw u50/td3lite -n 1 --cpu-iterations 0 --set "
          "td3.hidden=[16,16]");
  ASSERT_EQ(estimate.code, 0) << estimate.err;
  EXPECT_NE(estimate.err.find("[warning] estimate: the design does not fit the Alveo U50: "),
            std::string::npos)
      << estimate.err;

  const Result functional =
      run("run" + tiny + " --model functional --out " + (dir / "functional").string());
  ASSERT_EQ(functional.code, 0) << functional.err;
  EXPECT_NE(functional.out.find("\nlearning performance "), std::string::npos);
  EXPECT_EQ(functional.out.find("FIPS"), std::string::npos) << "no accelerator, no FIPS";
  // A resume says where it resumed (the golden agent checkpoints the step it stops at).
  const Result resumed =
      run("--log-level info run --resume " + (dir / "functional").string() + " --steps 300");
  ASSERT_EQ(resumed.code, 0) << resumed.err;
  EXPECT_NE(resumed.err.find("[info] run: resumed at step 200 of 300 (episode "), std::string::npos)
      << resumed.err;
  EXPECT_NE(resumed.err.find(" steps/s "), std::string::npos) << "the rate names its unit";
}

// A variant without --hw runs on its own calibrated design, and says so; one without such a
// design keeps the run config's hardware; --hw and another run config keep theirs.
TEST(Cli, AVariantWithoutHwRunsOnItsCalibratedDesign) {
  auto hw_of = [](const std::string& args) {
    const Result r = run("config " + args);
    EXPECT_EQ(r.code, 0) << r.err;
    const size_t hw = r.out.find("\nhw:\n");
    return r.out.substr(hw, r.out.find("\ntd3:\n") - hw);  // the hw: section alone
  };
  const std::string lite = hw_of(""), ori = hw_of("--hw u50/td3_ori");
  ASSERT_NE(lite, ori);
  EXPECT_EQ(hw_of("--variant td3_ori"), ori);
  EXPECT_EQ(hw_of("--variant bfp12_ts1"), lite);
  EXPECT_EQ(hw_of("--variant ts1"), hw_of("--hw u50/ts1"));
  EXPECT_EQ(hw_of("--variant bfp24"), hw_of("--hw u50/bfp24"));
  EXPECT_EQ(hw_of("--variant bfp10"), lite) << "no calibrated design: the run config's";
  EXPECT_EQ(hw_of("--variant td3_ori --hw u50/td3lite"), lite);
  const fs::path dir = fresh_dir("variant_design");
  fs::create_directories(dir);
  std::ofstream(dir / "run.yaml") << "include: " TD3SIM_CONFIGS "/default.yaml\n";
  EXPECT_EQ(hw_of("--config " + (dir / "run.yaml").string() + " --variant td3_ori"), lite)
      << "a run config of one's own keeps its hardware";

  const Result estimate = run("--log-level info estimate --variant td3_ori --timing-only -n 2");
  ASSERT_EQ(estimate.code, 0) << estimate.err;
  EXPECT_NE(estimate.err.find("[info] estimate: variant td3_ori on its calibrated design "
                              "u50/td3_ori ("),
            std::string::npos)
      << estimate.err;
  EXPECT_EQ(estimate.err.find("does not fit"), std::string::npos) << estimate.err;
  const Result other = run("--log-level info estimate --variant bfp10 --timing-only -n 2");
  EXPECT_NE(other.err.find("variant bfp10 on the run config's hardware"), std::string::npos)
      << other.err;
}

// estimate's phase table: each phase's busy time in pipeline order, their sum, and the elapsed
// iteration, which the overlapped flow makes shorter than the sum.
TEST(Cli, EstimatesPhaseTableIsInPipelineOrderWithBusyAndElapsed) {
  for (const char* flow : {"overlapped", "sequential"}) {
    const Result r = run(std::string("estimate --timing-only -n 4 --set hw.flow=") + flow);
    ASSERT_EQ(r.code, 0) << r.err;
    size_t at = r.out.find("\nphase          busy cycles/iter   busy us/iter   share\n");
    ASSERT_NE(at, std::string::npos) << r.out;
    for (const char* phase : {"host", "pcie", "decision", "sample", "forward", "backward", "loss",
                              "weight_update", "target_sync", "all, busy", "elapsed"}) {
      const size_t next = r.out.find(std::string("\n") + phase + " ", at);
      ASSERT_NE(next, std::string::npos) << phase << "\n" << r.out;
      EXPECT_EQ(r.out.find('\n', at + 1), next) << phase << " follows the row before it";
      at = next;
    }
    std::istringstream busy_row(r.out.substr(r.out.find("\nall, busy") + 10));
    std::istringstream elapsed_row(r.out.substr(r.out.find("\nelapsed") + 8));
    double cycles = 0, busy = 0, elapsed = 0;
    busy_row >> cycles >> busy;
    elapsed_row >> elapsed;
    if (std::string(flow) == "overlapped") {
      EXPECT_LT(elapsed, busy) << r.out;
      EXPECT_NE(r.out.find("so the phases overlap)"), std::string::npos);
    } else {
      EXPECT_NEAR(elapsed, busy, 0.02) << r.out;
      EXPECT_NE(r.out.find("the phases run one after another)"), std::string::npos);
    }
  }
}

// A sweep's progress line names each running run and the step it is at.
TEST(Cli, ASweepsProgressLineShowsEachRunsStep) {
  const fs::path dir = fresh_dir("sweep_progress");
  fs::create_directories(dir);
  std::ofstream(dir / "s.yaml") << "name: progress\nenvs: [hopper]\nvariants: [td3_ori]\n"
                                   "seeds: [1]\nsteps: 1500\nout: "
                                << (dir / "runs").string()
                                << "\nset:\n  run.model: functional\n  td3.start_steps: 200\n"
                                   "  run.eval_every: 1500\n  run.eval_episodes: 1\n"
                                   "  run.progress_seconds: 0.1\n";
  const Result r = run("sweep " + (dir / "s.yaml").string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("sweep progress: 0/1 done, 1 running  hopper/td3_ori/seed1 at step "),
            std::string::npos)
      << r.err;
}

}  // namespace
}  // namespace td3sim
