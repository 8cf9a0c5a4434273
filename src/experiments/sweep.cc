#include "experiments/sweep.h"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>
#include <vector>

#include "io/checkpoint.h"
#include "io/files.h"

namespace td3sim {

namespace fs = std::filesystem;

namespace {

std::vector<std::string> arguments(const SweepConfig& s, const SweepRun& t) {
  std::vector<std::string> a = {"td3sim", "--log-level", "warn", "run"};
  const std::string steps = std::to_string(s.steps);
  const std::string episodes = "run.episodes=" + std::to_string(s.episodes);
  if (has_checkpoint(t.dir)) {
    a.insert(a.end(), {"--resume", t.dir, "--steps", steps, "--set", episodes});
    return a;
  }
  if (!s.config.empty()) a.insert(a.end(), {"--config", s.config});
  a.insert(a.end(), {"--env", t.env, "--variant", t.variant, "--seed", std::to_string(t.seed),
                     "--steps", steps, "--set", episodes, "--out", t.dir, "--force"});
  for (const auto& [key, value] : s.set) a.insert(a.end(), {"--set", key + "=" + value});
  return a;
}

// Starts td3sim with `args`, its output appended to `log`, holding `lock` (the run's).
pid_t launch(const std::string& binary, const std::vector<std::string>& args, const fs::path& log,
             const RunDirLock& lock) {
  const pid_t pid = fork();
  if (pid != 0) return pid;
  lock.pass_to_child();
  FILE* out = std::fopen(log.c_str(), "a");
  if (out) {
    dup2(fileno(out), STDOUT_FILENO);
    dup2(fileno(out), STDERR_FILENO);
  }
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  execv(binary.c_str(), argv.data());
  std::perror("td3sim sweep: exec");
  _exit(127);
}

// How a run's attempt ended, beside its log: {"exit": code, "host": ..., "slurm_task": ...}.
void record_exit(const SweepRun& t, int code) {
  nlohmann::json j = {{"exit", code}};
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) == 0) j["host"] = host;
  const char* job = std::getenv("SLURM_ARRAY_JOB_ID");
  const char* task = std::getenv("SLURM_ARRAY_TASK_ID");
  if (job && task) j["slurm_task"] = std::string(job) + "_" + task;
  write_file_atomic(t.exit, j.dump() + "\n");
}

}  // namespace

std::string SweepRun::label() const {
  return env + "/" + variant + "/seed" + std::to_string(seed);
}

std::vector<SweepRun> sweep_runs(const SweepConfig& sweep) {
  const fs::path out(sweep.out);
  std::vector<SweepRun> runs;
  for (uint64_t seed : sweep.seeds) {
    for (const std::string& env : sweep.envs) {
      for (const std::string& variant : sweep.variants) {
        const std::string name = env + "_" + variant + "_seed" + std::to_string(seed);
        runs.push_back({env, variant, seed,
                        (out / env / variant / ("seed" + std::to_string(seed))).string(),
                        (out / "logs" / (name + ".log")).string(),
                        (out / "logs" / (name + ".exit")).string()});
      }
    }
  }
  return runs;
}

Shard parse_shard(const std::string& text) {
  const std::string allowed = " (allowed: K/N with 1 <= K <= N <= 100000, e.g. 2/8)";
  const size_t slash = text.find('/');
  auto number = [&](const std::string& part) {
    if (part.empty() || part.size() > 6 ||
        part.find_first_not_of("0123456789") != std::string::npos) {
      throw ConfigError("--shard " + text + ": not K/N" + allowed);
    }
    return std::stoi(part);
  };
  if (slash == std::string::npos) throw ConfigError("--shard " + text + ": not K/N" + allowed);
  const Shard s{number(text.substr(0, slash)), number(text.substr(slash + 1))};
  if (s.count < 1 || s.count > 100000 || s.index < 1 || s.index > s.count) {
    throw ConfigError("--shard " + text + ": out of range" + allowed);
  }
  return s;
}

std::vector<SweepRun> shard_of(const std::vector<SweepRun>& runs, Shard shard) {
  std::vector<SweepRun> mine;
  for (size_t i = 0; i < runs.size(); ++i) {
    if (static_cast<int>(i % static_cast<size_t>(shard.count)) == shard.index - 1) {
      mine.push_back(runs[i]);
    }
  }
  return mine;
}

bool run_finished(const SweepConfig& sweep, const SweepRun& run) {
  const auto text = read_if_regular((fs::path(run.dir) / "summary.json").string());
  if (!text) return false;
  // A summary cut short, damaged or of another form: not finished (the run is redone).
  const nlohmann::json j = nlohmann::json::parse(*text, nullptr, false);
  const auto count = [&](const char* key) {
    return j.is_object() && j.contains(key) && j[key].is_number_integer() ? j[key].get<int64_t>()
                                                                          : int64_t{-1};
  };
  return count("steps") >= sweep.steps ||
         (sweep.episodes > 0 && count("episodes") >= sweep.episodes);
}

uint64_t sweep_digest(const SweepConfig& s) {
  nlohmann::json j = {{"name", s.name},     {"envs", s.envs},   {"variants", s.variants},
                      {"seeds", s.seeds},   {"steps", s.steps}, {"episodes", s.episodes},
                      {"config", s.config}, {"out", s.out}};
  for (const auto& [key, value] : s.set) j["set"].push_back({key, value});
  return fnv1a64(j.dump());
}

