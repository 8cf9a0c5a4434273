#pragma once
// The run configuration: YAML read and validated in one place (config.cc) into the plain
// per-module structs below. A run config composes an environment config (`env: envs/X.yaml`)
// and a hardware config (`hw: hw/Y.yaml`), both resolved against the run config's folder;
// `--set a.b.c=value` then overrides any key. Any map in a config file may start from another
// file with `include: FILE` (relative to the file it is written in); its own keys win, maps merge
// key by key. Bad input throws ConfigError with one line that names the source (the file and line
// where the key is written, or the command-line option), the key path, the value and what is
// allowed.
//
// Every YAML file and --set value is read strictly: one document, each key once in a map, keys
// that are names, at most kMaxYamlDepth levels of nesting and kMaxYamlValues values.

#include <cstdint>
#include <map>
#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <stdexcept>
#include <string>
#include <vector>

// Plain C++ only: the modules' parameter structs, not the modules (no SystemC here).
#include "config/input.h"
#include "env_bridge/environment.h"
#include "env_bridge/pcie_config.h"
#include "modules/costs.h"
#include "modules/params.h"
#include "modules/systolic_array_core.h"
#include "modules/timing_closure.h"
#include "td3/agent.h"

namespace td3sim {

// The host's side of a full iteration (configs/hw/*.yaml, key host).
struct HostConfig {
  std::string step_time = "config";  // config: env.host_step_us per step (reproducible FIPS);
                                     // measured: each MuJoCo step's own wall time
};

// The accelerator (configs/hw/*.yaml): one struct per module, read and checked in config.cc.
struct HwConfig {
  double clock_mhz = 160.0;      // the requested kernel clock (the paper's TD3lite runs at 160 MHz)
  modules::TimingConfig timing;  // the clock it closes at (modules/timing_closure.h)
  // Not a config key: the clock the implemented design runs at (implemented(), in
  // accelerator/engine.h); 0: clock_mhz.
  double achieved_mhz = 0;
  modules::ArrayConfig array;                          // systolic_array
  modules::ConverterConfig converter;                  // fp_bfp_converter
  modules::BramConfig weight_buffer{4096, 32, 16, 2};  // bram_buffer: weights, targets, optimizer
  modules::BramConfig intermediate_buffer{4096, 32, 16, 2};  // activations, deltas, batch
  modules::BramConfig gradient_buffer{1024, 32, 16, 2};      // weight gradients until the WU
  modules::HbmConfig hbm;                                    // hbm_replay_buffer
  modules::FpUnitConfig loss_unit{1, 1, 1, 1, 12};           // the paper: one multiplier, one adder
  modules::FpUnitConfig wuu{2, 1, 1, 1, 12};       // the paper: two multipliers, one adder
  modules::NoiseConfig noise;                      // lfsr_noise
  env::PcieConfig pcie;                            // pcie_bridge
  HostConfig host;                                 // the host loop
  modules::Flow flow = modules::Flow::sequential;  // controller: the paper's flow, or overlapped
  modules::WeightUpdate weight_update = modules::WeightUpdate::after_backprop;  // or layerwise
  modules::ResourceCosts resources;  // resource cost table (configs/hw/costs/resources.yaml)
  modules::EnergyCosts energy;       // energy table (configs/hw/costs/energy.yaml)
  modules::DeviceConfig device;      // the FPGA the design must fit
};

// `td3sim rollout`: play fixed policies in an environment, no learning.
struct RolloutConfig {
  std::string policy = "random";  // random (uniform in the action box) | zero | sine
  int episodes = 3;               // episodes to play
};

// `td3sim run`: a learning run.
struct RunConfig {
  std::string model = "systemc";      // systemc: through the modelled accelerator;
                                      // functional: the golden agent alone (no timing)
  int64_t steps = 1000000;            // environment steps (one full iteration each)
  int64_t episodes = 0;               // also stop after N training episodes (0: steps only)
  int64_t eval_every = 5000;          // evaluate the deterministic policy every N steps
  int eval_episodes = 10;             // episodes per evaluation
  int64_t checkpoint_every = 100000;  // checkpoint every N steps (0: only at the end)
  double progress_seconds = 1.0;      // how often the progress line is refreshed
  int64_t cycles_every = 1;           // systemc: a cycles.csv row every N training iterations
};

struct Config {
  uint64_t seed = 0;    // seeds every random stream of the run
  std::string out_dir;  // run directory; empty: runs/<command>_<env>_seed<seed>
  env::EnvConfig env;   // the environment (configs/envs/)
  HwConfig hw;          // the accelerator (configs/hw/)
  td3::Td3Config td3;  // the agent: hyperparameters, critic topology, number formats (configs/td3/)
  RunConfig run;
  RolloutConfig rollout;
  modules::TraceConfig trace;  // VCD of a window of iterations (systemc model)
};

// One `--set key.path=value` (or an option that stands for one, such as --seed).
struct Override {
  std::string key_path;
  std::string value;   // parsed as YAML, so 3, 0.5, true and text all work
  std::string source;  // how the user wrote it, for error messages
};

// Files that replace a run config's own includes (`env:`, `hw:`, `td3:`); empty: keep them.
struct Includes {
  std::string env, hw, td3;
};

// A run config composed once: its files read and their includes merged, to be loaded with
// many sets of overrides as load_config loads it, without reading a file again (td3sim dse
// loads thousands of designs from one). Copies share the composed tree, which is never changed.
class ComposedConfig {
 public:
  ComposedConfig(const std::string& path, const Includes& includes = {});
  // The config with `overrides` applied, validated and its defaults filled (load_config).
  Config load(const std::vector<Override>& overrides = {}) const;

