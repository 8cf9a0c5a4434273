#pragma once
// `td3sim sweep FILE`: every (environment, variant, seed) of a sweep file as one `td3sim run` in
// <out>/<env>/<variant>/seed<k>, each a child process of this binary. The runs, their order and
// their state are defined here once, for every backend: the local one (N runs at a time on this
// machine), a shard of them (`--shard K/N`, for any launcher), and Slurm's array tasks
// (experiments/slurm.h), which run their share of the runs through the same run_sweep.
//
// Resumable: a run whose summary.json reached the budget (the steps, or the episodes when the
// file gives them) is skipped, one with a checkpoint resumes from it (bit for bit), any other
// starts afresh; one whose directory another process holds (its lock) is left to it. One progress
// line for the whole sweep; each run's own output goes to <out>/logs/<env>_<variant>_seed<k>.log,
// and how its last attempt ended to <out>/logs/<env>_<variant>_seed<k>.exit. SIGINT or SIGTERM
// stops the children at their next step (they checkpoint); rerunning continues.

#include <atomic>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "config/config.h"

namespace td3sim {

// One run of a sweep.
struct SweepRun {
  std::string env, variant;
  uint64_t seed = 0;
  std::string dir;            // <out>/<env>/<variant>/seed<k>
  std::string log;            // <out>/logs/<env>_<variant>_seed<k>.log
  std::string exit;           // <out>/logs/<env>_<variant>_seed<k>.exit: how the last attempt ended
  std::string label() const;  // "<env>/<variant>/seed<k>"
};

// Every run of the sweep, seeds outermost: a sweep stopped part way has every (env, variant) cell
// at the same number of seeds, give or take one, so its partial tables compare like with like.
std::vector<SweepRun> sweep_runs(const SweepConfig& sweep);

// `--shard K/N`: the runs whose position in sweep_runs is K-1 modulo N. A plain, deterministic
// partition of the whole sweep (finished runs included, so it never shifts): shards 1..N together
// hold every run once, and dealing them round-robin spreads the slow variants over the shards.
struct Shard {
  int index = 1, count = 1;  // K and N, 1 <= K <= N
};
Shard parse_shard(const std::string& text);  // "K/N"; ConfigError naming what is allowed
std::vector<SweepRun> shard_of(const std::vector<SweepRun>& runs, Shard shard);

// Whether a run has spent the sweep's budget: its summary.json (written when a run finishes or
// stops) reached the steps, or the episodes when the sweep gives them.
bool run_finished(const SweepConfig& sweep, const SweepRun& run);

// A checksum of everything that decides a sweep's runs and their results (name, envs, variants,
// seeds, budget, base config, settings, out): a Slurm manifest records it, and an array task
// refuses a sweep file that no longer matches the manifest it was submitted with.
uint64_t sweep_digest(const SweepConfig& sweep);

struct SweepResult {
  int done = 0, skipped = 0, failed = 0, stopped = 0;
  int busy = 0;  // runs left alone because another process holds their run directory
};

// Runs `runs` of `sweep`, `jobs` at a time, as children of `binary` (the td3sim executable).
// `stop` (set by a signal handler) stops the children at their next step.
SweepResult run_sweep(const SweepConfig& sweep, const std::vector<SweepRun>& runs, int jobs,
                      const std::string& binary, const std::atomic<bool>& stop);

// What the run directories and logs say of a run now (the Slurm backend adds its queue's view).
enum class RunState {
  kDone,     // reached the budget
  kRunning,  // its directory is locked by a live process
  kFailed,   // its last attempt exited with an error (see its log)
  kStopped,  // cut short with a checkpoint: the next attempt resumes it
  kPending,  // not started
};
const char* to_string(RunState state);

// "N/M" of the last progress line in a run's log ("step N/M ..."), or "": read from its last
// 4 KiB, so a long run's log costs the same to look at each second.
std::string run_progress(const SweepRun& run);
RunState run_state(const SweepConfig& sweep, const SweepRun& run);

// The exit code its .exit record gives for a run's last attempt; nullopt when there is none (or
// it cannot be read).
std::optional<int> last_exit_code(const SweepRun& run);

}  // namespace td3sim
