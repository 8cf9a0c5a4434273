#pragma once
// A YAML file read by the config layer's strict reader (one document, each key once, bounded
// depth and size, regular files only, so a FIFO is refused rather than waited on), for the
// files that are not configs: the paper's tables. ConfigError naming file:line and what is wrong.
#include <yaml-cpp/yaml.h>

#include <string>

namespace td3sim {

// The map at the top of `path`; `kind` names the file in messages ("paper tables").
YAML::Node read_yaml_file(const std::string& path, const std::string& kind);

}  // namespace td3sim
