#include "top/config.h"

#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/yaml.h>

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

#include "modules/sizing.h"
#include "top/config_reader.h"

namespace td3sim {

namespace fs = std::filesystem;

std::string printable(const std::string& text, size_t max_bytes) {
  size_t keep = text.size();
  if (keep > max_bytes) {
    keep = max_bytes;
    while (keep > 0 && (static_cast<unsigned char>(text[keep]) & 0xC0) == 0x80) --keep;  // UTF-8
  }
  auto byte = [&](size_t i) { return i < keep ? static_cast<unsigned char>(text[i]) : 0; };
  const char* hex = "0123456789abcdef";
  std::string out;
  for (size_t i = 0; i < keep; ++i) {
    const unsigned char c = byte(i);
    if (c == 0xC2 && byte(i + 1) >= 0x80 && byte(i + 1) <= 0x9F) {  // U+0080..U+009F, NEL too
      out += {'\\', 'u', '0', '0', hex[byte(i + 1) >> 4], hex[byte(i + 1) & 15]};
      ++i;
    } else if (c == 0xE2 && byte(i + 1) == 0x80 && (byte(i + 2) == 0xA8 || byte(i + 2) == 0xA9)) {
      out += byte(i + 2) == 0xA8 ? "\\u2028" : "\\u2029";  // line and paragraph separators
      i += 2;
    } else if (c == '\n') {
      out += "\\n";
    } else if (c == '\r') {
      out += "\\r";
    } else if (c == '\t') {
      out += "\\t";
    } else if (c < 0x20 || c == 0x7f) {
      out += {'\\', 'x', hex[c >> 4], hex[c & 15]};
    } else {
      out += static_cast<char>(c);
    }
  }
  return keep < text.size() ? out + "..." : out;
}

ConfigError::ConfigError(const std::string& message)
    : std::runtime_error(printable(message, std::string::npos)) {}

std::string path_problem(const std::string& path) {
  const char* rule =
      " (allowed: file names of at most 255 bytes, paths of at most 4095, no control "
      "characters)";
  if (path.find('\0') != std::string::npos) return std::string("contains a NUL byte") + rule;
  if (path.size() > 4095) return std::string("path longer than 4095 bytes") + rule;
  for (const char c : path) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
      return std::string("contains a control character (a newline, say)") + rule;
    }
  }
  for (size_t start = 0; start <= path.size();) {
    const size_t slash = std::min(path.find('/', start), path.size());
    if (slash - start > 255) return std::string("file name longer than 255 bytes") + rule;
    start = slash + 1;
  }
  return "";
}

std::string name_problem(const std::string& name) {
  const char* rule =
      " (allowed: 1 to 100 letters, digits, '_', '-' and '.', not starting with '.')";
  if (name.empty() || name.size() > 100) return std::string("not a name") + rule;
  if (name[0] == '.') return std::string("starts with '.'") + rule;
  for (const char c : name) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '-' && c != '.') {
      return std::string("holds '") + printable(std::string(1, c)) + "'" + rule;
    }
  }
  return "";
}

