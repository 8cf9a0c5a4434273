#include "config/config.h"

#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/yaml.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include "config/config_reader.h"
#include "config/schema.h"
#include "modules/sizing.h"

namespace td3sim {

namespace fs = std::filesystem;

namespace config_detail {

// ---- loading and composing ------------------------------------------------------------------

// The keys whose value may be just a file name, short for {include: FILE}.
bool is_file_key(const std::string& key_path) {
  return key_path == "env" || key_path == "hw" || key_path == "td3" || key_path == "hw.resources" ||
         key_path == "hw.energy";
}

constexpr int kMaxIncludeDepth = 16;

// Composes config files: any map's `include: FILE` (relative to the file it is written in) is
// the start that the map's other keys change, maps merging key by key.
class Composer {
 public:
  // Sections whose own includes are dropped, as the command line names their file instead.
  std::set<std::string> replaced;
  // Whether `env: FILE`, `hw: FILE`... stand for includes (run configs), or are values (specs).
  bool file_keys = true;

  // The map of `file` at `key_path`, its includes resolved; `wanted_by` says who named it.
  Item compose_file(const std::string& file, const std::string& key_path,
                    const std::string& wanted_by) {
    const YAML::Node map = load_file(file, "config file", wanted_by);
    std::error_code ec;
    chain_.push_back(fs::absolute(file, ec).lexically_normal().string());
    Item s = compose_map(map, file, key_path);
    chain_.pop_back();
    return s;
  }

 private:
  Item compose_map(const YAML::Node& map, const std::string& file, const std::string& key_path) {
    Item out;
    out.is_section = true;
    const YAML::Node include = map["include"];
    if (include.IsDefined() && replaced.count(key_path) == 0) {
      out = include_of(include, file, key_path, join_path(key_path, "include"));
    }
    for (const auto& entry : map) {
      const std::string name = entry.first.Scalar();
      if (name == "include") continue;
      Item key = compose_value(entry.second, file, join_path(key_path, name));
      key.name = name;
      key.origin = {file, entry.first.Mark().line + 1};
      Item* base = out.find(name);
      if (base != nullptr && base->is_section && key.is_section) {
        merge_into(*base, std::move(key));
      } else {
        out.set(std::move(key));
      }
    }
    return out;
  }

  Item compose_value(const YAML::Node& node, const std::string& file, const std::string& key_path) {
    if (node.IsMap()) return compose_map(node, file, key_path);
    if (node.IsScalar() && file_keys && is_file_key(key_path)) {
      if (replaced.count(key_path) != 0) return section_at("", {});
      return include_of(node, file, key_path, key_path);
    }
    return item_of("", node, {file, 0}, false);
  }

  // The section that `include`, written in `file` as the value of `shown_key`, names.
  Item include_of(const YAML::Node& include, const std::string& file, const std::string& key_path,
                  const std::string& shown_key) {
    const std::string where = place(file, true, include);
    if (!include.IsScalar()) {
      throw ConfigError(where + ": " + shown_key + ": " + scalar_text(include) +
                        " is not a file name (allowed: a file, relative to " + file + ")");
    }
    const std::string name = include.Scalar();
    if (const std::string problem = path_problem(name); !problem.empty()) {
      throw ConfigError(where + ": " + shown_key + ": '" + printable(name, 40) + "': " + problem);
    }
    const std::string target = (fs::path(file).parent_path() / name).lexically_normal().string();
    std::error_code ec;
    const std::string absolute = fs::absolute(target, ec).lexically_normal().string();
    if (std::find(chain_.begin(), chain_.end(), absolute) != chain_.end()) {
      throw ConfigError(where + ": " + shown_key + ": '" + printable(name) +
                        "' is already being included, a cycle (allowed: files that do not "
                        "include themselves)");
    }
    if (chain_.size() > kMaxIncludeDepth) {
      throw ConfigError(where + ": " + shown_key + ": more than " +
                        std::to_string(kMaxIncludeDepth) + " files included one inside another");
    }
    return compose_file(target, key_path,
                        where + " (" + (key_path.empty() ? "include" : key_path) + ")");
  }

