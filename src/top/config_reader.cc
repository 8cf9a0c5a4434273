#include "top/config_reader.h"

#include <yaml-cpp/depthguard.h>

#include <filesystem>
#include <fstream>
#include <sstream>

namespace td3sim::config_detail {

namespace fs = std::filesystem;

std::string place(const std::string& name, bool is_file, const YAML::Node& node) {
  if (!is_file || node.Mark().line < 0) return name;
  return name + ":" + std::to_string(node.Mark().line + 1);
}

std::string scalar_text(const YAML::Node& node) {
  if (node.IsScalar()) return "'" + printable(node.Scalar()) + "'";
  if (node.IsSequence()) return "a list";
  if (node.IsMap()) return "a section";
  return "an empty value";
}

// `values`: how many values were seen so far; aliases count each time they are used, so that a
// few lines of anchors cannot stand for billions of values.
void check_tree(const YAML::Node& node, const std::string& name, bool is_file, int depth,
                size_t& values) {
  if (++values > kMaxYamlValues) {
    throw ConfigError(name + ": more than " + std::to_string(kMaxYamlValues) +
                      " YAML values, aliases counted each time they are used (allowed: at most " +
                      std::to_string(kMaxYamlValues) + ")");
  }
  if (!node.IsMap() && !node.IsSequence()) return;
  if (depth > kMaxYamlDepth) {
    throw ConfigError(place(name, is_file, node) + ": YAML nested deeper than " +
                      std::to_string(kMaxYamlDepth) + " levels (allowed: at most " +
                      std::to_string(kMaxYamlDepth) + ")");
  }
  if (node.IsSequence()) {
    for (const YAML::Node& item : node) check_tree(item, name, is_file, depth + 1, values);
    return;
  }
  std::map<std::string, YAML::Node> seen;
  for (const auto& entry : node) {
    if (!entry.first.IsScalar()) {
      throw ConfigError(place(name, is_file, entry.first) + ": a key must be a name, not " +
                        scalar_text(entry.first));
    }
    const auto [first, fresh] = seen.emplace(entry.first.Scalar(), entry.first);
    if (!fresh) {
      throw ConfigError(place(name, is_file, entry.first) + ": duplicate key '" +
                        printable(entry.first.Scalar()) + "' (first at " +
                        place(name, is_file, first->second) + "; allowed: each key once)");
    }
    check_tree(entry.second, name, is_file, depth + 1, values);
  }
}

YAML::Node parse_yaml(const std::string& text, const std::string& name, bool is_file) {
  std::vector<YAML::Node> documents;
  try {
    documents = YAML::LoadAll(text);
  } catch (const YAML::DeepRecursion&) {  // yaml-cpp's own guard, far deeper than ours
    throw ConfigError(name + ": YAML nested deeper than " + std::to_string(kMaxYamlDepth) +
                      " levels (allowed: at most " + std::to_string(kMaxYamlDepth) + ")");
  } catch (const YAML::ParserException& e) {
    if (!is_file) throw ConfigError(name + ": malformed value '" + printable(text) + "': " + e.msg);
    throw ConfigError(name + ":" + std::to_string(e.mark.line + 1) + ":" +
                      std::to_string(e.mark.column + 1) + ": malformed YAML: " + e.msg);
  }
  if (documents.size() > 1) {
    throw ConfigError(name + ": more than one YAML document (allowed: one)");
  }
  const YAML::Node node = documents.empty() ? YAML::Node() : documents[0];
  size_t values = 0;
  check_tree(node, name, is_file, 1, values);
  return node;
}

YAML::Node load_file(const std::string& path, const std::string& kind,
                     const std::string& wanted_by) {
  const std::string by = wanted_by.empty() ? "" : " (included by " + wanted_by + ")";
  if (const std::string problem = path_problem(path); !problem.empty()) {
    throw ConfigError(printable(path, 40) + ": " + problem + by);
  }
  std::error_code ec;
  std::ifstream in;
  if (fs::is_regular_file(path, ec)) in.open(path, std::ios::binary);
  if (!in.is_open()) throw ConfigError(path + ": cannot open " + kind + by);
  std::stringstream text;
  text << in.rdbuf();
  YAML::Node node = parse_yaml(text.str(), path, true);
  if (!node.IsNull() && !node.IsMap()) {
    throw ConfigError(path + ": expected a map of keys at the top, got " + scalar_text(node));
  }
  return node.IsNull() ? YAML::Node(YAML::NodeType::Map) : node;
}

Item section_at(const std::string& name, const Origin& origin) {
  Item s;
  s.name = name;
  s.origin = origin;
  s.is_section = true;
  return s;
}

Item item_of(const std::string& name, const YAML::Node& node, Origin origin, bool is_file) {
  if (!node.IsMap()) {
    Item v;
    v.name = name;
    v.origin = std::move(origin);
    v.node = std::make_shared<const YAML::Node>(node);
    return v;
  }
  Item s = section_at(name, origin);
  for (const auto& entry : node) {
    Origin key_origin = origin;
    if (is_file) key_origin.line = entry.first.Mark().line + 1;
    s.keys.push_back(item_of(entry.first.Scalar(), entry.second, key_origin, is_file));
  }
  return s;
}

void merge_into(Item& base, Item over) {
  for (Item& key : over.keys) {
    Item* b = base.find(key.name);
    if (b != nullptr && b->is_section && key.is_section) {
      merge_into(*b, std::move(key));
    } else {
      base.set(std::move(key));
    }
  }
}

std::string join_path(const std::string& prefix, const std::string& key) {
  return prefix.empty() ? key : prefix + "." + key;
}

const Item& deepest(const Item& root, const std::string& key_path) {
  const Item* item = &root;
  for (size_t start = 0; start < key_path.size();) {
    const size_t dot = std::min(key_path.find('.', start), key_path.size());
    const Item* child =
        item->is_section ? item->find(key_path.substr(start, dot - start)) : nullptr;
    if (child == nullptr) break;
    item = child;
    start = dot + 1;
  }
  return *item;
}

size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] != b[j - 1] ? 1 : 0)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

std::string list(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

std::string describe(double v) {
  if (v == std::floor(v) && std::abs(v) < 1e15) return std::to_string(static_cast<int64_t>(v));
  char buf[32];
  auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, end);
}

}  // namespace td3sim::config_detail
