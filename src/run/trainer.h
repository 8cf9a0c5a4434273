#pragma once
// The trainer behind `td3sim run` (train.h): the host loop of Algorithm 1 around the golden agent
// or the SystemC top (env::AgentPort), evaluations, per-episode metrics and the run directory's
// files (trainer.cc), and its checkpoints and bit-exact resume (trainer_checkpoint.cc). Internal to
// src/run/.

#include <filesystem>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "accelerator/engine.h"
#include "config/config.h"
#include "env_bridge/host_loop.h"
#include "io/checkpoint.h"
#include "run/train.h"
#include "top/td3lite_top.h"

namespace td3sim {

inline constexpr const char* kMetricsHeader = "episode,step,return,length,terminated,truncated\n";
inline constexpr const char* kEvalHeader =
    "step,mean_return,std_return,min_return,max_return,mean_length\n";
std::string cycles_header();

// JSON has no infinities: "no value yet" (−∞) is stored as null (Checkpoint::number reads it).
nlohmann::json finite_or_null(double v);
// Keeps the first `rows` data rows (after the header) of a CSV file: what a checkpoint saw.
void truncate_csv(const std::filesystem::path& path, int64_t rows);
// trace.path, or where the command puts its trace by default.
std::string trace_path(const Config& c, const std::filesystem::path& fallback);
// The one bound of a symmetric action box (EnvError otherwise).
float max_action(const env::Environment& env);

class Trainer {
 public:
  Trainer(const Config& config, const std::string& dir)
      : config_(config),
        dir_(dir),
        env_(env::Environment::make(config.env)),
        eval_env_(env::Environment::make(config.env)),
        agent_(config.td3, env_->spec().obs_dim, env_->spec().act_dim, max_action(*env_),
               config.seed),
        golden_(agent_),
        datapath_(agent_) {
    if (config.run.model == "systemc") {
      top_ = std::make_unique<Td3liteTop>("td3lite", implemented(config), datapath_,
                                          trace_path(config, dir_ / "trace.vcd"));
      top_->keep_records(true);  // cycles.csv
    }
    port_ = top_ ? static_cast<env::AgentPort*>(top_.get()) : &golden_;
  }

  bool run(const TrainOptions& options);

 private:
  bool loop(const TrainOptions& options);

  // run.steps reached, or run.episodes training episodes ended (when given).
  bool budget_spent() const;

  void end_episode(bool terminated, bool truncated);

  // cycles.csv's rows for the iterations the accelerator has completed since (every
  // cycles_every-th training iteration: its own commands' cycles and its host step's time).
  void write_cycles_rows();
  void fence();  // the port's fence, then the rows of the iterations it completed

  void evaluate();

  // Checked, not synced: a checkpoint syncs the rows it counts, and a resume cuts the rest.
  void append(const char* file, const std::string& row);

  void show_progress(double seconds, int64_t steps_done);

  void write_summary(double seconds, int64_t steps_done);

  // ---- checkpoints ---------------------------------------------------------------------------

  template <class Fn>
  void for_each_layer(Fn&& fn) {
    auto stack_layers = [](td3::Stack<float>& s) {
      std::vector<td3::Dense<float>*> v;
      for (auto& d : s.layers()) v.push_back(&d);
      return v;
    };
    const std::pair<std::string, std::vector<td3::Dense<float>*>> nets[] = {
        {"actor", stack_layers(agent_.actor())},
        {"actor_target", stack_layers(agent_.actor_target())},
        {"critic", agent_.critic().layers()},
        {"critic_target", agent_.critic_target().layers()}};
    for (const auto& [net, layers] : nets) {
      for (size_t l = 0; l < layers.size(); ++l) fn(net + "_l" + std::to_string(l), *layers[l]);
    }
  }

  // Every matrix of a layer, by the suffix of its file name, with the parameter whose shape it
  // has. Optimizer states are allocated at their first update, so they may also be empty.
  struct Matrix {
    const char* suffix;
    td3::Mat<float>* m;
    const td3::Mat<float>* shape_of;
  };
  static std::vector<Matrix> matrices(td3::Dense<float>& d);

  std::vector<const char*> csv_files() const;

  // What a checkpoint holds, taken in memory: the manifest's state and every array but the
  // replay buffer's, which stays in the live buffer. `kept` holds the rows of the slots the next
  // `protect` stores will overwrite, as they were, so that the buffer of the moment of the
  // snapshot can still be written after them.
  struct Snapshot {
    template <class T>
    struct Array {
      std::string name;
      std::vector<int64_t> shape;
      std::vector<T> values;
    };
    nlohmann::json state;
    std::vector<Array<float>> floats;
    std::vector<Array<double>> doubles;
    int64_t step = 0, replay_size = 0;
    std::vector<std::pair<int, std::vector<float>>> kept;  // slot → packed transition
  };
  Snapshot capture(int64_t protect);
  // Copies one slot's transition (packed as td3::pack_transition) out of or into the buffer.
  static void rows(td3::ReplayBuffer& rb, int slot, float* packed, bool to_buffer);
  void write_checkpoint(const Snapshot& s);
  // A checkpoint of the run as it is now.
  void save_checkpoint() { write_checkpoint(capture(0)); }

  // The overlapped flow keeps training in flight across the host's steps, and the accelerator's
  // timeline of an iteration depends on what is still running from the one before. Only where
  // the host waits for the accelerator anyway (a fence at an evaluation or checkpoint step) is
  // its state the whole state, so a checkpoint there resumes bit for bit; `drained_` is the
  // latest such point, and a stop between two of them writes it (the resume recomputes the
  // steps since). The sequential flow and the golden agent have nothing in flight at any step.
  bool in_flight() const;
  bool fences_at(int64_t step) const;  // an evaluation or checkpoint step: the host waits there
  void mark_drained();                 // a snapshot of now as `drained_` (after a fence)
  std::unique_ptr<Snapshot> drained_;

  static std::vector<std::pair<std::string, std::vector<double>*>> env_vectors(env::EnvState& es);

  // Reads the checkpoint into this trainer. Everything is verified (checksums, every shape and
  // count against this run's config, the CSV files' rows) before anything on disk is touched;
  // only then are config.yaml written and the CSV files cut back to the checkpoint's rows.
  void load_checkpoint();

  void restore(const Checkpoint& c);

  // A CSV file that holds its header and at least the `rows` data rows a checkpoint counted.
  void check_csv(const std::string& file, int64_t rows) const;

  std::string header_of(const std::string& file) const;

  Config config_;
  std::filesystem::path dir_;
  std::unique_ptr<env::Environment> env_, eval_env_;
  td3::Agent agent_;
  env::GoldenPort golden_;
  td3::AgentDatapath datapath_;      // what the top's accelerator computes: the agent
  std::unique_ptr<Td3liteTop> top_;  // --model systemc
  env::AgentPort* port_;             // the top, or the golden agent
  std::vector<float> obs_;
  std::vector<std::pair<std::string, int64_t>> csv_rows_;  // a resumed checkpoint's row counts
  int64_t step_ = 0, episode_ = 0, metrics_rows_ = 0, eval_rows_ = 0, cycles_rows_ = 0;
  int64_t first_episode_ = 0;  // episodes ended before this session (the ETA's rate)
  double episode_return_ = 0.0;
  int episode_length_ = 0;
  double last_return_ = 0.0, last_eval_ = 0.0;
  double max_train_return_ = -std::numeric_limits<double>::infinity();
  double best_eval_ = -std::numeric_limits<double>::infinity();
};

}  // namespace td3sim
