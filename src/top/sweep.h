#pragma once
// `td3sim sweep FILE --jobs N`: every (environment, variant, seed) of a sweep file as one
// `td3sim run` in <out>/<env>/<variant>/seed<k>, N at a time, each a child process of this
// binary. Resumable: a run whose summary.json reached the budget (the steps, or the episodes when
// the file gives them) is skipped, one with a checkpoint resumes from it (bit for bit), any other
// starts afresh; one whose directory another process holds (its lock) is left to it. One progress
// line for the whole sweep; each run's own output goes to <out>/logs/<env>_<variant>_seed<k>.log.
// SIGINT or SIGTERM stops the children at their next step (they checkpoint); rerunning continues.

#include <atomic>
#include <string>

#include "top/config.h"

namespace td3sim {

struct SweepResult {
  int done = 0, skipped = 0, failed = 0, stopped = 0;
  int busy = 0;  // runs left alone because another process holds their run directory
};

// `binary`: the td3sim executable to run the children with.
SweepResult run_sweep(const SweepConfig& sweep, int jobs, const std::string& binary,
                      const std::atomic<bool>& stop);

}  // namespace td3sim