std::string run_progress(const SweepRun& run) {
  std::istringstream in(read_if_regular(run.log, 4096).value_or(""));
  std::string line, last;
  while (std::getline(in, line)) {
    const size_t at = line.rfind("step ");
    if (at != std::string::npos) last = line.substr(at + 5, line.find(' ', at + 5) - at - 5);
  }
  return last;
}

const char* to_string(RunState state) {
  switch (state) {
    case RunState::kDone:
      return "done";
    case RunState::kRunning:
      return "running";
    case RunState::kFailed:
      return "failed";
    case RunState::kStopped:
      return "stopped";
    case RunState::kPending:
      return "pending";
  }
  return "?";
}

std::optional<int> last_exit_code(const SweepRun& run) {
  const auto text = read_if_regular(run.exit);
  if (!text) return std::nullopt;
  const nlohmann::json j = nlohmann::json::parse(*text, nullptr, false);  // discarded if not JSON
  if (j.is_object() && j.contains("exit") && j["exit"].is_number_integer()) {
    const int64_t code = j["exit"].get<int64_t>();
    if (code >= -255 && code <= 255) return static_cast<int>(code);
  }
  return std::nullopt;
}

RunState run_state(const SweepConfig& sweep, const SweepRun& run) {
  if (run_finished(sweep, run)) return RunState::kDone;
  if (RunDirLock::holder(run.dir) != 0) return RunState::kRunning;
  const bool has_record = fs::exists(run.exit);
  const std::optional<int> code = last_exit_code(run);
  // A record that cannot be read was cut short: its attempt did not end cleanly.
  if (has_record && (!code || (*code != 0 && *code != 130))) return RunState::kFailed;
  return has_checkpoint(run.dir) ? RunState::kStopped : RunState::kPending;
}

SweepResult run_sweep(const SweepConfig& sweep, const std::vector<SweepRun>& runs, int jobs,
                      const std::string& binary, const std::atomic<bool>& stop) {
  fs::create_directories(fs::path(sweep.out) / "logs");
  std::vector<SweepRun> queue;
  SweepResult result;
  for (const SweepRun& t : runs) {
    if (run_finished(sweep, t)) {
      ++result.skipped;
    } else if (const pid_t holder = RunDirLock::holder(t.dir); holder != 0) {
      // Still written by another process (a child of a sweep killed with -9, say, or another
      // shard's): its lock would refuse a second writer, so leave it to that process.
      ++result.busy;
      std::fprintf(stderr, "sweep: %s is in use by another process%s; skipped\n", t.label().c_str(),
                   holder > 0 ? (" (pid " + std::to_string(holder) + ")").c_str() : "");
    } else {
      queue.push_back(t);
    }
  }
  const size_t total = queue.size();
  std::map<pid_t, SweepRun> running;
  size_t next = 0;
  bool forwarded = false;
  const bool tty = isatty(STDERR_FILENO);
  auto last_show = std::chrono::steady_clock::now() - std::chrono::seconds(10);
  while (next < total || !running.empty()) {
    if (stop && !forwarded) {
      for (const auto& [pid, task] : running) kill(pid, SIGINT);
      forwarded = true;
    }
    while (!stop && next < total && static_cast<int>(running.size()) < jobs) {
      const SweepRun& t = queue[next++];
      // The run's lock, taken here and handed to its process: another sweep of the same file
      // that got there first keeps the run, and this one leaves it to that one.
      std::unique_ptr<RunDirLock> lock;
      try {
        fs::create_directories(t.dir);
        lock = std::make_unique<RunDirLock>(t.dir);
      } catch (const RunDirInUse&) {
        ++result.busy;
        std::fprintf(stderr, "%ssweep: %s is in use by another process; skipped\n", tty ? "\n" : "",
                     t.label().c_str());
        continue;
      } catch (const std::exception& e) {  // a directory or lock file that cannot be made
        ++result.failed;
        std::fprintf(stderr, "%ssweep: %s failed: %s\n", tty ? "\n" : "", t.label().c_str(),
                     printable(e.what(), 300).c_str());
        continue;
      }
      if (run_finished(sweep, t)) {  // by the other sweep, since the queue was made
        ++result.skipped;
        continue;
      }
      running[launch(binary, arguments(sweep, t), t.log, *lock)] = t;
    }
    if (stop && next < total) next = total;  // queued runs stay for the next sweep
    int status = 0;
    const pid_t pid = waitpid(-1, &status, WNOHANG);
    if (pid > 0 && running.count(pid)) {
      const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      const SweepRun t = running[pid];
      running.erase(pid);
      record_exit(t, code);
      if (code == 0) {
        ++result.done;
      } else if (code == 130) {
        ++result.stopped;
      } else {
        ++result.failed;
        std::fprintf(stderr, "%ssweep: %s failed (exit %d); see %s\n", tty ? "\n" : "",
                     t.label().c_str(), code, t.log.c_str());
      }
      continue;
    }
    const auto now = std::chrono::steady_clock::now();
    if (now - last_show >= std::chrono::seconds(1)) {
      last_show = now;
      std::string line = "sweep " + sweep.name + ": " +
                         std::to_string(result.done + result.skipped) + "/" +
                         std::to_string(total + result.skipped) + " done, " +
                         std::to_string(running.size()) + " running";
      for (const auto& [p, t] : running) {
        const std::string step = run_progress(t);
        line += "  " + t.label() + (step.empty() ? " starting" : " at step " + step);
      }
      std::fprintf(stderr, "%s%s%s", tty ? "\r" : "", line.c_str(), tty ? "   " : "\n");
      std::fflush(stderr);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  if (tty) std::fputc('\n', stderr);
  return result;
}

}  // namespace td3sim
