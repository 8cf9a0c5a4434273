#pragma once
// A run directory: created before any result is written, refused when it already holds results
// (so nothing written earlier is lost), and given the effective config first.

#include <memory>
#include <string>

#include "config/config.h"
#include "io/files.h"  // write_file_atomic

namespace td3sim {

// A run directory held by this process (files.h's RunDirLock) for as long as `lock` lives.
struct RunDir {
  std::string path;
  std::unique_ptr<RunDirLock> lock;
};

// Creates the run directory of `config` for `command` (config.out_dir, or
// runs/<command>_<env>_seed<seed>), locks it and writes config.yaml into it. A directory that
// exists and holds results is refused with ConfigError unless `force` is set; one in use by
// another process is refused with RunDirInUse.
RunDir prepare_run_dir(const Config& config, const std::string& command, bool force);

// The keys a resumed run may change: its budget and how it reports, never what it computes.
const std::vector<std::string>& keys_a_resume_may_change();

// Refuses (ConfigError) a resume whose effective config `resumed` differs from the run's own
// `stored` one in any key other than keys_a_resume_may_change(), naming the first such key.
void check_resume_config(const Config& stored, const Config& resumed);

}  // namespace td3sim
