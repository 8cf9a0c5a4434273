// What td3sim does when things go wrong (issue 14's probe): checkpoints that do not fit the
// config, are corrupt or were cut short by a full disk or kill -9; models that fail in
// simulation; a run directory that two processes want; configs that cannot fit in memory.
// Every case must end with exit 2 and one line (bad input) or a clean non-zero exit, and must
// never lose what was written before: the runs here resume afterwards, bit for bit.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "cli/run_results.h"
#include "io/files.h"
#include "io/npy.h"

namespace td3sim {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using testing_support::expect_same_results;
using testing_support::read;

struct Outcome {
  int code;
  std::string err;  // stderr
};

// `td3sim ARGS` through sh -c, after `prefix` (shell commands such as ulimit); stdout dropped.
Outcome td3sim(const std::string& args, const std::string& prefix = "") {
  const std::string err_file = testing::TempDir() + "rel_stderr_" +
                               testing::UnitTest::GetInstance()->current_test_info()->name();
  const std::string cmd = prefix + std::string(TD3SIM_BINARY) + " --log-level warn " + args +
                          " >/dev/null 2>" + err_file;
  const int status = std::system(("sh -c '" + cmd + "'").c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, read(err_file)};
}

// Refused as bad input: exit 2, one line, naming `needle`.
void expect_refused(const Outcome& r, const std::string& needle) {
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
}

fs::path fresh(const std::string& name) {
  return testing_support::fresh_path("rel_" + name);
}

// A tiny functional run with checkpoints every 100 steps.
std::string tiny(int steps) {
  return "--env hopper --seed 5 --steps " + std::to_string(steps) +
         " --set run.model=functional --set td3.hidden=[16,16] --set td3.batch_size=8"
         " --set td3.start_steps=60 --set td3.replay_capacity=1000 --set run.eval_every=100"
         " --set run.eval_episodes=1 --set run.checkpoint_every=100 --set run.progress_seconds=0";
}

std::string start(const fs::path& dir, int steps) {
  return "run " + tiny(steps) + " --out " + dir.string();
}
std::string resume(const fs::path& dir, int steps, const std::string& extra = "") {
  return "run --resume " + dir.string() + " --steps " + std::to_string(steps) + extra;
}

// The run every test compares with: 300 steps straight through.
const fs::path& reference() {
  static const fs::path dir = [] {
    const fs::path d = fresh("reference_" + std::to_string(getpid()));
    EXPECT_EQ(td3sim(start(d, 300)).code, 0);
    return d;
  }();
  return dir;
}

// Rewrites a checkpoint's checksums after a test changed its files, so that what is tested is
// the shape and value checks behind them.
void resign(const fs::path& checkpoint) {
  json m = json::parse(read(checkpoint / "manifest.json"));
  char hex[17];
  for (auto& [name, entry] : m["files"].items()) {
    std::snprintf(hex, sizeof hex, "%016llx",
                  static_cast<unsigned long long>(fnv1a64(read(checkpoint / name))));
    entry["fnv1a64"] = hex;
  }
  m.erase("checksum");
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(fnv1a64(m.dump())));
  m["checksum"] = hex;
  std::ofstream(checkpoint / "manifest.json") << m.dump(2);
}

void edit_manifest(const fs::path& checkpoint, const std::function<void(json&)>& edit) {
  json m = json::parse(read(checkpoint / "manifest.json"));
  edit(m["state"]);
  std::ofstream(checkpoint / "manifest.json") << m.dump(2);
  resign(checkpoint);
}

