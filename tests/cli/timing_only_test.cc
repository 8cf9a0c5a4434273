// `td3sim estimate --timing-only` times the programs td3/program.h derives from the config, with no
// training math and no MuJoCo, and gives exactly what the full model gives (the golden agent
// learning, MuJoCo stepping): every cycle by stage and unit, FIPS, resources and power, on every
// shipped design and robot, through both kinds of training iteration.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "cli/run_results.h"
#include "cli/shipped_designs.h"

namespace td3sim {
namespace {

using json = nlohmann::json;

json estimate(const std::string& args) {
  int code = -1;
  const std::string out = testing_support::capture("estimate --json -n 6 " + args, &code);
  EXPECT_EQ(code, 0) << args << "\n" << out;
  return code == 0 ? json::parse(out) : json::object();
}

using testing_support::kRobots;
using testing_support::kShippedDesigns;

TEST(TimingOnly, GivesTheFullModelsCyclesFipsResourcesAndPowerOnEveryShippedDesign) {
  for (const char* design : kShippedDesigns) {
    for (const char* robot : kRobots) {
      const std::string args = std::string("--env ") + robot + " " + design;
      json full = estimate(args + " --cpu-iterations 0");
      json timing = estimate(args + " --timing-only");
      ASSERT_TRUE(full.contains("fips") && timing.contains("fips")) << args;
      EXPECT_FALSE(full["timing_only"].get<bool>());
      EXPECT_TRUE(timing["timing_only"].get<bool>());
      EXPECT_GT(full["fips"].get<double>(), 0.0) << args;
      EXPECT_GT(full["units"]["wuu"]["busy"].get<double>(), 0.0) << args;
      full.erase("timing_only");
      timing.erase("timing_only");
      for (const auto& [key, value] : full.items()) {
        EXPECT_EQ(timing[key], value) << args << ": " << key;
      }
      EXPECT_EQ(timing.size(), full.size()) << args;
    }
  }
}

TEST(TimingOnly, RefusesWhatItCannotTime) {
  int code = -1;
  testing_support::capture("estimate --timing-only --set hw.host.step_time=measured", &code);
  EXPECT_EQ(code, 2);
  testing_support::capture("estimate --timing-only --cpu-iterations 5", &code);
  EXPECT_EQ(code, 2);
}

}  // namespace
}  // namespace td3sim
