#include "io/run_dir.h"

#include <filesystem>
#include <map>
#include <sstream>
#include <system_error>

namespace td3sim {

namespace fs = std::filesystem;

namespace {

// Whether `dir` holds anything but a lock file left by an earlier process.
bool holds_results(const fs::path& dir) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (e.path().filename() != ".lock") return true;
  }
  return false;
}

// The keys of a to_yaml() text, one per line, dotted ("td3.hidden"), with the line's value.
std::vector<std::pair<std::string, std::string>> flatten(const std::string& yaml) {
  std::vector<std::pair<std::string, std::string>> keys;
  std::vector<std::string> path;  // the key at each indentation level (two spaces)
  std::istringstream in(yaml);
  for (std::string line; std::getline(in, line);) {
    const size_t indent = line.find_first_not_of(' ');
    if (indent == std::string::npos || line[indent] == '#') continue;
    const size_t colon = line.find(':', indent);
    if (colon == std::string::npos) continue;
    path.resize(indent / 2);
    path.push_back(line.substr(indent, colon - indent));
    std::string key;
    for (const std::string& p : path) key += (key.empty() ? "" : ".") + p;
    keys.push_back({key, line.substr(colon + 1)});
  }
  return keys;
}

bool may_change(const std::string& key) {
  for (const std::string& k : keys_a_resume_may_change()) {
    if (key == k || (k.back() == '*' && key.rfind(k.substr(0, k.size() - 1), 0) == 0)) {
      return true;
    }
  }
  return false;
}

}  // namespace

RunDir prepare_run_dir(const Config& config, const std::string& command, bool force) {
  const std::string dir = !config.out_dir.empty() ? config.out_dir
                                                  : "runs/" + command + "_" + config.env.name +
                                                        "_seed" + std::to_string(config.seed);
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) {
    throw ConfigError("out_dir: '" + dir + "' exists and is not a directory");
  }
  if (fs::is_directory(dir, ec) && holds_results(dir) && !force) {
    throw ConfigError("out_dir: '" + dir +
                      "' already holds results (allowed: a new or empty directory, or --force "
                      "to overwrite)");
  }
  fs::create_directories(dir, ec);
  if (ec) throw ConfigError("out_dir: cannot create '" + dir + "': " + ec.message());
  RunDir run{dir, std::make_unique<RunDirLock>(dir)};
  write_file_atomic((fs::path(dir) / "config.yaml").string(), to_yaml(config));
  return run;
}

const std::vector<std::string>& keys_a_resume_may_change() {
  static const std::vector<std::string> keys = {"out_dir",
                                                "run.model",
                                                "run.steps",
                                                "run.episodes",
                                                "run.checkpoint_every",
                                                "run.progress_seconds",
                                                "trace.*"};
  return keys;
}

void check_resume_config(const Config& stored, const Config& resumed) {
  std::map<std::string, std::string> before;
  for (auto& [key, value] : flatten(to_yaml(stored))) before[key] = value;
  for (const auto& [key, value] : flatten(to_yaml(resumed))) {
    const auto it = before.find(key);
    const std::string was = it == before.end() ? " nothing" : it->second;
    if (was == value || may_change(key)) continue;
    std::string allowed;
    for (const std::string& k : keys_a_resume_may_change()) {
      allowed += (allowed.empty() ? "" : ", ") + k;
    }
    throw ConfigError("--resume: " + key + " cannot change on resume (the run has" + was +
                      ", this command gives" + value + "; allowed to change: " + allowed + ")");
  }
}

}  // namespace td3sim