// Replaces `name`.npy by a float32 array of `rows` × `cols` zeros.
void write_rows(const fs::path& checkpoint, const std::string& name, int rows, int cols) {
  std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (" +
                       std::to_string(rows) + (cols ? ", " + std::to_string(cols) : ",") + "), }";
  header.append((64 - (11 + header.size()) % 64) % 64, ' ');
  header += '\n';
  std::ofstream out(checkpoint / (name + ".npy"), std::ios::binary);
  out.write("\x93NUMPY\x01\x00", 8);
  out.put(static_cast<char>(header.size() & 0xFF)).put(static_cast<char>(header.size() >> 8));
  out << header << std::string(size_t(rows) * std::max(cols, 1) * 4, '\0');
  out.close();
  resign(checkpoint);
}

// A run stopped at 200 steps, its checkpoint at 200.
fs::path stopped_run(const std::string& name) {
  const fs::path dir = fresh(name);
  EXPECT_EQ(td3sim(start(dir, 200)).code, 0);
  return dir;
}

// --- 1. checkpoints that do not fit the config -----------------------------------------------

TEST(Reliability, AResumeMayNotChangeWhatTheRunComputes) {
  const fs::path dir = stopped_run("changes");
  const std::string config = read(dir / "config.yaml");
  expect_refused(td3sim(resume(dir, 300, " --set td3.replay_capacity=500")),
                 "td3.replay_capacity cannot change on resume");
  expect_refused(td3sim(resume(dir, 300, " --set td3.hidden=[64,64]")),
                 "td3.hidden cannot change on resume");
  expect_refused(td3sim(resume(dir, 300, " --set env.name=ant")), "env.name cannot change");
  EXPECT_EQ(read(dir / "config.yaml"), config) << "a refused resume wrote config.yaml";
  ASSERT_EQ(td3sim(resume(dir, 300)).code, 0) << "a plain resume still works";
  expect_same_results(reference(), dir, false);
}

TEST(Reliability, ACheckpointWhoseArraysDoNotFitTheConfigIsRefused) {
  const fs::path dir = stopped_run("shapes");
  const fs::path ck = dir / "checkpoint";
  const std::string config = read(dir / "config.yaml"), metrics = read(dir / "metrics.csv");
  write_rows(ck, "replay_r", 1001, 1);  // more rows than the capacity of 1000
  expect_refused(td3sim(resume(dir, 300)), "replay_r.npy has shape (1001, 1)");
  write_rows(ck, "replay_r", 200, 1);
  write_rows(ck, "obs", 5, 0);  // Hopper's observation has 11 values
  expect_refused(td3sim(resume(dir, 300)), "obs.npy has shape (5,), this run's config needs (11,)");
  EXPECT_EQ(read(dir / "config.yaml"), config);
  EXPECT_EQ(read(dir / "metrics.csv"), metrics) << "nothing is cut before the checks pass";
}

TEST(Reliability, ManifestValuesOutsideTheirRangeAreRefused) {
  const fs::path dir = stopped_run("values");
  const fs::path ck = dir / "checkpoint";
  edit_manifest(ck, [](json& s) { s["agent"]["replay_next"] = -1; });
  expect_refused(td3sim(resume(dir, 300)), "'agent.replay_next' is -1 (allowed: 0 to 999");
  edit_manifest(ck, [](json& s) { s["agent"]["replay_next"] = 7; });
  expect_refused(td3sim(resume(dir, 300)), "'agent.replay_next' is 7 in a replay buffer holding");
  edit_manifest(ck, [](json& s) { s["agent"]["replay_size"] = "many"; });
  expect_refused(td3sim(resume(dir, 300)), "'agent.replay_size' is not an integer");
  edit_manifest(ck, [](json& s) {
    s["agent"]["replay_size"] = 200;
    s["agent"]["replay_next"] = 200;
    s.erase("step");
  });
  expect_refused(td3sim(resume(dir, 300)), "manifest.json: no 'step'");
}

// --- 7. corrupt checkpoints and lost files ---------------------------------------------------

TEST(Reliability, AFlippedByteIsCaughtByTheChecksum) {
  const fs::path dir = stopped_run("flipped");
  const fs::path w = dir / "checkpoint" / "critic_l0_w.npy";
  std::string bytes = read(w);
  bytes[bytes.size() / 2] ^= 0x10;
  std::ofstream(w, std::ios::binary) << bytes;
  expect_refused(td3sim(resume(dir, 300)), "critic_l0_w.npy: checksum mismatch");
}

TEST(Reliability, ACorruptManifestIsRefusedNamingIt) {
  const fs::path dir = stopped_run("manifest");
  const fs::path m = dir / "checkpoint" / "manifest.json";
  std::string text = read(m);
  std::ofstream(m) << text.substr(0, text.size() / 2);
  expect_refused(td3sim(resume(dir, 300)), "checkpoint/manifest.json: ");
  const size_t at = text.find("\"step\": 200");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 11, "\"step\": 300");  // valid JSON, but not what was written
  std::ofstream(m) << text;
  expect_refused(td3sim(resume(dir, 300)), "its checksum does not match its contents");
}

TEST(Reliability, ALostOrCutMetricsFileIsRefusedNotRecreated) {
  const fs::path dir = stopped_run("metrics");
  const std::string metrics = read(dir / "metrics.csv");
  fs::remove(dir / "metrics.csv");
  expect_refused(td3sim(resume(dir, 300)), "metrics.csv is missing, empty or not a regular file");
  EXPECT_FALSE(fs::exists(dir / "metrics.csv"));
  std::ofstream(dir / "metrics.csv") << metrics.substr(0, metrics.find('\n') + 1);
  expect_refused(td3sim(resume(dir, 300)), "metrics.csv holds 0 rows, the checkpoint counts");
  std::ofstream(dir / "metrics.csv") << metrics;
  ASSERT_EQ(td3sim(resume(dir, 300)).code, 0);
  expect_same_results(reference(), dir, false);
}

