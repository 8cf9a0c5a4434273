// The Slurm backend of `td3sim sweep` without a cluster: sbatch, squeue and scontrol are small
// stand-ins on PATH, and the array tasks are the generated batch script run by hand with the
// environment Slurm gives them. (tests/cluster/slurm_sweep_test.sh runs the same against a real
// one-node Slurm, a requeue included.) Also --shard and --status, which need no Slurm at all.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "cli/cli_helpers.h"
#include "cli/run_results.h"

namespace td3sim {
namespace {

namespace fs = std::filesystem;
using cli::expect_refused;
using testing_support::expect_same_results;
using testing_support::output;
using testing_support::shell;

fs::path fresh(const std::string& name) {
  const fs::path dir = testing_support::fresh_path("slurm_" + name);
  fs::create_directories(dir);
  return dir;
}

// An executable shell script.
void script(const fs::path& path, const std::string& body) {
  std::ofstream(path) << "#!/bin/sh\n" << body;
  fs::permissions(path, fs::perms::owner_all);
}

// ROOT/NAME.yaml: a sweep of tiny runs on Hopper (functional model), its runs in ROOT/runs.
fs::path sweep_file(const fs::path& root, const std::string& name, const std::string& grid,
                    int steps) {
  const fs::path f = root / (name + ".yaml");
  std::ofstream(f) << "name: " << name << "\nenvs: [hopper]\n"
                   << grid << "\nsteps: " << steps << "\nout: " << (root / "runs").string()
                   << "\nset:\n  run.model: functional\n  td3.hidden: [24, 24]\n"
                   << "  td3.batch_size: 16\n  td3.start_steps: 100\n  run.eval_every: 150\n"
                   << "  run.eval_episodes: 1\n  run.progress_seconds: 1\n";
  return f;
}

// `td3sim` with the stand-ins of BIN first on PATH, as shell text.
std::string td3sim_on(const fs::path& bin) {
  return "PATH=" + bin.string() + ":\"$PATH\" " + TD3SIM_BINARY + " --log-level warn ";
}

// Bad input with the stand-ins of BIN on PATH: exit code 2, one line on stderr with `needle`.
void expect_refused_on(const fs::path& bin, const std::string& args, const std::string& needle) {
  int code = 0;
  const std::string err = output(td3sim_on(bin) + args + " 2>&1 >/dev/null", &code);
  EXPECT_EQ(code, 2) << args << "\n" << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  EXPECT_NE(err.find(needle), std::string::npos) << "stderr: " << err;
}

// A stand-in sbatch that records its arguments and prints a job id as `sbatch --parsable` does.
fs::path fake_slurm(const fs::path& root) {
  const fs::path bin = root / "bin";
  fs::create_directories(bin);
  script(bin / "sbatch",
         "printf '%s\\n' \"$@\" > " + (root / "sbatch_args").string() + "\necho '4242;local'\n");
  return bin;
}

// A sweep submitted through --backend slurm and run task by task as Slurm would (the script,
// SLURM_ARRAY_TASK_ID) ends with the runs a local sweep of the same file gives, byte for byte.
TEST(SweepSlurm, ArrayTasksGiveTheLocalSweepsRunsByteForByte) {
  const fs::path root = fresh("array");
  const fs::path file =
      sweep_file(root, "array", "variants: [td3_ori, bfp12]\nseeds: [0, 1, 2]", 300);
  const fs::path bin = fake_slurm(root);
  int code = 0;
  output(td3sim_on(bin) + "sweep " + file.string() + " --out " + (root / "local").string() +
             " --jobs 2 2>/dev/null",
         &code);
  ASSERT_EQ(code, 0);

  const std::string submitted = output(
      td3sim_on(bin) + "sweep " + file.string() +
          " --backend slurm --runs-per-task 4 --max-running 2 --partition debug --time 0:10:00"
          " --mem 1G --cpus-per-task 2 --sbatch-arg=--qos=low 2>&1",
      &code);
  ASSERT_EQ(code, 0) << submitted;
  EXPECT_NE(submitted.find("submitted job 4242, 2 array tasks (6 runs, up to 4 per task)"),
            std::string::npos)
      << submitted;
  const fs::path slurm = root / "runs" / "slurm";
  const std::string batch = cli::read(slurm / "sweep-1.sbatch");
  for (const char* line :
       {"#SBATCH --array=0-1%2\n", "#SBATCH --partition=debug\n", "#SBATCH --time=0:10:00\n",
        "#SBATCH --mem=1G\n", "#SBATCH --cpus-per-task=2\n", "#SBATCH --requeue\n",
        "#SBATCH --signal=B:TERM@120\n", "#SBATCH --open-mode=append\n", " --jobs 2\n"}) {
    EXPECT_NE(batch.find(line), std::string::npos) << line << " in\n" << batch;
  }
  EXPECT_EQ(cli::read(root / "sbatch_args"),
            "--parsable\n--qos=low\n" + (slurm / "sweep-1.sbatch").string() + "\n");
  const auto manifest = nlohmann::json::parse(cli::read(slurm / "manifest-1.json"));
  ASSERT_EQ(manifest["tasks"].size(), 2u);
  EXPECT_EQ(manifest["tasks"][0].size(), 4u);
  EXPECT_EQ(manifest["tasks"][1].size(), 2u);
  EXPECT_EQ(manifest["tasks"][0][0], "hopper/td3_ori/seed0");  // seeds outermost
  EXPECT_EQ(manifest["tasks"][0][1], "hopper/bfp12/seed0");
  const auto record = nlohmann::json::parse(cli::read(slurm / "submission-1.json"));
  EXPECT_EQ(record["job_id"], "4242");
  EXPECT_EQ(record["runs"], 6);

  // Slurm's view while task 0 runs and task 1 waits; then task 1 failed (scontrol remembers it).
  script(bin / "squeue", "echo '4242_0 RUNNING'\necho '4242_1 PENDING'\n");
  std::string status = output(td3sim_on(bin) + "sweep " + file.string() + " --status", &code);
  EXPECT_EQ(code, 0);
  EXPECT_NE(status.find("6 runs: 0 done, 0 running, 0 failed, 0 stopped (resumable), 6 pending"),
            std::string::npos)
      << status;
  EXPECT_NE(status.find("pending  hopper/bfp12/seed2  (slurm 4242_1 PENDING)"), std::string::npos)
      << status;
  script(bin / "squeue", "echo '4242_0 RUNNING'\n");
  script(bin / "scontrol",
         "echo 'JobId=4244 ArrayJobId=4242 ArrayTaskId=1 JobName=td3sim-array UserId=root(0) "
         "JobState=FAILED Reason=NonZeroExitCode ExitCode=1:0'\n");
  status = output(td3sim_on(bin) + "sweep " + file.string() + " --status", &code);
  EXPECT_NE(status.find("2 failed"), std::string::npos) << status;
  EXPECT_NE(status.find("failed  hopper/td3_ori/seed2  (slurm 4242_1 FAILED); see " +
                        (root / "runs" / "logs" / "hopper_td3_ori_seed2.log").string() + " and " +
                        (slurm / "logs" / "4242_1.out").string()),
            std::string::npos)
      << status;
  fs::remove(bin / "squeue");
  fs::remove(bin / "scontrol");

  // While a submission is queued, a second one is refused.
  script(bin / "squeue", "echo '4242_1 PENDING'\n");
  expect_refused_on(bin, "sweep " + file.string() + " --backend slurm",
                    "job 4242 of sweep array is still queued or running");
  fs::remove(bin / "squeue");

  for (int task = 0; task < 2; ++task) {
    ASSERT_EQ(shell("SLURM_ARRAY_JOB_ID=4242 SLURM_ARRAY_TASK_ID=" + std::to_string(task) +
                    " bash " + (slurm / "sweep-1.sbatch").string() + " >>" +
                    (slurm / "logs" / "4242_x.out").string() + " 2>&1"),
              0)
        << cli::read(slurm / "logs" / "4242_x.out");
  }
  for (const char* variant : {"td3_ori", "bfp12"}) {
    for (const char* seed : {"seed0", "seed1", "seed2"}) {
      SCOPED_TRACE(std::string(variant) + "/" + seed);
      expect_same_results(root / "local" / "hopper" / variant / seed,
                          root / "runs" / "hopper" / variant / seed, false);
    }
  }
  status = output(td3sim_on(bin) + "sweep " + file.string() + " --status", &code);
  EXPECT_NE(status.find("6 runs: 6 done"), std::string::npos) << status;
  const std::string nothing =
      output(td3sim_on(bin) + "sweep " + file.string() + " --backend slurm", &code);
  EXPECT_EQ(code, 0);
  EXPECT_NE(nothing.find("nothing to submit"), std::string::npos) << nothing;
  EXPECT_FALSE(fs::exists(slurm / "manifest-2.json"));
}

// SIGTERM (a requeue, scancel, the time limit's warning) stops a task's run with a checkpoint;
// the task started again (as a requeue does) resumes it, and the run ends as a straight one.
TEST(SweepSlurm, ATaskStoppedBySigtermResumesBitForBit) {
  const fs::path root = fresh("requeue");
  const int steps = 2500;
  const fs::path file = sweep_file(root, "requeue", "variants: [bfp12]\nseeds: [5]", steps);
  const fs::path bin = fake_slurm(root);
  int code = 0;
  output(td3sim_on(bin) + "sweep " + file.string() + " --out " + (root / "local").string() +
             " 2>/dev/null",
         &code);
  ASSERT_EQ(code, 0);
  output(td3sim_on(bin) + "sweep " + file.string() + " --backend slurm", &code);
  ASSERT_EQ(code, 0);
  const fs::path batch = root / "runs" / "slurm" / "sweep-1.sbatch";
  const std::string task = "SLURM_ARRAY_JOB_ID=4242 SLURM_ARRAY_TASK_ID=0 ";
  const fs::path run = root / "runs" / "hopper" / "bfp12" / "seed5";
  // Slurm signals the batch shell, which the script replaced with td3sim (exec): here once the
  // run's first training episode is in its metrics (not at a fixed time, which a busy machine
  // can make too early or too late), and the task exits 130 with a checkpoint.
  const fs::path metrics = run / "metrics.csv";
  EXPECT_EQ(shell("env " + task + "bash " + batch.string() + " >/dev/null 2>&1 & task=$!; " +
                  "for i in $(seq 6000); do [ \"$(grep -c . " + metrics.string() +
                  " 2>/dev/null)\" -ge 2 ] && break; sleep 0.01; done; kill -TERM $task; " +
                  "wait $task"),
            130);
  const auto state =
      nlohmann::json::parse(cli::read(run / "checkpoint" / "manifest.json"))["state"];
  ASSERT_GT(state["step"].get<int>(), 0);
  ASSERT_LT(state["step"].get<int>(), steps) << "the task was not stopped mid-run";
  EXPECT_EQ(nlohmann::json::parse(cli::read(root / "runs/logs/hopper_bfp12_seed5.exit"))["exit"],
            130);
  const std::string status = output(td3sim_on(bin) + "sweep " + file.string() + " --status", &code);
  EXPECT_NE(status.find("1 stopped (resumable)"), std::string::npos) << status;
  // Slurm calls the task, which exited 130, FAILED; its run checkpointed, so it stays stopped.
  script(bin / "scontrol",
         "echo 'JobId=4242 ArrayJobId=4242 ArrayTaskId=0 JobName=td3sim-requeue UserId=root(0) "
         "JobState=FAILED Reason=NonZeroExitCode ExitCode=130:0'\n");
  const std::string seen = output(td3sim_on(bin) + "sweep " + file.string() + " --status", &code);
  EXPECT_NE(seen.find("stopped  hopper/bfp12/seed5  (slurm 4242_0 FAILED)"), std::string::npos)
      << seen;
  fs::remove(bin / "scontrol");
  const std::string again = output(task + "SLURM_RESTART_COUNT=1 bash " + batch.string(), &code);
  ASSERT_EQ(code, 0) << again;
  EXPECT_NE(again.find("array task 4242_0, restart 1, 1 runs"), std::string::npos) << again;
  expect_same_results(root / "local" / "hopper" / "bfp12" / "seed5", run, false);
  const auto summary = nlohmann::json::parse(cli::read(run / "summary.json"));
  EXPECT_EQ(summary["steps"], steps);
}

// What Slurm's side refuses, and a task whose manifest no longer matches its sweep file: one
// line, exit 2, nothing submitted or run.
TEST(SweepSlurm, BadSubmissionsAreRefusedWithOneLine) {
  const fs::path root = fresh("refused");
  const fs::path file = sweep_file(root, "refused", "variants: [td3_ori]\nseeds: [0, 1]", 200);
  const fs::path bin = root / "bin";
  fs::create_directories(bin);
  int code = 0;
  const std::string none = output("PATH=/nonexistent " + std::string(TD3SIM_BINARY) + " sweep " +
                                      file.string() + " --backend slurm 2>&1",
                                  &code);
  EXPECT_EQ(code, 2);
  EXPECT_NE(none.find("td3sim: error: --backend slurm: no sbatch on PATH"), std::string::npos)
      << none;
  const std::string dry = output("PATH=/nonexistent " + std::string(TD3SIM_BINARY) + " sweep " +
                                     file.string() + " --backend slurm --dry-run",
                                 &code);
  EXPECT_EQ(code, 0);
  EXPECT_NE(dry.find("#SBATCH --array=0-1\n"), std::string::npos) << dry;
  EXPECT_FALSE(fs::exists(root / "runs" / "slurm")) << "a dry run writes nothing";

  script(bin / "sbatch",
         "echo 'sbatch: error: Batch job submission failed: Invalid partition name specified' "
         ">&2\nexit 1\n");
  expect_refused_on(bin, "sweep " + file.string() + " --backend slurm --partition nope",
                    "td3sim: error: sbatch refused the job: sbatch: error: Batch job submission "
                    "failed: Invalid partition name specified");
  EXPECT_FALSE(fs::exists(root / "runs" / "slurm" / "submission-1.json"));

  // The file changes after the submission: its tasks refuse to run.
  fake_slurm(root);
  output(td3sim_on(bin) + "sweep " + file.string() + " --backend slurm", &code);
  ASSERT_EQ(code, 0);
  sweep_file(root, "refused", "variants: [td3_ori]\nseeds: [0, 1]", 300);
  const std::string stale = output(
      "SLURM_ARRAY_TASK_ID=0 bash " + (root / "runs/slurm/sweep-2.sbatch").string() + " 2>&1",
      &code);
  EXPECT_EQ(code, 2);
  EXPECT_NE(stale.find("written for another version of sweep refused"), std::string::npos) << stale;
  EXPECT_FALSE(fs::exists(root / "runs" / "hopper"));
  const std::string no_task =
      output(std::string(TD3SIM_BINARY) + " sweep " + file.string() + " --slurm-task " +
                 (root / "runs/slurm/manifest-2.json").string() + " 2>&1",
             &code);
  EXPECT_EQ(code, 2);
  EXPECT_NE(no_task.find("SLURM_ARRAY_TASK_ID is not set"), std::string::npos) << no_task;
  expect_refused("sweep " + file.string() + " --partition debug",
                 "--partition: a Slurm option (allowed with --backend slurm)");
  expect_refused("sweep " + file.string() + " --backend slurm --status",
                 "--status: prints the state of a sweep's runs");
}

// --shard K/N deals the sweep's runs round-robin: the shards are disjoint, together they are the
// sweep, and each runs only its own.
TEST(SweepShard, ShardsPartitionTheSweep) {
  const fs::path root = fresh("shard");
  const fs::path file =
      sweep_file(root, "shard", "variants: [td3_ori, bfp12]\nseeds: [0, 1, 2, 3, 4]", 120);
  std::multiset<std::string> all;
  for (int k = 1; k <= 3; ++k) {
    int code = 0;
    const std::string status = output(std::string(TD3SIM_BINARY) + " sweep " + file.string() +
                                          " --status --shard " + std::to_string(k) + "/3",
                                      &code);
    ASSERT_EQ(code, 0);
    for (size_t at = 0; (at = status.find("pending  ", at)) != std::string::npos; at += 9) {
      all.insert(status.substr(at + 9, status.find('\n', at) - at - 9));
    }
  }
  EXPECT_EQ(all.size(), 10u);
  EXPECT_EQ(std::set<std::string>(all.begin(), all.end()).size(), 10u) << "disjoint";
  ASSERT_EQ(shell(std::string(TD3SIM_BINARY) + " --log-level warn sweep " + file.string() +
                  " --shard 2/3 >/dev/null 2>&1"),
            0);
  // Positions 1, 4, 7 of (seed0: td3_ori, bfp12), (seed1: ...), ...
  std::set<std::string> ran;
  for (const auto& e : fs::recursive_directory_iterator(root / "runs" / "hopper")) {
    if (e.path().filename() == "summary.json") {
      ran.insert(fs::relative(e.path().parent_path(), root / "runs").string());
    }
  }
  EXPECT_EQ(ran, (std::set<std::string>{"hopper/bfp12/seed0", "hopper/td3_ori/seed2",
                                        "hopper/bfp12/seed3"}));
  expect_refused("sweep " + file.string() + " --shard 0/3", "--shard 0/3: out of range");
  expect_refused("sweep " + file.string() + " --shard 3", "--shard 3: not K/N");
}

}  // namespace
}  // namespace td3sim
