#pragma once
// The Slurm backend of `td3sim sweep`: a sweep's unfinished runs as one array job
// (`sbatch --array`), each array task running its share of the runs with the same run_sweep as
// the local backend (experiments/sweep.h), so the results do not depend on the backend.
//
// A submission writes, under <out>/slurm/:
//   sweep-<n>.sbatch     the batch script (#SBATCH lines from the options; it execs this binary)
//   manifest-<n>.json    the sweep's digest and, for each array index, the labels of its runs
//   submission-<n>.json  the job id, when, the sbatch command and what it printed
//   logs/<job>_<index>.out  each task's stdout and stderr (appended to across requeues)
// where n counts the sweep's submissions (1, 2, ...). Each array task is
//   td3sim sweep FILE --out OUT --slurm-task <out>/slurm/manifest-<n>.json --jobs <cpus>
// which finds its runs from SLURM_ARRAY_TASK_ID, refuses a sweep file that no longer matches the
// manifest, stops its runs at SIGTERM (the time limit's warning, scancel, a requeue: they
// checkpoint) and, requeued, resumes them bit for bit.

#include <atomic>
#include <map>
#include <string>
#include <vector>

#include "config/config.h"
#include "experiments/sweep.h"

namespace td3sim {

// What `td3sim sweep --backend slurm` takes; the sbatch options of the same names.
struct SlurmOptions {
  std::string partition;     // --partition (empty: the cluster's default)
  std::string time;          // --time, in sbatch's forms (empty: the partition's default)
  std::string mem;           // --mem (empty: the cluster's default)
  int cpus_per_task = 1;     // --cpus-per-task; a task runs this many of its runs at a time
  int max_running = 0;       // --array=...%M (0: no limit)
  int runs_per_task = 1;     // runs in one array task, one after another
  int signal_lead = 120;     // --signal=B:TERM@S: the task checkpoints S seconds before its limit
  int sbatch_timeout = 120;  // seconds sbatch may take to answer (slurmctld down: it waits)
  std::vector<std::string> sbatch_args;  // passed to sbatch as they are
  bool dry_run = false;                  // print the script; write and submit nothing
};

// Submits the runs of `runs` that are not finished (or held by a live process) as one array job
// and prints its id and how to follow it. `sweep_file` and `binary` go into the script as
// absolute paths (on a cluster: a filesystem every node sees). Returns the exit code. Throws
// ConfigError (exit 2) when sbatch is missing or refuses the job (its message passed on), or when
// an earlier submission of the same sweep still has tasks queued or running.
int submit_to_slurm(const SweepConfig& sweep, const std::string& sweep_file,
                    const std::vector<SweepRun>& runs, const SlurmOptions& options,
                    const std::string& binary);

// The runs of array task `task` in `manifest`, checked against `sweep`: ConfigError when the
// manifest was written for another sweep (its digest), names runs the sweep has not, or has no
// such task.
std::vector<SweepRun> slurm_task_runs(const SweepConfig& sweep, const std::string& manifest,
                                      int task);

// Slurm's view of a run: the array task of the latest submission that holds it.
struct SlurmTaskView {
  std::string task;   // "<job>_<index>"
  std::string state;  // squeue's or scontrol's JobState (PENDING, RUNNING, FAILED, ...); "" unknown
  std::string log;    // the task's stdout/stderr file
};
// From <out>/slurm's records and, when Slurm answers, squeue and scontrol; keyed by run label.
std::map<std::string, SlurmTaskView> slurm_view(const SweepConfig& sweep);

}  // namespace td3sim