 private:
  struct Tree;
  std::shared_ptr<const Tree> tree_;
};

// Loads `path`, composes its env/hw/td3 includes, applies the overrides, validates and fills
// every default.
Config load_config(const std::string& path, const std::vector<Override>& overrides = {},
                   const Includes& includes = {});

// The file that --env, --variant or --hw NAME stands for: <folder>/NAME.yaml beside the run
// config `run_config`, else in the shipped configs (folder: envs, td3 or hw). ConfigError
// "<source>: no such ... (allowed: the shipped names)" when neither exists.
std::string find_named_config(const std::string& run_config, const std::string& folder,
                              const std::string& name, const std::string& source);

// The calibrated design of a shipped variant, as an --hw name: the design of the shipped
// calibration (configs/calibration/u50.yaml) whose variant it is ("u50/td3_ori" for td3_ori,
// "u50/td3lite" for bfp12_ts1); "" for a variant without one (bfp10, ts2, ...).
std::string calibrated_design(const std::string& variant);
// The accelerator config a run of `variant` gets when no --hw is given: on the shipped default
// run config, the variant's calibrated design where it has one; else "" (the run config's).
std::string default_design(const std::string& run_config, const std::string& variant);

// The same for an environment named by a command-line `option` (--env): first ConfigError
// "<option> NAME: unknown environment ... (allowed: ...)" when td3sim has no such environment.
std::string find_env_config(const std::string& run_config, const std::string& name,
                            const std::string& option);

// `td3sim sweep FILE`: variants × environments × seeds, each a `td3sim run` of `steps` steps
// (configs/sweeps/*.yaml).
struct SweepConfig {
  std::string name;                   // the sweep's name
  std::vector<std::string> envs;      // configs/envs/ names
  std::vector<std::string> variants;  // configs/td3/ names
  std::vector<uint64_t> seeds;
  int64_t steps = 0;     // environment steps per run (with episodes: the most)
  int64_t episodes = 0;  // training episodes per run (0: steps only)
  std::string config;    // base run config; empty: the shipped default
  std::vector<std::pair<std::string, std::string>> set;  // KEY=VALUE for every run (--set)
  std::string out;  // where the runs go; empty: runs/sweeps/<name>
};

// Loads and checks a sweep file (ConfigError naming file:line, key, value and what is allowed),
// and loads every (env, variant)'s effective config as its runs will, so that a bad `set:` key
// or `config:` file fails here.
SweepConfig load_sweep(const std::string& path);

// A small YAML file of top-level keys (sweep files), read as strictly as run configs and
// with the same messages: only the keys `known`, and each getter checks its key's type and what
// is allowed, naming file:line, key and value.
class KeyFile {
 public:
  // `kind` names the file in messages ("sweep file").
  KeyFile(const std::string& path, const std::string& kind, std::vector<std::string> known);
  ~KeyFile();

  const std::string& path() const { return path_; }
  bool has(const char* key) const;
  std::string where(const char* key) const;  // file:line of the key; the file when absent
  std::string text(const char* key, const std::string& fallback) const;
  std::string choice(const char* key, const std::vector<std::string>& allowed,
                     const std::string& fallback) const;
  std::string file_name(const char* key, const std::string& fallback) const;  // path_problem
  // `name:`, which names files (name_problem); `fallback` (the file's stem) when absent. A
  // fallback that is no name is refused too, naming the file.
  std::string name(const std::string& fallback) const;
  int64_t integer(const char* key, int64_t lo, int64_t hi) const;  // required
  int64_t integer(const char* key, int64_t lo, int64_t hi, int64_t fallback) const;
  // A required non-empty list; `allowed` empty: any text.
  std::vector<std::string> names(const char* key, const std::vector<std::string>& allowed) const;
  std::vector<uint64_t> unsigned_integers(const char* key) const;  // a required non-empty list
  // KEY: VALUE config settings (nested maps give dotted keys), each with its file:line as source.
  std::vector<Override> settings(const char* key) const;
  // KEY: [values] (a required non-empty map of non-empty lists), values as YAML text.
  struct Axis {
    std::string key;
    std::vector<std::string> values;
    std::string where;
  };
  std::vector<Axis> lists(const char* key) const;

 private:
  struct Tree;
  std::string path_;
  std::unique_ptr<Tree> tree_;
};

// The effective, fully resolved config as YAML (written into every run directory); loading
// it again gives the same Config.
std::string to_yaml(const Config& config);
// The same as JSON, key for key (`td3sim config`; the Python module, hierarchy.json).
nlohmann::json to_json(const Config& config);

// The folder of the shipped configs (configs/), and its default run config.
std::string default_config_dir();
std::string default_config_path();

}  // namespace td3sim
