#include "io/checkpoint.h"

#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

#include "config/config.h"
#include "io/files.h"
#include "io/npy.h"

namespace td3sim {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

constexpr const char* kFormat = "td3sim-checkpoint-2";
constexpr const char* kFormat1 = "td3sim-checkpoint-1";  // no checksums; still read

std::string hex(uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016" PRIx64, v);
  return buf;
}

// The checksum of a manifest: over its text without the checksum itself. nlohmann's dump is
// deterministic (sorted keys, shortest round-trip doubles), so a parsed manifest gives it again.
std::string manifest_checksum(json m) {
  m.erase("checksum");
  return hex(fnv1a64(m.dump()));
}

std::string shape_text(const std::vector<int64_t>& shape) {
  std::string s = "(";
  for (size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + (shape.size() == 1 ? ",)" : ")");
}

}  // namespace

bool has_checkpoint(const std::string& run_dir) {
  std::error_code ec;
  for (const char* name : {"checkpoint", "checkpoint.tmp", "checkpoint.old"}) {
    if (fs::exists(fs::path(run_dir) / name / "manifest.json", ec)) return true;
  }
  return false;
}

// ---- writing --------------------------------------------------------------------------------

CheckpointWriter::CheckpointWriter(const std::string& run_dir)
    : run_dir_(run_dir), tmp_((fs::path(run_dir) / "checkpoint.tmp").string()) {
  fs::remove_all(tmp_);
  fs::create_directories(tmp_);
}

CheckpointWriter::~CheckpointWriter() {
  if (complete_) return;
  std::error_code ec;
  fs::remove_all(tmp_, ec);
}

template <class T>
void CheckpointWriter::add(const std::string& name, const T* data,
                           const std::vector<int64_t>& shape) {
  const std::string bytes = npy_bytes(data, shape);
  write_file_durably((fs::path(tmp_) / (name + ".npy")).string(), bytes);
  files_[name + ".npy"] = {{"shape", shape}, {"fnv1a64", hex(fnv1a64(bytes))}};
}

void CheckpointWriter::commit(const json& state) {
  json m = {{"format", kFormat}, {"files", files_}, {"state", state}};
  m["checksum"] = manifest_checksum(m);
  // Doubles go through JSON as their exact shortest round-trip text.
  write_file_durably((fs::path(tmp_) / "manifest.json").string(), m.dump(2) + "\n");
  fsync_directory(tmp_);
  complete_ = true;

  const fs::path final_dir = fs::path(run_dir_) / "checkpoint";
  const fs::path old = fs::path(run_dir_) / "checkpoint.old";
  fs::remove_all(old);
  if (fs::exists(final_dir)) fs::rename(final_dir, old);
  fs::rename(tmp_, final_dir);
  fsync_directory(run_dir_);
  fs::remove_all(old);
}

template void CheckpointWriter::add<float>(const std::string&, const float*,
                                           const std::vector<int64_t>&);
template void CheckpointWriter::add<double>(const std::string&, const double*,
                                            const std::vector<int64_t>&);

// ---- reading --------------------------------------------------------------------------------

Checkpoint Checkpoint::read(const std::string& dir) {
  Checkpoint c;
  c.dir_ = dir;
  const fs::path manifest_path = fs::path(c.dir_) / "manifest.json";
  json m;
  try {
    m = json::parse(read_file(manifest_path.string()));
  } catch (const std::exception& e) {  // unreadable, or not JSON
    throw ConfigError("--resume: " + manifest_path.string() + ": " + e.what());
  }
  const std::string format = m.is_object() ? m.value("format", "") : "";
  if (format == kFormat1) {
    c.format_ = 1;
    c.state_ = m;
    if (!m["files"].is_array()) c.refuse("'files' is not a list");
    for (const json& f : m["files"]) {
      const std::string name = f.is_string() ? f.get<std::string>() : "";
      if (name.empty() || name.find('/') != std::string::npos) c.refuse("a bad file name");
      try {
        c.files_[name] = read_file((fs::path(c.dir_) / name).string());
      } catch (const std::runtime_error& e) {
        throw ConfigError("--resume: " + std::string(e.what()));
      }
    }
    return c;
  }
  if (format != kFormat) {
    throw ConfigError("--resume: '" + c.dir_ + "' is not a td3sim checkpoint (allowed: " + kFormat +
                      " or " + kFormat1 + ")");
  }
  c.format_ = 2;
  if (!m["checksum"].is_string() || m["checksum"].get<std::string>() != manifest_checksum(m)) {
    c.refuse("its checksum does not match its contents (the file is corrupt)");
  }
  c.state_ = m["state"];
  if (!m["files"].is_object()) c.refuse("'files' is not an object");
  for (const auto& [name, entry] : m["files"].items()) {
    if (name.find('/') != std::string::npos || !entry.is_object()) {
      c.refuse("a bad entry for file '" + name + "'");
    }
    const std::string path = (fs::path(c.dir_) / name).string();
    std::string bytes;
    try {
      bytes = read_file(path);
    } catch (const std::runtime_error& e) {
      throw ConfigError("--resume: " + std::string(e.what()));
    }
    if (hex(fnv1a64(bytes)) != entry.value("fnv1a64", "")) {
      throw ConfigError("--resume: " + path +
                        ": checksum mismatch (the file is corrupt or was changed)");
    }
    c.files_[name] = std::move(bytes);
  }
  return c;
}

Checkpoint Checkpoint::load(const std::string& run_dir) {
  // A run directory: checkpoint/, or after a swap cut short the newest complete one left.
  const fs::path root(run_dir);
  std::error_code ec;
  if (fs::exists(root / "checkpoint" / "manifest.json", ec)) {
    return read((root / "checkpoint").string());
  }
  if (fs::exists(root / "checkpoint", ec)) {
    throw ConfigError("--resume: '" + (root / "checkpoint").string() +
                      "' has no manifest.json (it is not a complete checkpoint)");
  }
  Checkpoint best;
  bool found = false;
  std::string why;
  for (const char* name : {"checkpoint.tmp", "checkpoint.old"}) {
    if (!fs::exists(root / name / "manifest.json", ec)) continue;
    try {
      Checkpoint c = read((root / name).string());
      if (!found || c.integer("step", 0, std::numeric_limits<int64_t>::max()) >
                        best.integer("step", 0, std::numeric_limits<int64_t>::max())) {
        best = std::move(c);
        found = true;
      }
    } catch (const ConfigError& e) {
      why += std::string(why.empty() ? "" : "; ") + e.what();
    }
  }
  if (found) return best;
  throw ConfigError(
      "--resume: no checkpoint in '" + run_dir + "'" +
      (why.empty() ? std::string(" (checkpoint/manifest.json not found)") : " (" + why + ")"));
}

template <class T>
std::vector<T> Checkpoint::array(const std::string& name, const std::vector<int64_t>& shape,
                                 bool may_be_empty) const {
  const std::string file = name + ".npy";
  const std::string path = (fs::path(dir_) / file).string();
  const auto it = files_.find(file);
  if (it == files_.end()) refuse("it lists no " + file);
  NpyArray<T> a;
  try {
    a = parse_npy<T>(it->second, path);
  } catch (const std::runtime_error& e) {
    throw ConfigError("--resume: " + std::string(e.what()));
  }
  if (a.shape != shape && !(may_be_empty && a.shape == std::vector<int64_t>{0, 0})) {
    throw ConfigError("--resume: " + path + " has shape " + shape_text(a.shape) +
                      ", this run's config needs " + shape_text(shape) +
                      " (the checkpoint does not fit the config)");
  }
  return std::move(a.data);
}

template std::vector<float> Checkpoint::array<float>(const std::string&,
                                                     const std::vector<int64_t>&, bool) const;
template std::vector<double> Checkpoint::array<double>(const std::string&,
                                                       const std::vector<int64_t>&, bool) const;

bool Checkpoint::has(const std::string& key) const {
  const json* v = &state_;
  for (size_t start = 0; start <= key.size();) {
    const size_t dot = std::min(key.find('.', start), key.size());
    const std::string part = key.substr(start, dot - start);
    if (!v->is_object() || !v->contains(part)) return false;
    v = &(*v)[part];
    start = dot + 1;
  }
  return true;
}

const json& Checkpoint::value(const std::string& key) const {
  if (!has(key)) refuse("no '" + key + "'");
  const json* v = &state_;
  for (size_t start = 0; start <= key.size();) {
    const size_t dot = std::min(key.find('.', start), key.size());
    v = &(*v)[key.substr(start, dot - start)];
    start = dot + 1;
  }
  return *v;
}

int64_t Checkpoint::integer(const std::string& key, int64_t lo, int64_t hi) const {
  const json& v = value(key);
  if (!v.is_number_integer()) refuse("'" + key + "' is not an integer");
  const int64_t i = v.is_number_unsigned() && v.get<uint64_t>() > uint64_t(INT64_MAX)
                        ? INT64_MAX
                        : v.get<int64_t>();
  if (i < lo || i > hi) {
    refuse("'" + key + "' is " + std::to_string(i) + " (allowed: " + std::to_string(lo) + " to " +
           std::to_string(hi) + " for this run's config)");
  }
  return i;
}

double Checkpoint::number(const std::string& key) const {
  const json& v = value(key);
  if (v.is_null()) return -std::numeric_limits<double>::infinity();
  if (!v.is_number()) refuse("'" + key + "' is not a number");
  return v.get<double>();
}

std::string Checkpoint::text(const std::string& key) const {
  const json& v = value(key);
  if (!v.is_string()) refuse("'" + key + "' is not a string");
  return v.get<std::string>();
}

void Checkpoint::refuse(const std::string& what) const {
  throw ConfigError("--resume: " + (fs::path(dir_) / "manifest.json").string() + ": " + what);
}

}  // namespace td3sim