  std::vector<std::string> chain_;  // the files being composed, outermost first
};

Item compose_spec_file(const std::string& path) {
  Composer composer;
  composer.file_keys = false;
  Item root = composer.compose_file(path, "", "");
  root.origin = {path, 0};
  return root;
}

void apply_override(Item& root, const Override& o) {
  const YAML::Node value = parse_yaml(o.value, o.source, false);
  std::vector<std::string> parts;
  for (size_t start = 0;;) {
    const size_t dot = o.key_path.find('.', start);
    parts.push_back(o.key_path.substr(start, dot - start));
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  for (const std::string& part : parts) {
    if (part.empty()) throw ConfigError(o.source + ": empty key in '" + o.key_path + "'");
    if (part == "include") {
      throw ConfigError(o.source + ": " + o.key_path +
                        ": include is not a config key (allowed: a key; `include: FILE` is read "
                        "in config files)");
    }
  }
  const Origin origin{o.source, 0};
  Item* cur = &root;
  std::string walked;
  for (size_t i = 0; i + 1 < parts.size(); ++i) {
    walked = join_path(walked, parts[i]);
    Item* next = cur->find(parts[i]);
    if (next == nullptr || (!next->is_section && next->value().IsNull())) {
      cur->set(section_at(parts[i], origin));
      next = cur->find(parts[i]);
    } else if (!next->is_section) {
      throw ConfigError(o.source + ": " + walked + " is a value, not a section, so '" + o.key_path +
                        "' cannot be set");
    }
    cur = next;
  }
  cur->set(item_of(parts.back(), value, origin, false));
}

// Rules that tie keys together; each names the key it refuses.
void check_relations(const Config& c, const Item& root) {
  auto refuse = [&](const std::string& path, const std::string& problem) {
    const Item& item = deepest(root, path);
    throw ConfigError(item.origin.at(item.value()) + ": " + path + ": " + problem);
  };
  const td3::Td3Config& t = c.td3;
  if (t.critic.topology != td3::Topology::separate &&
      t.critic.shared_layers > static_cast<int>(t.hidden.size())) {
    refuse("td3.critic.shared_layers", std::to_string(t.critic.shared_layers) +
                                           " is more than the " + std::to_string(t.hidden.size()) +
                                           " hidden layers (allowed: 1 to " +
                                           std::to_string(t.hidden.size()) + ")");
  }
  if (t.critic.topology == td3::Topology::ts && t.critic.subset > t.critic.shared_width) {
    refuse("td3.critic.subset", std::to_string(t.critic.subset) + " is more than shared_width " +
                                    std::to_string(t.critic.shared_width) +
                                    " (allowed: 1 to shared_width)");
  }
  if (c.hw.array.count == 0) {
    refuse("hw.array.count",
           "0 (sized by the budget) needs hw.array.multiplier_budget > 0 "
           "(allowed: a count >= 1, or 0 with a budget)");
  }
  if (c.hw.wuu.lanes < 1) {
    refuse("hw.wuu.lanes",
           "0 follows hw.weight_buffer.ports / 2, which is 0 here (allowed: a count >= 1, or 0 "
           "with hw.weight_buffer.ports >= 2)");
  }
  if (c.hw.array.shape.pipelined_folds && !c.hw.array.shape.double_buffer) {
    refuse("hw.array.pipelined_folds",
           "true needs hw.array.double_buffer: true (the next tile waits in the shadow registers; "
           "allowed without it: false)");
  }
  if (c.hw.array.split == modules::Split::heads && c.hw.array.count < 2) {
    refuse("hw.array.split",
           "heads needs hw.array.count >= 2, one half of the arrays per critic "
           "head (allowed with count 1: batch, output)");
  }
  if (t.hidden.empty())
    refuse("td3.hidden", "is empty (allowed: a list of widths, e.g. [256, 256])");
  if (t.numerics.accumulator_bits == 1) {
    refuse("td3.numerics.accumulator_bits", "1 is out of range (allowed: 0 for exact, or 2 to 64)");
  }
}

// The names of the configs in <folder> of the shipped configs (the cost tables are not configs).
std::vector<std::string> shipped_names(const std::string& folder) {
  std::vector<std::string> names;
  const fs::path root = default_config_dir() + "/" + folder;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    const fs::path rel = fs::relative(e.path(), root);
    if (e.path().extension() == ".yaml" && *rel.begin() != "costs") {
      names.push_back(fs::path(rel).replace_extension().string());
    }
  }
  std::sort(names.begin(), names.end());
  return names;
}

// A value as one line of YAML (lists and maps in flow style), as the command line takes it.
std::string yaml_text(const YAML::Node& node) {
  YAML::Emitter out;
  out << YAML::Flow << node;
  return out.c_str();
}

}  // namespace config_detail

using namespace config_detail;

std::string default_config_dir() {
  // The source tree's while it is there (a build), else where `cmake --install` put them.
  static const std::string dir = [] {
    std::error_code ec;
    if (fs::is_regular_file(TD3SIM_CONFIG_DIR "/default.yaml", ec)) return TD3SIM_CONFIG_DIR;
    return TD3SIM_INSTALLED_DATA_DIR "/configs";
  }();
  return dir;
}
std::string default_config_path() {
  return default_config_dir() + "/default.yaml";
}

struct ComposedConfig::Tree {
  Item root;
};

ComposedConfig::ComposedConfig(const std::string& path, const Includes& includes) {
  auto tree = std::make_shared<Tree>();
  const std::pair<const char*, const std::string&> named[] = {
      {"env", includes.env}, {"hw", includes.hw}, {"td3", includes.td3}};
  Composer composer;
  for (const auto& [key, file] : named) {
    if (!file.empty()) composer.replaced.insert(key);
  }
  Item& root = tree->root;
  root = composer.compose_file(path, "", "");
  root.origin = {path, 0};
  // A file named on the command line starts the section; the keys the configs write win.
  composer.replaced.clear();
  for (const auto& [key, file] : named) {
    if (file.empty()) continue;
    Item section = composer.compose_file(file, key, "");
    section.name = key;
    section.origin = {file, 0};
    Item* written = root.find(key);
    if (written != nullptr && written->is_section) {
      section.origin = written->origin;
      merge_into(section, std::move(*written));
      *written = std::move(section);
    } else {
      root.set(std::move(section));
    }
  }
  tree_ = std::move(tree);
}

Config ComposedConfig::load(const std::vector<Override>& overrides) const {
  Item root = tree_->root;
  for (const Override& o : overrides) apply_override(root, o);

  Config config;
  Reader reader(root, "");
  visit(reader, config);
  reader.finish();
  // Parameters left at 0 that follow others (modules/sizing.h).
  const numerics::NumberFormat pe = config.td3.numerics.widest();
  HwConfig& hw = config.hw;
  modules::size_arrays(pe, hw.array);
  modules::size_pe_pipeline(pe, hw.array);
  modules::size_feeds(hw.weight_buffer, hw.converter, hw.intermediate_buffer, hw.wuu);
  modules::size_storage(pe, {&hw.weight_buffer, &hw.intermediate_buffer, &hw.gradient_buffer});
  check_relations(config, root);

  // Fill the defaults that depend on other keys, so the written config is fully resolved.
  const env::EnvSpec& spec = env::env_spec(config.env.name);
  if (config.env.model.empty()) config.env.model = spec.model_file;
  if (!config.env.reset_noise_scale) config.env.reset_noise_scale = spec.reset_noise_scale;
  return config;
}

Config load_config(const std::string& path, const std::vector<Override>& overrides,
                   const Includes& includes) {
  return ComposedConfig(path, includes).load(overrides);
}

std::string find_named_config(const std::string& run_config, const std::string& folder,
                              const std::string& name, const std::string& source) {
  const fs::path beside = fs::path(run_config).parent_path() / folder / (name + ".yaml");
  const std::string shipped = default_config_dir() + "/" + folder + "/" + name + ".yaml";
  for (const std::string& path : {beside.string(), shipped}) {
    if (const std::string problem = path_problem(path); !problem.empty()) {
      throw ConfigError(source + ": " + problem);
    }
  }
  std::error_code ec;
  if (fs::is_regular_file(beside, ec)) return beside.string();
  if (fs::is_regular_file(shipped, ec)) return shipped;
  const std::string what = folder == "td3"  ? "variant"
                           : folder == "hw" ? "accelerator config"
                                            : "environment config";
  throw ConfigError(source + ": no such " + what + " (allowed: " + list(shipped_names(folder)) +
                    ")");
}

std::string calibrated_design(const std::string& variant) {
  // The shipped calibration names each design's variant (designs: NAME: {variant: V}) and writes
  // the designs into its out: folder, configs/hw/u50/.
  static const std::vector<std::pair<std::string, std::string>> designs = [] {
    std::vector<std::pair<std::string, std::string>> found;
    const std::string file = default_config_dir() + "/calibration/u50.yaml";
    std::error_code ec;
    if (!fs::is_regular_file(file, ec)) return found;
    const YAML::Node root = YAML::LoadFile(file);  // shipped, and checked by its own tests
    for (const auto& design : root["designs"]) {
      const std::string name = design.first.as<std::string>();
      if (fs::is_regular_file(default_config_dir() + "/hw/u50/" + name + ".yaml", ec)) {
        found.emplace_back(design.second["variant"].as<std::string>(), "u50/" + name);
      }
    }
    return found;
  }();
  for (const auto& [v, design] : designs) {
    if (v == variant) return design;
  }
  return "";
}

std::string default_design(const std::string& run_config, const std::string& variant) {
  std::error_code ec;
  if (variant.empty() || !fs::equivalent(run_config, default_config_path(), ec)) return "";
  const std::string design = calibrated_design(variant);
  return design.empty() ? "" : default_config_dir() + "/hw/" + design + ".yaml";
}

std::string find_env_config(const std::string& run_config, const std::string& name,
                            const std::string& option) {
  const std::string source = option + " " + printable(name, 40);
  try {
    env::env_spec(name);  // names the allowed environments when `name` is not one
  } catch (const env::EnvError& e) {
    throw ConfigError(source + ": " + e.what());
  }
  return find_named_config(run_config, "envs", name, source);
}

namespace {

// A scalar of the effective config's YAML as JSON: the writer quotes every text, so a plain
// scalar is a boolean, null, an integer, a number or an enum's name.
nlohmann::json scalar_json(const YAML::Node& node) {
  const std::string& s = node.Scalar();
  if (node.Tag() == "!") return s;  // quoted
  if (s == "true") return true;
  if (s == "false") return false;
  if (s == "~" || s == "null") return nullptr;
  int64_t i = 0;
  if (auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), i);
      ec == std::errc() && end == s.data() + s.size()) {
    return i;
  }
  char* end = nullptr;
  const double d = std::strtod(s.c_str(), &end);
  if (!s.empty() && end == s.c_str() + s.size()) return d;
  return s;
}

nlohmann::json yaml_json(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Map: {
      nlohmann::json j = nlohmann::json::object();
      for (const auto& kv : node) j[kv.first.Scalar()] = yaml_json(kv.second);
      return j;
    }
    case YAML::NodeType::Sequence: {
      nlohmann::json j = nlohmann::json::array();
      for (const YAML::Node& item : node) j.push_back(yaml_json(item));
      return j;
    }
    case YAML::NodeType::Scalar:
      return scalar_json(node);
    default:
      return nullptr;
  }
}

}  // namespace

nlohmann::json to_json(const Config& config) {
  return yaml_json(YAML::Load(to_yaml(config)));
}

std::string to_yaml(const Config& config) {
  Config copy = config;
  YAML::Emitter out;
  out << YAML::BeginMap;
  Writer writer(out);
  visit(writer, copy);
  out << YAML::EndMap;
  return std::string("# td3sim effective config: every key, fully resolved\n") + out.c_str() + "\n";
}

}  // namespace td3sim
