#pragma once
// A training run's checkpoint, <run>/checkpoint/: one .npy file per array and manifest.json,
// which holds the run's scalars ("state"), each file's shape and FNV-1a checksum, and a checksum
// of itself. Written durably (files.h) into checkpoint.tmp/, then swapped in by two renames
// (checkpoint → checkpoint.old, checkpoint.tmp → checkpoint); a swap cut short by kill -9 is
// recovered on load by taking the newest complete one of checkpoint.tmp/ and checkpoint.old/.
// Loading verifies every checksum and every shape before anything is used, so a corrupt or
// mismatched checkpoint is refused with one line naming the file (ConfigError).

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace td3sim {

// Whether <run_dir> holds a checkpoint to resume, swapped in or left by an interrupted swap.
bool has_checkpoint(const std::string& run_dir);

class CheckpointWriter {
 public:
  // Starts a new checkpoint of `run_dir` in <run_dir>/checkpoint.tmp/.
  explicit CheckpointWriter(const std::string& run_dir);
  // A checkpoint never committed (a write failed) is removed; the last complete one stays.
  ~CheckpointWriter();
  CheckpointWriter(const CheckpointWriter&) = delete;
  CheckpointWriter& operator=(const CheckpointWriter&) = delete;

  // Adds `name`.npy; T: float or double.
  template <class T>
  void add(const std::string& name, const T* data, const std::vector<int64_t>& shape);

  // Writes manifest.json with `state` and swaps the new checkpoint in.
  void commit(const nlohmann::json& state);

 private:
  std::string run_dir_, tmp_;
  nlohmann::json files_ = nlohmann::json::object();
  bool complete_ = false;  // manifest written: from here on checkpoint.tmp is a whole checkpoint
};

// A checkpoint read into memory and verified.
class Checkpoint {
 public:
  // The checkpoint of `run_dir` (see the header comment for which one); ConfigError when there
  // is none, or when a file is missing, cut short or fails its checksum.
  static Checkpoint load(const std::string& run_dir);

  // The array `name` with exactly `shape` (or, when `may_be_empty`, shape (0, 0)); ConfigError
  // naming the file and both shapes if not.
  template <class T>
  std::vector<T> array(const std::string& name, const std::vector<int64_t>& shape,
                       bool may_be_empty = false) const;

  // The state value at `key` ("agent.replay_size"); ConfigError naming the key when it is
  // missing or of another type, or (integers) outside [lo, hi].
  int64_t integer(const std::string& key, int64_t lo, int64_t hi) const;
  double number(const std::string& key) const;  // null reads as −∞ ("no value yet")
  std::string text(const std::string& key) const;
  const nlohmann::json& value(const std::string& key) const;
  bool has(const std::string& key) const;

  const std::string& dir() const { return dir_; }  // the directory read
  int format() const { return format_; }

  // ConfigError("<dir>/manifest.json: what").
  [[noreturn]] void refuse(const std::string& what) const;

 private:
  static Checkpoint read(const std::string& dir);  // one checkpoint directory, verified

  std::string dir_;
  int format_ = 0;
  nlohmann::json state_;
  std::map<std::string, std::string> files_;  // name → the file's bytes, verified
};

}  // namespace td3sim
