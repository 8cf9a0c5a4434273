#pragma once
// Child processes for dse and report: `td3sim estimate --json` (SystemC elaborates once per
// process, so the commands that estimate many designs run one child per design), and any other
// command whose output they read (report's PyTorch peer).

#include <nlohmann/json.hpp>
#include <string>

namespace td3sim {

// `s` as one single-quoted shell word.
std::string shell_quote(const std::string& s);

// Runs the shell command `cmd` (stderr folded into stdout) and returns what it printed. Throws
// ConfigError "<what>: <the first line it printed>" when it exits non-zero; with `exit_code`,
// throws nothing and sets it (-1: killed by a signal).
std::string run_child(const std::string& cmd, const std::string& what, int* exit_code = nullptr);

// Runs `binary --log-level error estimate --json <args>` (args already quoted) and returns its
// report. Throws "<what>: <the first line it printed>": ConfigError when the child refused its
// input (exit 2), std::runtime_error when it failed otherwise.
nlohmann::json estimate_in_child(const std::string& binary, const std::string& args,
                                 const std::string& what);

}  // namespace td3sim
