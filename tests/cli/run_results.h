#pragma once
// Comparing what two `td3sim run`s left in their run directories.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

namespace td3sim::testing_support {

// What the shell command `cmd` printed on stdout, and its exit code in `code`.
inline std::string output(const std::string& cmd, int* code) {
  FILE* pipe = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  for (size_t n; (n = fread(buf, 1, sizeof buf, pipe)) > 0;) out.append(buf, n);
  const int status = pclose(pipe);
  *code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return out;
}

// The exit code of the shell command `cmd`.
inline int shell(const std::string& cmd) {
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// The stdout of `td3sim --log-level warn ARGS` (stderr dropped), and its exit code in `code`.
inline std::string capture(const std::string& args, int* code) {
  return output(std::string(TD3SIM_BINARY) + " --log-level warn " + args + " 2>/dev/null", code);
}

// An empty path under the test's temporary directory: TempDir()/<name>, removed if it exists.
inline std::filesystem::path fresh_path(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::path(testing::TempDir()) / name;
  std::filesystem::remove_all(dir);
  return dir;
}

inline std::string read(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

// What the learning left must be equal: metrics, evaluations, every checkpointed array, the
// checkpoint's manifest and the summary. `same_model`: both ran the SystemC model, so cycles.csv
// and the accelerator's counters must agree too; otherwise those (which only one run has) are left
// out.
inline void expect_same_results(const std::filesystem::path& a, const std::filesystem::path& b,
                                bool same_model = true) {
  for (const char* f : {"metrics.csv", "eval.csv"}) EXPECT_EQ(read(a / f), read(b / f)) << f;
  if (same_model) {
    EXPECT_TRUE(std::filesystem::exists(a / "cycles.csv")) << "the SystemC model's run";
    EXPECT_EQ(read(a / "cycles.csv"), read(b / "cycles.csv"));
  }
  int compared = 0;
  for (const auto& e : std::filesystem::directory_iterator(a / "checkpoint")) {
    const std::string name = e.path().filename().string();
    if (name == "manifest.json") continue;
    EXPECT_EQ(read(e.path()), read(b / "checkpoint" / name)) << name;
    ++compared;
  }
  EXPECT_GT(compared, 40);
  auto manifest = [&](const std::filesystem::path& p) {
    nlohmann::json m = nlohmann::json::parse(read(p / "checkpoint" / "manifest.json"));
    if (!same_model) {  // what only the SystemC model's run has, and the checksum over it
      m["state"].erase("accelerator");
      m["state"].erase("cycles_rows");
      m.erase("checksum");
    }
    return m;
  };
  EXPECT_EQ(manifest(a), manifest(b));
  // summary.json, but for the session's own wall time and rate (and the accelerator's figures,
  // which only the SystemC model's run has).
  auto summary = [&](const std::filesystem::path& p) {
    nlohmann::json s = nlohmann::json::parse(read(p / "summary.json"));
    s.erase("wall_seconds_this_session");
    s.erase("steps_per_second_this_session");
    if (!same_model) s.erase("accelerator"), s.erase("model");
    return s;
  };
  EXPECT_EQ(summary(a), summary(b));
  if (same_model) {
    EXPECT_TRUE(summary(a).contains("accelerator"));
  }
}

}  // namespace td3sim::testing_support
