#pragma once
// The options the td3sim subcommands share: the config a command reads (--config, --env,
// --variant, --hw, --set and the keys that stand for config keys), and integer and choice options
// whose bad values are one line that names what is allowed.

#include <CLI/CLI.hpp>
#include <charconv>
#include <cstdint>
#include <string>
#include <vector>

#include "config/config.h"

namespace td3sim::cli {

// The name an option's messages use: "-n,--iterations" is --iterations.
inline std::string option_name(const std::string& flags) {
  return flags.substr(flags.rfind(',') + 1);
}

// Options every config-driven command shares.
struct ConfigOptions {
  std::string config_path = default_config_path();
  std::string config_option = "--config";  // what named config_path, for messages
  // What names the others in messages (the Python module names its arguments).
  std::string env_option = "--env", variant_option = "--variant", hw_option = "--hw",
              set_option = "--set";
  std::string env;
  std::string variant;
  std::string hw;
  std::vector<std::string> sets;
  std::vector<Override> overrides;  // options that stand for config keys, in command-line order

  void add_to(CLI::App& cmd) {
    cmd.add_option("-c,--config", config_path, "run config (YAML); composes env/ and hw/ configs")
        ->capture_default_str();
    cmd.add_option("--env", env,
                   "environment, read from configs/envs/NAME.yaml (hopper, half_cheetah, "
                   "walker2d, ant, inverted_pendulum)");
    cmd.add_option("--variant", variant,
                   "agent variant, read from configs/td3/NAME.yaml (td3_ori, bfp12_ts1, ...)");
    cmd.add_option(
        "--hw", hw,
        "accelerator, read from configs/hw/NAME.yaml (u50/td3lite, u50/base, literal, ...)");
    cmd.add_option("--set", sets, "override any config key: --set env.max_episode_steps=200")
        ->type_name("KEY=VALUE");
  }

  // An option that is shorthand for one config key.
  void add_key(CLI::App& cmd, const std::string& flags, const std::string& key,
               const std::string& help) {
    const std::string name = option_name(flags);
    cmd.add_option_function<std::string>(
           flags,
           [this, name, key](const std::string& v) {
             overrides.push_back({key, v, name + " " + printable(v)});
           },
           help + " (config key " + key + ")")
        ->type_name("VALUE");
  }

  Config load() const {
    std::vector<Override> all = overrides;
    for (const std::string& s : sets) {
      const size_t eq = s.find('=');
      if (eq == std::string::npos || eq == 0) {
        throw ConfigError(set_option + " " + printable(s) +
                          ": expected KEY=VALUE (for example env.name=ant)");
      }
      all.push_back({s.substr(0, eq), s.substr(eq + 1), set_option + " " + printable(s)});
    }
    if (const std::string problem = path_problem(config_path); !problem.empty()) {
      throw ConfigError(config_option + " " + printable(config_path, 40) + ": " + problem);
    }
    Includes includes;
    if (!env.empty()) includes.env = find_env_config(config_path, env, env_option);
    if (!variant.empty()) {
      includes.td3 = find_named_config(config_path, "td3", variant,
                                       variant_option + " " + printable(variant, 40));
    }
    if (!hw.empty()) {
      includes.hw = find_named_config(config_path, "hw", hw, hw_option + " " + printable(hw, 40));
    } else {
      includes.hw = default_design(config_path, variant);
    }
    return load_config(config_path, all, includes);
  }

  // Which hardware a --variant without --hw runs on, in a line for the log; "" without
  // --variant or with --hw.
  std::string design_note() const {
    if (variant.empty() || !hw.empty()) return "";
    const std::string design = default_design(config_path, variant);
    if (!design.empty()) {
      return "variant " + variant + " on its calibrated design " + calibrated_design(variant) +
             " (" + design + "; " + hw_option + " NAME picks another)";
    }
    return "variant " + variant + " on the run config's hardware (the hw: of " + config_path +
           "; it has no calibrated design of its own; " + hw_option + " NAME picks one)";
  }
};

// ---- options checked here, so that a bad value says what is wrong and what is allowed -------

// An integer option: "--rows 1.5: not an integer (allowed: 1 to 4096)".
template <class Int>
inline CLI::Option* add_integer(CLI::App& cmd, const std::string& flags, Int& target, Int lo,
                                Int hi, const std::string& help, bool show_default = true) {
  const std::string name = option_name(flags);
  CLI::Option* option = cmd.add_option_function<std::string>(
      flags,
      [&target, name, lo, hi](const std::string& text) {
        const std::string given = name + " " + printable(text, 40);
        const std::string allowed =
            " (allowed: " + std::to_string(lo) + " to " + std::to_string(hi) + ")";
        Int v{};
        const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
        if (end != text.data() + text.size() ||
            (ec != std::errc() && ec != std::errc::result_out_of_range)) {
          throw ConfigError(given + ": not an integer" + allowed);
        }
        if (ec == std::errc::result_out_of_range || v < lo || v > hi) {
          throw ConfigError(given + ": out of range" + allowed);
        }
        target = v;
      },
      help);
  option->type_name("INT");
  if (show_default) option->default_str(std::to_string(target));
  return option;
}

// A number option: "--mhz fast: not a number (allowed: 1 to 2000)".
inline CLI::Option* add_number(CLI::App& cmd, const std::string& flags, double& target, double lo,
                               double hi, const std::string& help, bool show_default = true) {
  const std::string name = option_name(flags);
  auto text_of = [](double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    return std::string(buf);
  };
  CLI::Option* option = cmd.add_option_function<std::string>(
      flags,
      [&target, name, lo, hi, text_of](const std::string& text) {
        const std::string given = name + " " + printable(text, 40);
        const std::string allowed = " (allowed: " + text_of(lo) + " to " + text_of(hi) + ")";
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(v)) {
          throw ConfigError(given + ": not a number" + allowed);
        }
        if (v < lo || v > hi) throw ConfigError(given + ": out of range" + allowed);
        target = v;
      },
      help);
  option->type_name("NUMBER");
  if (show_default) option->default_str(text_of(target));
  return option;
}

// An option that takes one of `allowed`: "--split diagonal: not a known value (allowed: ...)".
inline CLI::Option* add_choice(CLI::App& cmd, const std::string& flags, std::string& target,
                               const std::vector<std::string>& allowed, const std::string& help) {
  const std::string name = option_name(flags);
  std::string names;
  for (const std::string& a : allowed) names += (names.empty() ? "" : ", ") + a;
  CLI::Option* option = cmd.add_option_function<std::string>(
      flags,
      [&target, name, allowed, names](const std::string& text) {
        if (std::find(allowed.begin(), allowed.end(), text) == allowed.end()) {
          throw ConfigError(name + " " + printable(text, 40) +
                            ": not a known value (allowed: " + names + ")");
        }
        target = text;
      },
      help + " (" + names + ")");
  option->type_name("TEXT");
  option->default_str(target);
  return option;
}

}  // namespace td3sim::cli
