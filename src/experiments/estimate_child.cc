#include "experiments/estimate_child.h"

#include <sys/wait.h>

#include <cstdio>
#include <stdexcept>

#include "config/config.h"

namespace td3sim {

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

namespace {

// A child td3sim's one line, without its own "td3sim: error: " (the message is ours now).
std::string child_line(const std::string& out) {
  std::string line = out.substr(0, out.find('\n'));
  for (const char* prefix : {"td3sim: error: ", "td3sim: internal error: "}) {
    if (line.rfind(prefix, 0) == 0) line.erase(0, std::string(prefix).size());
  }
  return line;
}

}  // namespace

std::string run_child(const std::string& cmd, const std::string& what, int* exit_code) {
  FILE* pipe = popen((cmd + " 2>&1").c_str(), "r");
  std::string out;
  char buf[4096];
  for (size_t n; pipe && (n = fread(buf, 1, sizeof buf, pipe)) > 0;) out.append(buf, n);
  const int status = pipe ? pclose(pipe) : -1;
  if (exit_code != nullptr) {
    *exit_code = status >= 0 && WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return out;
  }
  if (status != 0) throw ConfigError(what + ": " + child_line(out));
  return out;
}

nlohmann::json estimate_in_child(const std::string& binary, const std::string& args,
                                 const std::string& what) {
  int code = 0;
  const std::string out =
      run_child(shell_quote(binary) + " --log-level error estimate --json " + args, what, &code);
  // Bad input in the child (exit 2) is bad input here; anything else stays an internal error.
  if (code == 2) throw ConfigError(what + ": " + child_line(out));
  if (code != 0) throw std::runtime_error(what + ": " + child_line(out));
  return nlohmann::json::parse(out);
}

}  // namespace td3sim
