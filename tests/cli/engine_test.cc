// `td3sim estimate --engine plain` times the same units and schedule as the SystemC model with no
// kernel (accelerator/engine.h) and gives its whole report exactly: every cycle by stage and
// unit, FIPS, resources and power, on every shipped design × robot, on 200 random designs (both
// flows, both weight updates, every split, buffer ports, host steps, batches and variants), and
// with the golden agent learning. tests/accelerator/engine_test.cc holds its overlap with the host
// to closed forms.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "cli/run_results.h"
#include "cli/shipped_designs.h"

namespace td3sim {
namespace {

using json = nlohmann::json;

json estimate(const std::string& args) {
  int code = -1;
  const std::string out = testing_support::capture("estimate --json " + args, &code);
  EXPECT_EQ(code, 0) << args << "\n" << out;
  return code == 0 ? json::parse(out) : json::object();
}

// The two engines' reports of `args`, equal but for the engine's name.
void expect_same_report(const std::string& args) {
  json systemc = estimate(args + " --engine systemc");
  json plain = estimate(args + " --engine plain");
  ASSERT_TRUE(systemc.contains("fips") && plain.contains("fips")) << args;
  EXPECT_EQ(systemc["engine"], "systemc");
  EXPECT_EQ(plain["engine"], "plain");
  systemc.erase("engine");
  plain.erase("engine");
  for (const auto& [key, value] : systemc.items()) {
    EXPECT_EQ(plain[key], value) << args << ": " << key;
  }
  EXPECT_EQ(plain.size(), systemc.size()) << args;
}

using testing_support::kRobots;
using testing_support::kShippedDesigns;

TEST(PlainEngine, GivesTheSystemcModelsReportOnEveryShippedDesign) {
  for (const char* design : kShippedDesigns) {
    for (const char* robot : kRobots) {
      expect_same_report(std::string("--timing-only -n 6 --env ") + robot + " " + design);
    }
  }
}

TEST(PlainEngine, GivesTheSystemcModelsReportOnRandomDesigns) {
  std::mt19937_64 rng(26);
  auto pick = [&rng](const std::vector<std::string>& from) {
    return from[std::uniform_int_distribution<size_t>(0, from.size() - 1)(rng)];
  };
  int overlapped = 0, heads = 0;
  for (int d = 0; d < 200; ++d) {
    const std::string split = pick({"batch", "output", "tiles", "heads"});
    const std::string flow = pick({"sequential", "overlapped"});
    const bool pipelined = pick({"0", "1"}) == "1";
    std::string args =
        "--timing-only -n " + pick({"2", "3", "5", "8"}) + " --env " +
        pick({"hopper", "half_cheetah", "walker2d", "ant"}) + " --hw " +
        pick({"literal", "u50/td3_ori", "u50/ts1", "u50/bfp24", "u50/bfp12", "u50/td3lite"}) +
        " --variant " +
        pick({"td3_ori", "ts1", "bfp24", "bfp16", "bfp12", "bfp10", "bfp12_ts1", "bfp12_ts2",
              "bfp12_hs1_256"});
    const std::vector<std::pair<std::string, std::string>> sets = {
        {"hw.array.rows", pick({"4", "8", "16", "32", "64"})},
        {"hw.array.cols", pick({"4", "8", "16", "32", "64"})},
        {"hw.array.count",
         split == "heads" ? pick({"2", "4", "16"}) : pick({"1", "2", "3", "8", "32"})},
        {"hw.array.split", split},
        {"hw.array.double_buffer", pipelined ? "true" : pick({"true", "false"})},
        {"hw.array.pipelined_folds", pipelined ? "true" : "false"},
        {"hw.array.broadcast", pick({"true", "false"})},
        {"hw.flow", flow},
        {"hw.weight_update", pick({"after_backprop", "layerwise"})},
        {"hw.intermediate_buffer.ports", pick({"2", "8", "32", "144"})},
        {"hw.gradient_buffer.ports", pick({"2", "8", "64"})},
        {"hw.converter.elements_per_cycle", pick({"8", "32", "128"})},
        {"hw.wuu.lanes", pick({"1", "4", "72"})},
        {"hw.hbm.channels", pick({"1", "8", "32"})},
        {"hw.pcie.lanes", pick({"1", "4", "16"})},
        {"env.host_step_us", pick({"0", "5", "17", "63", "150", "400"})},
        {"td3.batch_size", pick({"16", "64", "100", "256"})},
    };
    for (const auto& [key, value] : sets) args += " --set " + key + "=" + value;
    SCOPED_TRACE("design " + std::to_string(d));
    expect_same_report(args);
    overlapped += flow == "overlapped";
    heads += split == "heads";
  }
  EXPECT_GT(overlapped, 60) << "both flows are covered";
  EXPECT_GT(heads, 30) << "the split heads are covered";
}

TEST(PlainEngine, TimesTheGoldenAgentLearningAsTheSystemcModelDoes) {
  for (const char* design : {"--hw literal", "--hw u50/td3lite --variant bfp12_ts1"}) {
    expect_same_report(std::string("-n 10 --cpu-iterations 0 --env walker2d ") + design);
  }
}

TEST(PlainEngine, RefusesATraceItCannotKeep) {
  int code = -1;
  const std::string out = testing_support::output(std::string(TD3SIM_BINARY) +
                                                      " estimate --timing-only --engine plain"
                                                      " --set trace.enabled=true 2>&1",
                                                  &code);
  EXPECT_EQ(code, 2);
  EXPECT_NE(out.find("--engine plain: trace.enabled needs the SystemC kernel"), std::string::npos)
      << out;
  testing_support::capture("estimate --timing-only --engine fast", &code);
  EXPECT_EQ(code, 2);
}

// FIPS and power are the steady state's (docs/accelerator.md, FIPS): whole policy periods after
// the pipeline's fill, without the final drain. Any -n from policy_delay + 1 up gives the same
// figures, in both flows and at a policy delay of 3; below it, the report says it is not steady.
TEST(Estimate, FipsAndPowerAreTheSteadyStateForAnyIterationCount) {
  struct Case {
    std::string set;
    int period;
  };
  for (const Case& c : {Case{"hw.flow=overlapped", 2}, Case{"hw.flow=sequential", 2},
                        Case{"hw.flow=overlapped td3.policy_delay=3", 3}}) {
    const std::string args = "--engine plain --timing-only --env walker2d --set " + c.set;
    const json shortest = estimate(args + " -n " + std::to_string(c.period + 1));
    ASSERT_TRUE(shortest.contains("fips")) << c.set;
    EXPECT_TRUE(shortest["fips_window"]["steady"].get<bool>()) << c.set;
    EXPECT_EQ(shortest["fips_window"]["iterations"], c.period) << c.set;
    EXPECT_EQ(shortest["fips_window"]["left_out"], 1) << c.set;
    for (int n : {8, 100}) {
      const json r = estimate(args + " -n " + std::to_string(n));
      ASSERT_TRUE(r.contains("fips")) << c.set;
      // The first iteration, and the period left incomplete by the end.
      const int left_out = 1 + (n - 1) % c.period;
      EXPECT_EQ(r["fips_window"]["left_out"], left_out) << c.set << " -n " << n;
      EXPECT_EQ(r["fips_window"]["iterations"], n - left_out) << c.set << " -n " << n;
      EXPECT_NEAR(r["fips"].get<double>(), shortest["fips"].get<double>(),
                  1e-9 * shortest["fips"].get<double>())
          << c.set << " -n " << n;
      EXPECT_NEAR(r["power"]["total_w"].get<double>(), shortest["power"]["total_w"].get<double>(),
                  1e-9)
          << c.set << " -n " << n;
      EXPECT_NEAR(r["seconds_per_iteration"].get<double>() * r["fips"].get<double>(), 1.0, 1e-12);
    }
    // -n policy_delay leaves less than a period after the first: FIPS is over every iteration.
    const json two = estimate(args + " -n " + std::to_string(c.period));
    EXPECT_FALSE(two["fips_window"]["steady"].get<bool>()) << c.set;
    EXPECT_EQ(two["fips_window"]["iterations"], c.period) << c.set;
  }
  // The overlapped flow's fill and drain are real: counted in, they would move FIPS with -n.
  const json two = estimate("--engine plain --timing-only --env walker2d -n 2");
  const json many = estimate("--engine plain --timing-only --env walker2d -n 100");
  EXPECT_GT(std::abs(two["fips"].get<double>() / many["fips"].get<double>() - 1), 1e-3);
  int code = -1;
  const std::string out = testing_support::output(
      std::string(TD3SIM_BINARY) + " estimate --engine plain --timing-only -n 2 2>&1", &code);
  EXPECT_EQ(code, 0);
  EXPECT_NE(out.find("-n 2 holds no steady period"), std::string::npos) << out;
  EXPECT_NE(out.find("give -n 3 or more"), std::string::npos) << out;
}

}  // namespace
}  // namespace td3sim
