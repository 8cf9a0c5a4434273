#include <algorithm>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "config/config.h"
#include "config/config_reader.h"

namespace td3sim {

namespace fs = std::filesystem;
using namespace config_detail;

// ---- sweep files --------------------------------------------------------------------

struct KeyFile::Tree {
  Item root;
};

KeyFile::KeyFile(const std::string& path, const std::string& kind, std::vector<std::string> known)
    : path_(path), tree_(std::make_unique<Tree>()) {
  tree_->root = item_of("", load_file(path, kind, ""), {path, 0}, true);
  Reader reader(tree_->root, "");
  for (const std::string& key : known) reader.allow(key);
  reader.finish();
}

KeyFile::~KeyFile() = default;

bool KeyFile::has(const char* key) const {
  return tree_->root.find(key) != nullptr;
}

std::string KeyFile::where(const char* key) const {
  const Item* item = tree_->root.find(key);
  return item != nullptr ? item->origin.text() : path_;
}

std::string KeyFile::text(const char* key, const std::string& fallback) const {
  std::string v = fallback;
  Reader(tree_->root, "").field(key, v);
  return v;
}

std::string KeyFile::choice(const char* key, const std::vector<std::string>& allowed,
                            const std::string& fallback) const {
  std::string v = fallback;
  Reader(tree_->root, "").field(key, v, OneOf{allowed});
  return v;
}

std::string KeyFile::file_name(const char* key, const std::string& fallback) const {
  std::string v = fallback;
  Reader(tree_->root, "").field(key, v, FileName{});
  return v;
}

std::string KeyFile::name(const std::string& fallback) const {
  if (!has("name")) {
    if (const std::string problem = name_problem(fallback); !problem.empty()) {
      throw ConfigError(path_ + ": no 'name:', and the file's name '" + printable(fallback, 40) +
                        "' " + problem + "; give one with 'name:'");
    }
  }
  std::string v = fallback;
  Reader(tree_->root, "").field("name", v, Name{});
  return v;
}

int64_t KeyFile::integer(const char* key, int64_t lo, int64_t hi) const {
  if (!has(key)) {
    throw ConfigError(path_ + ": " + key + ": missing (allowed: an integer from " +
                      std::to_string(lo) + " to " + std::to_string(hi) + ")");
  }
  return integer(key, lo, hi, 0);
}

int64_t KeyFile::integer(const char* key, int64_t lo, int64_t hi, int64_t fallback) const {
  int64_t v = fallback;
  Reader(tree_->root, "").field(key, v, Range{static_cast<double>(lo), static_cast<double>(hi)});
  return v;
}

std::vector<std::string> KeyFile::names(const char* key,
                                        const std::vector<std::string>& allowed) const {
  const NonEmpty non_empty{allowed.empty() ? std::string("names") : list(allowed)};
  if (!has(key))
    throw ConfigError(path_ + ": " + key + ": missing (allowed: a list of " + non_empty.allowed +
                      ")");
  std::vector<std::string> v;
  Reader reader(tree_->root, "");
  if (allowed.empty()) {
    reader.field(key, v, non_empty);
  } else {
    reader.field(key, v, non_empty, OneOf{allowed});
  }
  return v;
}

std::vector<uint64_t> KeyFile::unsigned_integers(const char* key) const {
  const NonEmpty non_empty{"integers from 0 to 18446744073709551615"};
  if (!has(key))
    throw ConfigError(path_ + ": " + key + ": missing (allowed: a list of " + non_empty.allowed +
                      ")");
  std::vector<uint64_t> v;
  Reader(tree_->root, "").field(key, v, non_empty);
  return v;
}

namespace {

void flatten(const Item& section, const std::string& prefix, std::vector<Override>& out) {
  for (const Item& key : section.keys) {
    const std::string path = join_path(prefix, key.name);
    if (key.is_section) {
      flatten(key, path, out);
    } else {
      out.push_back({path, yaml_text(key.value()), key.origin.at(key.value())});
    }
  }
}

}  // namespace

std::vector<Override> KeyFile::settings(const char* key) const {
  const Item* item = tree_->root.find(key);
  if (item == nullptr) return {};
  if (!item->is_section) {
    throw ConfigError(item->origin.text() + ": " + key + ": " + scalar_text(item->value()) +
                      " is not a section (allowed: KEY: VALUE, config keys and their values)");
  }
  std::vector<Override> out;
  flatten(*item, "", out);
  return out;
}

std::vector<KeyFile::Axis> KeyFile::lists(const char* key) const {
  const Item* item = tree_->root.find(key);
  const char* allowed = " (allowed: KEY: [values], config keys and the values they take)";
  if (item == nullptr || !item->is_section || item->keys.empty()) {
    throw ConfigError((item != nullptr ? item->origin.text() : path_) + ": " + key + ": " +
                      (item == nullptr ? std::string("missing") : "expected a non-empty map") +
                      allowed);
  }
  std::vector<Axis> axes;
  for (const Item& axis : item->keys) {
    const YAML::Node& values = axis.value();
    if (axis.is_section || !values.IsSequence() || values.size() == 0) {
      throw ConfigError(axis.origin.text() + ": " + key + "." + printable(axis.name) +
                        ": expected a non-empty list of values, not " +
                        (axis.is_section ? std::string("a section") : scalar_text(values)));
    }
    Axis a{axis.name, {}, axis.origin.text()};
    for (const YAML::Node& v : values) a.values.push_back(yaml_text(v));
    axes.push_back(std::move(a));
  }
  return axes;
}

namespace {

// Each run of a sweep has its own directory: a value given twice would give two runs one.
template <class T>
void refuse_repeats(const KeyFile& f, const char* key, const std::vector<T>& values) {
  std::set<T> seen;
  for (const T& v : values) {
    if (!seen.insert(v).second) {
      std::ostringstream text;
      text << v;
      throw ConfigError(f.where(key) + ": " + key + ": '" + printable(text.str(), 40) +
                        "' is given twice (allowed: each once)");
    }
  }
}

}  // namespace

SweepConfig load_sweep(const std::string& path) {
  const KeyFile f(
      path, "sweep file",
      {"name", "envs", "variants", "seeds", "steps", "episodes", "config", "set", "out"});
  constexpr int64_t kMaxSteps = 1000000000000;  // run.steps's range
  SweepConfig c;
  c.name = f.name(fs::path(path).stem().string());
  c.envs = f.names("envs", env::env_names());
  c.variants = f.names("variants", shipped_names("td3"));
  c.seeds = f.unsigned_integers("seeds");
  c.steps = f.integer("steps", 1, kMaxSteps);
  c.episodes = f.integer("episodes", 1, kMaxSteps, 0);
  if (f.has("config")) {
    c.config =
        (fs::path(path).parent_path() / f.file_name("config", "")).lexically_normal().string();
  }
  refuse_repeats(f, "envs", c.envs);
  refuse_repeats(f, "variants", c.variants);
  refuse_repeats(f, "seeds", c.seeds);
  const std::vector<Override> set = f.settings("set");
  // What the sweep sets for each run, its own keys say; `set:` would make every run the same.
  const std::map<std::string, std::string> per_run = {{"seed", "seeds"},
                                                      {"env.name", "envs"},
                                                      {"out_dir", "out"},
                                                      {"run.steps", "steps"},
                                                      {"run.episodes", "episodes"}};
  for (const Override& o : set) {
    if (const auto k = per_run.find(o.key_path); k != per_run.end()) {
      throw ConfigError(o.source + ": " + o.key_path +
                        ": the sweep sets it for each run (allowed: the sweep file's '" +
                        k->second + ":' key, not set:)");
    }
    c.set.emplace_back(o.key_path, o.value);
  }
  c.out = f.file_name("out", "runs/sweeps/" + c.name);

  // Each (env, variant)'s runs load this config, as `td3sim run` will load it.
  const std::string run_config = c.config.empty() ? default_config_path() : c.config;
  std::vector<Override> overrides = {
      {"run.steps", std::to_string(c.steps), f.where("steps")},
      {"run.episodes", std::to_string(c.episodes), f.where("episodes")}};
  overrides.insert(overrides.end(), set.begin(), set.end());
  for (const std::string& env : c.envs) {
    for (const std::string& variant : c.variants) {
      try {
        Includes includes;
        includes.env =
            find_named_config(run_config, "envs", env, f.where("envs") + ": envs: '" + env + "'");
        includes.td3 = find_named_config(run_config, "td3", variant,
                                         f.where("variants") + ": variants: '" + variant + "'");
        includes.hw = default_design(run_config, variant);  // as `td3sim run --variant` does
        load_config(run_config, overrides, includes);
      } catch (const ConfigError& e) {
        const std::string message = e.what();
        if (message.rfind(path + ":", 0) == 0) throw;
        throw ConfigError(path + ": the runs of " + env + " with " + variant + ": " + message);
      }
    }
  }
  return c;
}

}  // namespace td3sim