TEST(Reliability, CheckpointsOfTheFirstFormatStillResume) {
  // Format 1 (before checksums): the state at the top level, the files as a list.
  const fs::path dir = stopped_run("format1");
  const json m2 = json::parse(read(dir / "checkpoint" / "manifest.json"));
  json m1 = m2["state"];
  m1["format"] = "td3sim-checkpoint-1";
  for (const auto& [name, entry] : m2["files"].items()) m1["files"].push_back(name);
  std::ofstream(dir / "checkpoint" / "manifest.json") << m1.dump(2);
  ASSERT_EQ(td3sim(resume(dir, 300)).code, 0);
  expect_same_results(reference(), dir, false);
}

TEST(Reliability, MalformedNpyBytesAreRefusedNamingTheFile) {
  // What a checksum cannot vouch for (a format-1 checkpoint, a cross-check file): bad headers and
  // sizes must be errors that name the file, never a crash or a huge allocation.
  const float v[6] = {1, 2, 3, 4, 5, 6};
  const std::string good = npy_bytes(v, {2, 3});
  EXPECT_EQ(parse_npy<float>(good, "x.npy").data, std::vector<float>(v, v + 6));
  auto refused = [](const std::string& bytes, const std::string& needle) {
    try {
      parse_npy<float>(bytes, "x.npy");
      ADD_FAILURE() << "accepted: " << needle;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("'x.npy'"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  refused(good.substr(0, 20), "its header is cut short");
  refused(good.substr(0, good.size() - 4), "holds 20 data bytes, its shape says 24");
  std::string huge = good;
  huge.replace(huge.find("(2, 3)"), 6, "(9999999999999999999, 3)");
  refused(huge, "a dimension is too large");
  std::string wide = good;
  wide.replace(wide.find("(2, 3)"), 6, "(999999, 3)");
  refused(wide, "its shape needs more data than the file holds");
  std::string words = good;
  words.replace(words.find("(2, 3)"), 6, "(a, 3)");
  refused(words, "its shape is not a list of non-negative integers");
  refused(npy_bytes(reinterpret_cast<const double*>(v), {3}), "does not hold a C-order <f4");
}

// --- 5. kill -9 between the checkpoint's two renames -----------------------------------------

TEST(Reliability, AnInterruptedSwapResumesFromTheNewestCompleteCheckpoint) {
  // The state kill -9 leaves between the renames: checkpoint.old (step 100) and
  // checkpoint.tmp (step 200), both complete, and no checkpoint/.
  const fs::path dir = fresh("swap");
  ASSERT_EQ(td3sim(start(dir, 100)).code, 0);
  fs::copy(dir / "checkpoint", dir / "kept100");
  ASSERT_EQ(td3sim(resume(dir, 200)).code, 0);
  fs::rename(dir / "checkpoint", dir / "checkpoint.tmp");
  fs::rename(dir / "kept100", dir / "checkpoint.old");
  ASSERT_EQ(td3sim(resume(dir, 300)).code, 0);
  expect_same_results(reference(), dir, false);
  EXPECT_FALSE(fs::exists(dir / "checkpoint.tmp"));
  EXPECT_FALSE(fs::exists(dir / "checkpoint.old"));

  // Killed while the new one was written: checkpoint.tmp has no manifest, .old is complete.
  const fs::path cut = fresh("swap_cut");
  ASSERT_EQ(td3sim(start(cut, 200)).code, 0);
  fs::rename(cut / "checkpoint", cut / "checkpoint.old");
  fs::create_directories(cut / "checkpoint.tmp");
  std::ofstream(cut / "checkpoint.tmp" / "actor_l0_w.npy") << "partial";
  ASSERT_EQ(td3sim(resume(cut, 300)).code, 0);
  expect_same_results(reference(), cut, false);
}

// --- 2. a full disk ---------------------------------------------------------------------------

TEST(Reliability, AFullDiskFailsTheRunAndKeepsTheLastCheckpoint) {
  const fs::path dir = stopped_run("full");
  // RLIMIT_FSIZE with SIGXFSZ ignored: a write past 64 KiB fails with EFBIG, as on a full disk.
  // The replay arrays of the next checkpoint are larger than that.
  const Outcome r = td3sim(resume(dir, 300), "trap \"\" XFSZ; ulimit -f 64; ");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("cannot write"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::exists(dir / "checkpoint" / "manifest.json"));
  ASSERT_EQ(td3sim(resume(dir, 300)).code, 0) << "the checkpoint at 200 still resumes";
  expect_same_results(reference(), dir, false);
}

// --- 4. one process per run directory ---------------------------------------------------------

TEST(Reliability, ARunDirectoryInUseIsRefused) {
  const fs::path dir = stopped_run("locked");
  const std::string metrics = read(dir / "metrics.csv");
  {
    RunDirLock held(dir.string());
    expect_refused(td3sim(resume(dir, 300)),
                   "is in use by another td3sim process (pid " + std::to_string(getpid()) + ")");
    expect_refused(td3sim(start(dir, 300) + " --force"), "is in use by another td3sim process");
    EXPECT_EQ(RunDirLock::holder(dir.string()), getpid());
  }
  EXPECT_EQ(read(dir / "metrics.csv"), metrics);
  EXPECT_EQ(RunDirLock::holder(dir.string()), 0) << "the lock dies with its holder";
  ASSERT_EQ(td3sim(resume(dir, 300)).code, 0);
  expect_same_results(reference(), dir, false);
}

TEST(Reliability, ASweepLeavesARunInUseToItsProcess) {
  const fs::path out = fresh("sweep_lock");
  const fs::path file = out.string() + ".yaml";
  std::ofstream(file) << "name: lock\nenvs: [hopper]\nvariants: [td3_ori]\nseeds: [0]\n"
                         "steps: 100\nout: "
                      << out.string()
                      << "\nset:\n  run.model: functional\n  td3.start_steps: 50\n"
                         "  td3.batch_size: 4\n";
  const fs::path run = out / "hopper" / "td3_ori" / "seed0";
  fs::create_directories(run);
  {
    RunDirLock held(run.string());
    const Outcome r = td3sim("sweep " + file.string());
    EXPECT_EQ(r.code, 130) << r.err;
    EXPECT_NE(r.err.find("hopper/td3_ori/seed0 is in use by another process"), std::string::npos)
        << r.err;
    EXPECT_FALSE(fs::exists(run / "metrics.csv"));
  }
  EXPECT_EQ(td3sim("sweep " + file.string()).code, 0);
  EXPECT_TRUE(fs::exists(run / "summary.json"));
}

// --- 3. models that fail in simulation --------------------------------------------------------

TEST(Reliability, AModelThatFailsInSimulationEndsWithOneLineNotAPrompt) {
  const fs::path dir = fresh("nstack");
  fs::create_directories(dir / "cwd");
  std::string model = read(fs::path(TD3SIM_CONFIGS) / "../src/env_bridge/models/hopper.xml");
  const size_t option = model.find("<option");
  ASSERT_NE(option, std::string::npos);
  // Enough stack to load and reset, too little for a step.
  model.insert(option, "<size nstack=\"280\"/>\n  ");
  std::ofstream(dir / "hopper.xml") << model;
  // stdin is a pipe that stays open: MuJoCo's default handler would wait on it ("Press Enter").
  const Outcome r = td3sim("rollout --set env.model=" + (dir / "hopper.xml").string() + " --out " +
                               (dir / "run").string(),
                           "cd " + (dir / "cwd").string() + " && sleep 3 | timeout 20 ");
  expect_refused(r, "MuJoCo error: Stack overflow");
  EXPECT_NE(r.err.find("hopper.xml"), std::string::npos) << "names the model: " << r.err;
  EXPECT_FALSE(fs::exists(dir / "cwd" / "MUJOCO_LOG.TXT"));
}

TEST(Reliability, AModelThatIsNotARegularFileIsRefusedWithoutBlocking) {
  const fs::path dir = fresh("fifo");
  fs::create_directories(dir);
  ASSERT_EQ(mkfifo((dir / "model.xml").c_str(), 0644), 0);
  expect_refused(td3sim("rollout --set env.model=" + (dir / "model.xml").string() + " --out " +
                            (dir / "run").string(),
                        "timeout 20 "),
                 "is not a regular file");
}

// --- 8 and 14. sizes that cannot be computed or allocated -------------------------------------

TEST(Reliability, AGemmWhoseCyclesOverflowIsRefused) {
  expect_refused(td3sim("gemm --m 4294967296 --k 4294967296"), "does not fit in 64 bits");
}

TEST(Reliability, AConfigThatCannotFitInMemoryIsRefusedNamingTheKey) {
  const fs::path dir = fresh("memory");
  expect_refused(td3sim("run --set td3.hidden=[65536,65536] --out " + dir.string()),
                 "(lower td3.hidden or td3.batch_size)");
  EXPECT_FALSE(fs::exists(dir)) << "refused before the run directory is made";
  expect_refused(td3sim("estimate --env ant --set td3.replay_capacity=100000000"),
                 "(lower td3.replay_capacity)");
}

}  // namespace
}  // namespace td3sim
