#pragma once
// Running the td3sim binary in end-to-end tests: its exit code, stdout and stderr, and the check
// that bad input is refused with exit code 2 and one line on stderr.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

namespace td3sim::cli {

struct Result {
  int code;
  std::string out;  // stdout
  std::string err;  // stderr
};

// `td3sim ARGS` through the shell (ARGS is shell text).
inline Result run(const std::string& args) {
  // ctest runs tests in parallel: one stderr file per test.
  const std::string err_file = testing::TempDir() + "cli_stderr_" +
                               testing::UnitTest::GetInstance()->current_test_info()->name();
  const std::string cmd = std::string(TD3SIM_BINARY) + " " + args + " 2>" + err_file;
  Result r;
  FILE* pipe = popen(cmd.c_str(), "r");
  std::array<char, 4096> buf;
  for (size_t n; (n = fread(buf.data(), 1, buf.size(), pipe)) > 0;) r.out.append(buf.data(), n);
  const int status = pclose(pipe);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream in(err_file);
  r.err.assign(std::istreambuf_iterator<char>(in), {});
  return r;
}

inline std::string read(const std::filesystem::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), {}};
}

// An empty directory for one test, under the test temp dir.
inline std::filesystem::path fresh_dir(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::path(testing::TempDir()) / ("cli_" + name);
  std::filesystem::remove_all(dir);
  return dir;
}

// A bad-input run: exit code 2 and exactly one line on stderr that contains `needle`.
inline void expect_refused(const std::string& args, const std::string& needle) {
  const Result r = run(args);
  EXPECT_EQ(r.code, 2) << args << "\n" << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << "stderr: " << r.err;
}

}  // namespace td3sim::cli
