#include "experiments/slurm.h"

#include <unistd.h>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>

#include "experiments/estimate_child.h"
#include "io/files.h"

namespace td3sim {

namespace fs = std::filesystem;

namespace {

constexpr const char* kNoSlurm =
    "--backend slurm: no sbatch on PATH (allowed: a machine with Slurm's client, Debian's "
    "slurm-client; or --dry-run to print the script, or --backend local)";

// Where `name` is on PATH; "" when it is not.
std::string on_path(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::istringstream dirs(path ? path : "");
  for (std::string dir; std::getline(dirs, dir, ':');) {
    const fs::path candidate = fs::path(dir.empty() ? "." : dir) / name;
    if (access(candidate.c_str(), X_OK) == 0 && fs::is_regular_file(candidate)) {
      return candidate.string();
    }
  }
  return "";
}

std::string hex(uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

std::string utc_now() {
  const std::time_t now = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  return buf;
}

nlohmann::json read_json(const fs::path& p) {
  return nlohmann::json::parse(read_file(p.string()));
}

// Submission numbers stay below a billion: a file named with a larger one is not this program's
// (and one past it must still be a number).
constexpr int kMaxSubmission = 999999999;

// The submission number in `file`'s `group`-th match of `name`; 0 when `file` is not one of ours.
int submission_number(std::smatch& m, const std::string& file, const std::regex& name, int group) {
  if (!std::regex_match(file, m, name)) return 0;
  const std::string digits = m[group];
  int n = 0;
  const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), n);
  return ec == std::errc() && n <= kMaxSubmission ? n : 0;
}

// The submissions recorded under <out>/slurm, oldest first: {n, record}.
std::vector<std::pair<int, nlohmann::json>> submissions(const fs::path& dir) {
  std::vector<std::pair<int, nlohmann::json>> found;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return found;
  const std::regex name(R"(submission-([0-9]+)\.json)");
  for (const auto& e : fs::directory_iterator(dir)) {
    std::smatch m;
    const std::string file = e.path().filename().string();
    const int n = submission_number(m, file, name, 1);
    if (n == 0) continue;
    // A record cut short (a crash between sbatch and its write) or not of the form this file
    // writes tells nothing: skip it, saying so when it is not a record being written.
    const auto text = read_if_regular(e.path().string());
    const nlohmann::json r = text ? nlohmann::json::parse(*text, nullptr, false) : nlohmann::json();
    const auto is_text = [&](const char* key) {
      return r.is_object() && r.contains(key) && r[key].is_string();
    };
    if (!is_text("job_id") || !is_text("manifest") ||
        r["job_id"].get<std::string>().find_first_not_of("0123456789") != std::string::npos) {
      if (text && !text->empty()) {
        spdlog::warn("{}: ignored: not a submission record (job_id and manifest as text)",
                     printable(e.path().string(), 200));
      }
      continue;
    }
    found.emplace_back(n, r);
  }
  std::sort(found.begin(), found.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  return found;
}

// The next free submission number: one past every script, manifest or record there.
int next_submission(const fs::path& dir) {
  int n = 0;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return 1;
  const std::regex name(R"((sweep|manifest|submission)-([0-9]+)\.(sbatch|json))");
  for (const auto& e : fs::directory_iterator(dir)) {
    std::smatch m;
    const std::string file = e.path().filename().string();
    n = std::max(n, submission_number(m, file, name, 2));
  }
  return n + 1;
}

// squeue's state of each array task of `jobs` still queued or running, keyed "<job>_<index>"
// (-r gives pending ranges one line per task). Asks for all of this user's tasks and keeps ours:
// `squeue -j` fails as a whole when one of its ids is no longer known. Empty when Slurm does not
// answer.
std::map<std::string, std::string> queued_tasks(const std::vector<std::string>& jobs) {
  std::map<std::string, std::string> tasks;
  if (jobs.empty() || on_path("squeue").empty()) return tasks;
  std::string out;
  try {
    out = run_child("timeout 5 squeue -h -r --me -o '%i %T'", "squeue");
  } catch (const ConfigError&) {
    return tasks;  // no controller answering
  }
  const std::set<std::string> ours(jobs.begin(), jobs.end());
  std::istringstream lines(out);
  for (std::string id, state; lines >> id >> state;) {
    if (ours.count(id.substr(0, id.find('_')))) tasks[id] = state;
  }
  return tasks;
}

// scontrol's JobState of each array task of `job` it still remembers (MinJobAge seconds after
// the task ended).
std::map<std::string, std::string> finished_tasks(const std::string& job) {
  std::map<std::string, std::string> tasks;
  if (on_path("scontrol").empty()) return tasks;
  std::string out;
  try {
    out = run_child("timeout 5 scontrol -o show job " + shell_quote(job), "scontrol");
  } catch (const ConfigError&) {
    return tasks;
  }
  const std::regex fields(R"(ArrayJobId=([0-9]+) ArrayTaskId=([0-9]+) .*JobState=([A-Z_]+))");
  std::istringstream lines(out);
  for (std::string line; std::getline(lines, line);) {
    std::smatch m;
    if (std::regex_search(line, m, fields)) tasks[m[1].str() + "_" + m[2].str()] = m[3];
  }
  return tasks;
}

std::string batch_script(const SweepConfig& sweep, const std::string& sweep_file,
                         const SlurmOptions& o, const std::string& binary, const fs::path& manifest,
                         size_t tasks) {
  const fs::path logs = fs::path(sweep.out) / "slurm" / "logs";
  std::ostringstream s;
  s << "#!/bin/bash\n"
    << "# td3sim sweep " << sweep.name << ": " << tasks << " array tasks; written by\n"
    << "# `td3sim sweep --backend slurm`. Each task runs its runs of "
    << manifest.filename().string()
    << ",\n# resuming any that a requeue or a time limit cut short.\n"
    << "#SBATCH --job-name=td3sim-" << sweep.name << "\n"
    << "#SBATCH --array=0-" << tasks - 1;
  if (o.max_running > 0) s << "%" << o.max_running;
  s << "\n#SBATCH --output=" << (logs / "%A_%a.out").string() << "\n"
    << "#SBATCH --open-mode=append\n"
    << "#SBATCH --chdir=" << fs::current_path().string() << "\n"
    << "#SBATCH --ntasks=1\n"
    << "#SBATCH --cpus-per-task=" << o.cpus_per_task << "\n"
    << "#SBATCH --requeue\n"
    << "#SBATCH --signal=B:TERM@" << o.signal_lead << "\n";
  if (!o.partition.empty()) s << "#SBATCH --partition=" << o.partition << "\n";
  if (!o.time.empty()) s << "#SBATCH --time=" << o.time << "\n";
  if (!o.mem.empty()) s << "#SBATCH --mem=" << o.mem << "\n";
  s << "exec " << shell_quote(binary) << " sweep " << shell_quote(sweep_file) << " --out "
    << shell_quote(sweep.out) << " --slurm-task " << shell_quote(manifest.string()) << " --jobs "
    << o.cpus_per_task << "\n";
  return s.str();
}

// What goes into a line of the batch script must stay on that line and be one word to sbatch's
// #SBATCH parser: a newline would start a command run on the cluster, and a space would end the
// option. So each value is checked against the form sbatch documents for it (sbatch(1)).
void check_script_values(const SweepConfig& sweep, const SlurmOptions& o) {
  const auto refuse_unless = [](const std::string& value, const std::regex& form,
                                const std::string& what, const std::string& allowed) {
    if (!std::regex_match(value, form)) {
      throw ConfigError(what + " '" + printable(value, 60) + "': not " + allowed);
    }
  };
  if (!o.partition.empty()) {
    refuse_unless(o.partition, std::regex(R"([A-Za-z0-9_.-]+(,[A-Za-z0-9_.-]+)*)"), "--partition",
                  "a partition name (allowed: letters, digits, '_', '.', '-'; a comma-separated "
                  "list)");
  }
  if (!o.time.empty()) {
    refuse_unless(o.time,
                  std::regex(R"(([0-9]+-)?[0-9]+(:[0-9]+){0,2}|UNLIMITED|INFINITE|unlimited)"),
                  "--time",
                  "a time limit (allowed: sbatch's forms M, M:S, H:M:S, D-H, D-H:M, D-H:M:S, or "
                  "UNLIMITED)");
  }
  if (!o.mem.empty()) {
    refuse_unless(o.mem, std::regex(R"([0-9]+[KMGTkmgt]?)"), "--mem",
                  "a size (allowed: an integer with an optional unit K, M, G or T)");
  }
  const std::regex one_word(R"([^[:space:][:cntrl:]"'\\]+)");
  refuse_unless(fs::absolute(sweep.out).string(), one_word, "the sweep's out",
                "a path sbatch can take in its #SBATCH lines (allowed: no spaces, quotes, "
                "backslashes or control characters)");
  refuse_unless(fs::current_path().string(), one_word, "the working directory",
                "a path sbatch can take as --chdir (allowed: no spaces, quotes, backslashes or "
                "control characters)");
}

}  // namespace

int submit_to_slurm(const SweepConfig& sweep, const std::string& sweep_file,
                    const std::vector<SweepRun>& runs, const SlurmOptions& o,
                    const std::string& binary) {
  check_script_values(sweep, o);
  const std::string sbatch = on_path("sbatch");
  if (sbatch.empty() && !o.dry_run) throw ConfigError(kNoSlurm);
  const fs::path dir = fs::path(sweep.out) / "slurm";

  // An earlier submission still queued or running would race this one for the same runs.
  std::vector<std::string> jobs;
  for (const auto& [n, record] : submissions(dir)) jobs.push_back(record.value("job_id", ""));
  if (!o.dry_run) {
    if (const auto queued = queued_tasks(jobs); !queued.empty()) {
      const std::string task = queued.begin()->first;
      throw ConfigError("--backend slurm: job " + task.substr(0, task.find('_')) + " of sweep " +
                        sweep.name + " is still queued or running (squeue -j " +
                        task.substr(0, task.find('_')) +
                        "); allowed: one submission at a time (wait for it, or scancel it)");
    }
  }

  std::vector<SweepRun> left;
  for (const SweepRun& r : runs) {
    if (!run_finished(sweep, r) && RunDirLock::holder(r.dir) == 0) left.push_back(r);
  }
  if (left.empty()) {
    std::printf("sweep %s: every run is finished or in use; nothing to submit\n",
                sweep.name.c_str());
    return 0;
  }
  const size_t per = static_cast<size_t>(o.runs_per_task);
  const size_t tasks = (left.size() + per - 1) / per;
  const int n = next_submission(dir);
  const fs::path manifest = dir / ("manifest-" + std::to_string(n) + ".json");
  const fs::path script_path = dir / ("sweep-" + std::to_string(n) + ".sbatch");
  const std::string script = batch_script(sweep, sweep_file, o, binary, manifest, tasks);
  if (o.dry_run) {
    std::fputs(script.c_str(), stdout);
    std::printf(
        "# dry run: %zu array tasks of up to %zu runs (%zu runs left of %zu); "
        "nothing written or submitted\n",
        tasks, per, left.size(), runs.size());
    return 0;
  }

  nlohmann::json m = {{"sweep", sweep_file},
                      {"name", sweep.name},
                      {"digest", hex(sweep_digest(sweep))},
                      {"out", sweep.out},
                      {"submission", n},
                      {"runs_per_task", per},
                      {"tasks", nlohmann::json::array()}};
  for (size_t t = 0; t < tasks; ++t) {
    nlohmann::json labels = nlohmann::json::array();
    for (size_t i = t * per; i < std::min(left.size(), (t + 1) * per); ++i) {
      labels.push_back(left[i].label());
    }
    m["tasks"].push_back(labels);
  }
  fs::create_directories(dir / "logs");  // sbatch's --output folder must exist
  write_file_atomic(manifest.string(), m.dump(1) + "\n");
  write_file_atomic(script_path.string(), script);

  // sbatch waits on slurmctld; one that does not answer must not hang the sweep for ever.
  std::string cmd = "timeout -k 5 " + std::to_string(o.sbatch_timeout) + " " + shell_quote(sbatch) +
                    " --parsable";
  std::vector<std::string> command = {sbatch, "--parsable"};
  for (const std::string& a : o.sbatch_args) {
    cmd += " " + shell_quote(a);
    command.push_back(a);
  }
  cmd += " " + shell_quote(script_path.string());
  command.push_back(script_path.string());
  // Refused, nothing is submitted: the script and manifest stay for a look, with no record.
  int code = 0;
  const std::string printed = run_child(cmd, "sbatch", &code);
  const std::string first = printed.substr(0, printed.find('\n'));
  if (code == 124 || code == 137) {  // timeout's TERM, or the KILL after it
    throw ConfigError("sbatch did not answer in " + std::to_string(o.sbatch_timeout) +
                      " s (is slurmctld up? allowed: a cluster that answers, or a longer "
                      "--sbatch-timeout)");
  }
  if (code != 0) throw ConfigError("sbatch refused the job: " + first);
  const std::string job = first.substr(0, first.find(';'));  // "<id>[;<cluster>]"
  if (job.empty() || job.find_first_not_of("0123456789") != std::string::npos) {
    throw ConfigError("sbatch: no job id in what it printed: " + first);
  }
  const nlohmann::json record = {{"submission", n},
                                 {"job_id", job},
                                 {"submitted", utc_now()},
                                 {"tasks", tasks},
                                 {"runs", left.size()},
                                 {"script", script_path.string()},
                                 {"manifest", manifest.string()},
                                 {"command", command},
                                 {"sbatch_printed", printed}};
  write_file_atomic((dir / ("submission-" + std::to_string(n) + ".json")).string(),
                    record.dump(1) + "\n");
  std::printf(
      "sweep %s: submitted job %s, %zu array tasks (%zu runs, up to %zu per task)\n"
      "  follow:  td3sim sweep %s --out %s --status   (or: squeue -j %s)\n"
      "  logs:    %s/logs/%s_<index>.out and %s/logs/\n"
      "  stop:    scancel %s   (runs checkpoint; submitting again resumes them)\n",
      sweep.name.c_str(), job.c_str(), tasks, left.size(), per, sweep_file.c_str(),
      sweep.out.c_str(), job.c_str(), dir.c_str(), job.c_str(), sweep.out.c_str(), job.c_str());
  return 0;
}

std::vector<SweepRun> slurm_task_runs(const SweepConfig& sweep, const std::string& manifest,
                                      int task) {
  nlohmann::json m;
  try {
    m = read_json(manifest);
  } catch (const nlohmann::json::exception& e) {
    throw ConfigError("--slurm-task " + manifest + ": not a manifest (" + e.what() + ")");
  } catch (const FileError& e) {
    throw ConfigError(std::string("--slurm-task: ") + e.what());
  }
  const auto text_at = [&](const char* key) {
    return m.is_object() && m.contains(key) && m[key].is_string() ? m[key].get<std::string>()
                                                                  : std::string("?");
  };
  const std::string digest = hex(sweep_digest(sweep));
  if (text_at("digest") != digest) {
    throw ConfigError("--slurm-task " + manifest + ": written for another version of sweep " +
                      printable(text_at("name"), 60) + " (digest " +
                      printable(text_at("digest"), 20) + "; the sweep file now gives " + digest +
                      "); allowed: the sweep file it was submitted with (resubmit with "
                      "td3sim sweep FILE --backend slurm)");
  }
  // The digest matches, so the manifest is ours unless it was edited: check its form anyway.
  const nlohmann::json& tasks = m.contains("tasks") ? m["tasks"] : nlohmann::json();
  bool well_formed = tasks.is_array() && !tasks.empty();
  for (const auto& t : tasks) {
    well_formed = well_formed && t.is_array();
    for (const auto& label : t) well_formed = well_formed && label.is_string();
  }
  if (!well_formed) {
    throw ConfigError("--slurm-task " + manifest +
                      ": 'tasks' is not a non-empty list of lists of run names (the manifest was "
                      "changed; resubmit with td3sim sweep FILE --backend slurm)");
  }
  if (task < 0 || static_cast<size_t>(task) >= tasks.size()) {
    throw ConfigError("SLURM_ARRAY_TASK_ID=" + std::to_string(task) + ": no such task in " +
                      manifest + " (allowed: 0 to " + std::to_string(tasks.size() - 1) + ")");
  }
  std::map<std::string, SweepRun> by_label;
  for (const SweepRun& r : sweep_runs(sweep)) by_label[r.label()] = r;
  std::vector<SweepRun> mine;
  for (const auto& label : tasks[task]) {
    const auto it = by_label.find(label.get<std::string>());
    if (it == by_label.end()) {
      throw ConfigError("--slurm-task " + manifest + ": run " + label.get<std::string>() +
                        " is not a run of sweep " + sweep.name);
    }
    mine.push_back(it->second);
  }
  return mine;
}

std::map<std::string, SlurmTaskView> slurm_view(const SweepConfig& sweep) {
  const fs::path dir = fs::path(sweep.out) / "slurm";
  std::map<std::string, SlurmTaskView> view;
  const auto records = submissions(dir);
  std::vector<std::string> jobs;
  for (const auto& [n, record] : records) jobs.push_back(record.value("job_id", ""));
  const std::map<std::string, std::string> queued = queued_tasks(jobs);
  for (const auto& [n, record] : records) {  // oldest first: the latest submission wins
    const std::string job = record.value("job_id", "");
    const auto text = read_if_regular(record["manifest"].get<std::string>());
    const nlohmann::json manifest =
        text ? nlohmann::json::parse(*text, nullptr, false) : nlohmann::json();
    if (!manifest.is_object() || !manifest.contains("tasks") || !manifest["tasks"].is_array()) {
      continue;  // gone or damaged: its tasks' states are unknown, and so shown as the runs' own
    }
    std::map<std::string, std::string> ended;
    bool asked = false;
    const nlohmann::json& tasks = manifest["tasks"];
    for (size_t t = 0; t < tasks.size(); ++t) {
      if (!tasks[t].is_array()) continue;
      const std::string id = job + "_" + std::to_string(t);
      std::string state;
      if (const auto q = queued.find(id); q != queued.end()) {
        state = q->second;
      } else {
        if (!asked) ended = finished_tasks(job), asked = true;
        if (const auto e = ended.find(id); e != ended.end()) state = e->second;
      }
      for (const auto& label : tasks[t]) {
        if (!label.is_string()) continue;
        view[label.get<std::string>()] = {id, state, (dir / "logs" / (id + ".out")).string()};
      }
    }
  }
  return view;
}

}  // namespace td3sim
