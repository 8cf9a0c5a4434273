#pragma once
// What every reader of input shares: the one-line error of bad input, the limits of a YAML
// value, and the checks of text, names and paths before they reach a message or a file.

#include <cstddef>
#include <stdexcept>
#include <string>

namespace td3sim {

// Bad input. The message stays one line: control characters in it (a newline in a value) are
// written as escapes (\n), as printable() writes them.
class ConfigError : public std::runtime_error {
 public:
  explicit ConfigError(const std::string& message);
};

// The deepest nesting of maps and lists a YAML file or value may have, and the most values it
// may hold (each use of an alias counted).
constexpr int kMaxYamlDepth = 64;
constexpr size_t kMaxYamlValues = 100000;

// `text` fit for a one-line message: control characters and Unicode line separators escaped
// (\n, \t, \x01, \u0085, \u2028), and cut to its first `max_bytes` bytes followed by "..."
// when longer.
std::string printable(const std::string& text, size_t max_bytes = 80);

// Why `name` cannot name a sweep, DSE or calibration (it becomes a file name and a Slurm job
// name): "" when it can.
std::string name_problem(const std::string& name);

// Why the filesystem would refuse `path` ("file name longer than 255 bytes", "path longer than
// 4095 bytes", "contains a NUL byte"), or "" when it would not; checked before any file access so
// that a bad name is bad input, not an internal error.
std::string path_problem(const std::string& path);

}  // namespace td3sim