namespace config_detail {

#define TD3SIM_ENUM_NAMES(E, ...)                                            \
  template <>                                                                \
  struct EnumNames<E> {                                                      \
    static const std::vector<std::pair<std::string, E>>& values() {          \
      static const std::vector<std::pair<std::string, E>> v = {__VA_ARGS__}; \
      return v;                                                              \
    }                                                                        \
  };

TD3SIM_ENUM_NAMES(numerics::Kind, {"fp32", numerics::Kind::fp32}, {"bfp", numerics::Kind::bfp})
TD3SIM_ENUM_NAMES(numerics::Rounding, {"nearest_even", numerics::Rounding::nearest_even},
                  {"truncate", numerics::Rounding::truncate},
                  {"stochastic", numerics::Rounding::stochastic})
TD3SIM_ENUM_NAMES(numerics::BlockShape, {"whole", numerics::BlockShape::whole},
                  {"row", numerics::BlockShape::row}, {"column", numerics::BlockShape::column},
                  {"tile", numerics::BlockShape::tile})
TD3SIM_ENUM_NAMES(td3::Topology, {"separate", td3::Topology::separate}, {"ts", td3::Topology::ts},
                  {"hs", td3::Topology::hs})
TD3SIM_ENUM_NAMES(td3::OptimizerKind, {"rmsprop", td3::OptimizerKind::rmsprop},
                  {"adam", td3::OptimizerKind::adam})
TD3SIM_ENUM_NAMES(td3::TargetUpdate, {"soft", td3::TargetUpdate::soft},
                  {"hard", td3::TargetUpdate::hard})
TD3SIM_ENUM_NAMES(td3::RngKind, {"lfsr16", td3::RngKind::lfsr16},
                  {"software", td3::RngKind::software})
TD3SIM_ENUM_NAMES(modules::StoredAs, {"word", modules::StoredAs::word},
                  {"pe_format", modules::StoredAs::pe_format})
TD3SIM_ENUM_NAMES(modules::Memory, {"bram", modules::Memory::bram}, {"uram", modules::Memory::uram})
TD3SIM_ENUM_NAMES(modules::Split, {"batch", modules::Split::batch},
                  {"output", modules::Split::output}, {"tiles", modules::Split::tiles},
                  {"heads", modules::Split::heads})
TD3SIM_ENUM_NAMES(modules::Flow, {"sequential", modules::Flow::sequential},
                  {"overlapped", modules::Flow::overlapped})
TD3SIM_ENUM_NAMES(modules::WeightUpdate, {"after_backprop", modules::WeightUpdate::after_backprop},
                  {"layerwise", modules::WeightUpdate::layerwise})
#undef TD3SIM_ENUM_NAMES

// ---- the schema: every key, its type and what is allowed, once -----------------------------

const std::vector<std::string>& policy_names() {
  static const std::vector<std::string> names = {"random", "zero", "sine"};
  return names;
}

template <class V>
void visit(V& v, env::EnvConfig& c) {
  v.field("name", c.name, OneOf{env::env_names()});
  v.field("model", c.model, FileName{});
  v.field("max_episode_steps", c.max_episode_steps, Range{1, 1e9});
  v.field("reset_noise_scale", c.reset_noise_scale, Range{0, 10});
  v.field("terminate_when_unhealthy", c.terminate_when_unhealthy);
  v.field("host_step_us", c.host_step_us, Range{0, 1e9});
}

template <class V>
void visit(V& v, modules::ArrayConfig& c) {
  v.field("rows", c.shape.rows, Range{1, 4096});
  v.field("cols", c.shape.cols, Range{1, 4096});
  v.field("double_buffer", c.shape.double_buffer);
  v.field("pipelined_folds", c.shape.pipelined_folds);
  v.field("count", c.count, Range{0, 65536});
  v.field("split", c.split);
  v.field("multiplier_budget", c.multiplier_budget, Range{0, 1e12});
  v.field("fp32_adder_area", c.fp32_adder_area, Range{0, 1e9});
  v.field("dsp_share", c.dsp_share, Range{0, 1});
  v.field("broadcast", c.broadcast);
}

template <class V>
void visit(V& v, modules::ConverterConfig& c) {
  v.field("elements_per_cycle", c.elements_per_cycle, Range{0, 65536});
  v.field("latency", c.latency, Range{0, 1e6});
}

// A width of 0 (`least` 0) follows hw.weight_buffer.ports (load_config derives it).
template <class V>
void visit(V& v, modules::BramConfig& c, int least_ports = 1) {
  v.field("capacity_kib", c.capacity_kib, Range{0, 1e9});
  v.field("word_bits", c.word_bits, Range{1, 4096});
  v.field("stored_as", c.stored_as);
  v.field("memory", c.memory);
  v.field("ports", c.ports, Range{static_cast<double>(least_ports), 65536});
  v.field("latency", c.latency, Range{0, 1e6});
}

template <class V>
void visit(V& v, modules::HbmConfig& c) {
  v.field("channels", c.channels, Range{1, 4096});
  v.field("bytes_per_cycle", c.bytes_per_cycle, Range{1, 65536});
  v.field("latency", c.latency, Range{0, 1e6});
  v.field("capacity_gib", c.capacity_gib, Range{1e-6, 1e6});
}

template <class V>
void visit(V& v, modules::FpUnitConfig& c, int least_lanes = 1) {
  v.field("multipliers", c.multipliers, Range{1, 65536});
  v.field("adders", c.adders, Range{1, 65536});
  v.field("special_units", c.special_units, Range{1, 65536});
  v.field("lanes", c.lanes, Range{static_cast<double>(least_lanes), 1 << 20});
  v.field("latency", c.latency, Range{0, 1e6});
}

template <class V>
void visit(V& v, modules::NoiseConfig& c) {
  v.field("words_per_cycle", c.words_per_cycle, Range{1, 65536});
  v.field("words_per_index", c.words_per_index, Range{1, 64});
  v.field("words_per_normal", c.words_per_normal, Range{1, 64});
}

template <class V>
void visit(V& v, env::PcieConfig& c) {
  v.field("generation", c.generation, Range{1, 5});
  v.field("lanes", c.lanes, OneOfInt{{1, 2, 4, 8, 16}});
  v.field("efficiency", c.efficiency, Range{0.01, 1});
  v.field("latency_ns", c.latency_ns, Range{0, 1e9});
}

const std::vector<std::string>& step_time_names() {
  static const std::vector<std::string> names = {"config", "measured"};
  return names;
}

template <class V>
void visit(V& v, HostConfig& c) {
  v.field("step_time", c.step_time, OneOf{step_time_names()});
}

// FF, LUT, BRAM36 and DSP of at least `least` each; URAM288 optional (0: none).
template <class V>
void visit_resources(V& v, modules::Resources& c, double least) {
  v.field("ff", c.ff, Range{least, 1e9});
  v.field("lut", c.lut, Range{least, 1e9});
  v.field("bram36", c.bram36, Range{least, 1e9});
  v.field("dsp", c.dsp, Range{least, 1e9});
  v.field("uram", c.uram, Range{0, 1e9}, Optional{});
}

template <class V>
void visit(V& v, modules::Resources& c) {
  visit_resources(v, c, 0);
}

template <class V>
void visit(V& v, modules::DeviceCapacity& c) {
  visit_resources(v, c, 1);  // a device holds some of each
}

template <class V>
void visit(V& v, modules::ResourceCosts& c) {
  v.field("dsp_a_bits", c.dsp_a_bits, Range{1, 64});
  v.field("dsp_b_bits", c.dsp_b_bits, Range{1, 64});
  v.section("fp32_multiplier", c.fp32_multiplier);
  v.section("fp32_adder", c.fp32_adder);
  v.section("fp32_special", c.fp32_special);
  v.field("pe_ff_per_bit", c.pe_ff_per_bit, Range{0, 1e6});
  v.field("pe_ff_base", c.pe_ff_base, Range{0, 1e6});
  v.field("pe_lut_per_bit", c.pe_lut_per_bit, Range{0, 1e6});
  v.field("pe_lut_base", c.pe_lut_base, Range{0, 1e6});
  v.field("fp32_pe_ff", c.fp32_pe_ff, Range{0, 1e6});
  v.field("fabric_multiplier_lut_per_bit2", c.fabric_multiplier_lut_per_bit2, Range{0, 1e6});
  v.field("fabric_multiplier_ff_per_bit2", c.fabric_multiplier_ff_per_bit2, Range{0, 1e6});
  v.field("converter_ff_per_lane", c.converter_ff_per_lane, Range{0, 1e6});
  v.field("converter_lut_per_lane", c.converter_lut_per_lane, Range{0, 1e6});
  v.field("noise_ff_per_word", c.noise_ff_per_word, Range{0, 1e6});
  v.field("noise_lut_per_word", c.noise_lut_per_word, Range{0, 1e6});
  v.field("controller_ff", c.controller_ff, Range{0, 1e9});
  v.field("controller_lut", c.controller_lut, Range{0, 1e9});
  v.section("shell", c.shell);
}

template <class V>
void visit(V& v, modules::EnergyCosts& c) {
  v.field("static_w", c.static_w, Range{0, 1e4});
  v.field("fp32_mac_pj", c.fp32_mac_pj, Range{0, 1e6});
  v.field("bfp_mac_pj_per_bit2", c.bfp_mac_pj_per_bit2, Range{0, 1e6});
  v.field("bfp_mac_pj_base", c.bfp_mac_pj_base, Range{0, 1e6});
  v.field("fp32_multiply_pj", c.fp32_multiply_pj, Range{0, 1e6});
  v.field("fp32_add_pj", c.fp32_add_pj, Range{0, 1e6});
  v.field("fp32_special_pj", c.fp32_special_pj, Range{0, 1e6});
  v.field("conversion_pj", c.conversion_pj, Range{0, 1e6});
  v.field("bram_read_pj_per_byte", c.bram_read_pj_per_byte, Range{0, 1e6});
  v.field("bram_write_pj_per_byte", c.bram_write_pj_per_byte, Range{0, 1e6});
  v.field("hbm_pj_per_byte", c.hbm_pj_per_byte, Range{0, 1e6});
  v.field("pcie_pj_per_byte", c.pcie_pj_per_byte, Range{0, 1e6});
  v.field("lfsr_word_pj", c.lfsr_word_pj, Range{0, 1e6});
}

template <class V>
void visit(V& v, modules::DeviceConfig& c) {
  v.field("name", c.name);
  v.section("capacity", c.capacity);
}

template <class V>
void visit(V& v, HwConfig& c) {
  v.field("clock_mhz", c.clock_mhz, Range{1, 2000});
  v.section("array", c.array);
  v.section("converter", c.converter);
  v.section("weight_buffer", c.weight_buffer);
  v.section("intermediate_buffer", c.intermediate_buffer, 0);  // 0: the weight buffer's ports
  v.section("gradient_buffer", c.gradient_buffer);
  v.section("hbm", c.hbm);
  v.section("loss_unit", c.loss_unit);
  v.section("wuu", c.wuu, 0);  // 0: half the weight buffer's ports
  v.section("noise", c.noise);
  v.section("pcie", c.pcie);
  v.section("host", c.host);
  v.field("quantum_cycles", c.quantum_cycles, Range{1, 1e12});
  v.field("flow", c.flow);
  v.field("weight_update", c.weight_update);
  v.table("resources", c.resources);
  v.table("energy", c.energy);
  v.table("device", c.device);
}

template <class V>
void visit(V& v, modules::TraceConfig& c) {
  v.field("enabled", c.enabled);
  v.field("first_iteration", c.first_iteration, Range{0, 1e12});
  v.field("iterations", c.iterations, Range{1, 1e9});
  v.field("path", c.path, FileName{});
}

template <class V>
void visit(V& v, numerics::NumberFormat& c) {
  v.field("kind", c.kind);
  v.field("mantissa_bits", c.mantissa_bits,
          Range{numerics::kMinMantissaBits, numerics::kMaxMantissaBits});
  v.field("exponent_bits", c.exponent_bits,
          Range{numerics::kMinExponentBits, numerics::kMaxExponentBits});
  v.field("rounding", c.rounding);
  v.field("block", c.block);
  v.field("tile", c.tile, Range{1, 1e6});
}

template <class V>
void visit(V& v, td3::NumericsConfig& c) {
  v.section("forward", c.forward);
  v.section("backward", c.backward);
  v.section("gradient", c.gradient);
  v.field("accumulator_bits", c.accumulator_bits, Range{0, numerics::kMaxAccumulatorBits});
}

template <class V>
void visit(V& v, td3::CriticShape& c) {
  v.field("topology", c.topology);
  v.field("shared_layers", c.shared_layers, Range{1, 16});
  v.field("shared_width", c.shared_width, Range{1, 65536});
  v.field("subset", c.subset, Range{1, 65536});
}

template <class V>
void visit(V& v, td3::OptimizerConfig& c) {
  v.field("kind", c.kind);
  v.field("lr", c.lr, Range{0, 1});
  v.field("alpha", c.alpha, Range{0, 1});
  v.field("beta1", c.beta1, Range{0, 1});
  v.field("beta2", c.beta2, Range{0, 1});
  v.field("eps", c.eps, Range{0, 1});
}

template <class V>
void visit(V& v, td3::Td3Config& c) {
  v.field("hidden", c.hidden, Range{1, 65536});
  v.section("critic", c.critic);
  v.section("optimizer", c.optimizer);
  v.field("batch_size", c.batch_size, Range{1, 1 << 20});
  v.field("gamma", c.gamma, Range{0, 1});
  v.field("tau", c.tau, Range{0, 1});
  v.field("target_update", c.target_update);
  v.field("policy_delay", c.policy_delay, Range{1, 1e6});
  v.field("start_steps", c.start_steps, Range{0, 1e9});
  v.field("exploration_noise", c.exploration_noise, Range{0, 10});
  v.field("policy_noise", c.policy_noise, Range{0, 10});
  v.field("noise_clip", c.noise_clip, Range{0, 10});
  v.field("replay_capacity", c.replay_capacity, Range{1, 1e8});
  v.field("rng", c.rng);
  v.section("numerics", c.numerics);
  v.field("threads", c.threads, Range{1, 2});
}

const std::vector<std::string>& model_names() {
  static const std::vector<std::string> names = {"systemc", "functional"};
  return names;
}

template <class V>
void visit(V& v, RunConfig& c) {
  v.field("model", c.model, OneOf{model_names()});
  v.field("steps", c.steps, Range{1, 1e12});
  v.field("episodes", c.episodes, Range{0, 1e12});
  v.field("eval_every", c.eval_every, Range{1, 1e12});
  v.field("eval_episodes", c.eval_episodes, Range{1, 1e6});
  v.field("checkpoint_every", c.checkpoint_every, Range{0, 1e12});
  v.field("progress_seconds", c.progress_seconds, Range{0, 3600});
  v.field("cycles_every", c.cycles_every, Range{1, 1e12});
}

template <class V>
void visit(V& v, RolloutConfig& c) {
  v.field("policy", c.policy, OneOf{policy_names()});
  v.field("episodes", c.episodes, Range{1, 1e9});
}

template <class V>
void visit(V& v, Config& c) {
  v.field("seed", c.seed);
  v.field("out_dir", c.out_dir, FileName{});
  v.section("env", c.env);
  v.section("hw", c.hw);
  v.section("td3", c.td3);
  v.section("run", c.run);
  v.section("rollout", c.rollout);
  v.section("trace", c.trace);
}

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
    if (node.IsScalar() && is_file_key(key_path)) {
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
  return TD3SIM_CONFIG_DIR;
}
std::string default_config_path() {
  return default_config_dir() + "/default.yaml";
}

Config load_config(const std::string& path, const std::vector<Override>& overrides,
                   const Includes& includes) {
  const std::pair<const char*, const std::string&> named[] = {
      {"env", includes.env}, {"hw", includes.hw}, {"td3", includes.td3}};
  Composer composer;
  for (const auto& [key, file] : named) {
    if (!file.empty()) composer.replaced.insert(key);
  }
  Item root = composer.compose_file(path, "", "");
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
  for (const Override& o : overrides) apply_override(root, o);

  Config config;
  Reader reader(root, "");
  visit(reader, config);
  reader.finish();
  // Parameters left at 0 that follow others (modules/sizing.h).
  const numerics::NumberFormat pe = config.td3.numerics.widest();
  HwConfig& hw = config.hw;
  modules::size_arrays(pe, hw.array);
  modules::size_feeds(hw.weight_buffer, hw.converter, hw.intermediate_buffer, hw.wuu);
  modules::size_storage(pe, {&hw.weight_buffer, &hw.intermediate_buffer, &hw.gradient_buffer});
  check_relations(config, root);

  // Fill the defaults that depend on other keys, so the written config is fully resolved.
  const env::EnvSpec& spec = env::env_spec(config.env.name);
  if (config.env.model.empty()) config.env.model = spec.model_file;
  if (!config.env.reset_noise_scale) config.env.reset_noise_scale = spec.reset_noise_scale;
  return config;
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

std::string to_yaml(const Config& config) {
  Config copy = config;
  YAML::Emitter out;
  out << YAML::BeginMap;
  Writer writer(out);
  visit(writer, copy);
  out << YAML::EndMap;
  return std::string("# td3sim effective config: every key, fully resolved\n") + out.c_str() + "\n";
}

// ---- sweep and DSE files --------------------------------------------------------------------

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

// ---- DSE files -------------------------------------------------------------------------------

namespace {

constexpr int64_t kMaxIterations = 1000000000;  // estimate -n
constexpr size_t kMaxPoints = 10000;

}  // namespace

std::vector<std::string> grid_keys(const std::string& keys) {
  std::vector<std::string> out;
  for (size_t start = 0;;) {
    const size_t comma = keys.find(',', start);
    out.push_back(keys.substr(start, comma - start));
    if (comma == std::string::npos) return out;
    start = comma + 1;
  }
}

DseConfig load_dse(const std::string& path) {
  const KeyFile f(path, "DSE file",
                  {"name", "env", "variant", "hw", "iterations", "set", "grid", "out"});
  DseConfig d;
  d.name = f.name(fs::path(path).stem().string());
  d.env = f.choice("env", env::env_names(), "hopper");
  d.variant = f.text("variant", "bfp12_ts1");
  d.hw = f.text("hw", "");
  d.out = f.file_name("out", "reports");
  d.iterations = f.integer("iterations", 1, kMaxIterations, 20);
  const std::vector<Override> set = f.settings("set");
  for (const Override& o : set) d.set.emplace_back(o.key_path, o.value);
  const std::vector<KeyFile::Axis> axes = f.lists("grid");
  size_t points = 1;
  for (const KeyFile::Axis& a : axes) {
    points *= a.values.size();
    if (points > kMaxPoints) {
      throw ConfigError(a.where + ": grid: more than " + std::to_string(kMaxPoints) +
                        " points (allowed: at most " + std::to_string(kMaxPoints) +
                        ", the product of the lists' lengths)");
    }
    d.grid.emplace_back(a.key, a.values);
  }

  // Every point's config, loaded as its `td3sim estimate` will load it.
  const std::string run_config = default_config_path();
  Includes includes;
  includes.env =
      find_named_config(run_config, "envs", d.env, f.where("env") + ": env: '" + d.env + "'");
  includes.td3 = find_named_config(run_config, "td3", d.variant,
                                   f.where("variant") + ": variant: '" + d.variant + "'");
  if (!d.hw.empty()) {
    includes.hw = find_named_config(run_config, "hw", d.hw, f.where("hw") + ": hw: '" + d.hw + "'");
  }
  std::vector<size_t> index(axes.size(), 0);
  for (bool more = true; more;) {
    std::vector<Override> overrides = set;
    for (size_t g = 0; g < axes.size(); ++g) {
      for (const std::string& k : grid_keys(axes[g].key)) {
        overrides.push_back({k, axes[g].values[index[g]], axes[g].where});
      }
    }
    load_config(run_config, overrides, includes);
    more = false;
    for (size_t g = axes.size(); g-- > 0;) {
      if (++index[g] < axes[g].values.size()) {
        more = true;
        break;
      }
      index[g] = 0;
    }
  }
  return d;
}

}  // namespace td3sim
