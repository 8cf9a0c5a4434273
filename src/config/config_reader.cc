#include "config/config_reader.h"
#include "config/yaml_file.h"

#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/eventhandler.h>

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

namespace {

// Counts a text's documents and notes where each starts, building nothing.
struct DocumentStarts : YAML::EventHandler {
  std::vector<YAML::Mark> starts;
  void OnDocumentStart(const YAML::Mark& mark) override { starts.push_back(mark); }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
  void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
  void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t,
                const std::string&) override {}
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {}
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                  YAML::EmitterStyle::value) override {}
  void OnMapEnd() override {}
};

}  // namespace

YAML::Node parse_yaml(const std::string& text, const std::string& name, bool is_file) {
  const auto malformed = [&](const YAML::Mark& mark, const std::string& why) {
    if (!is_file) return ConfigError(name + ": malformed value '" + printable(text) + "': " + why);
    return ConfigError(name + ":" + std::to_string(mark.line + 1) + ":" +
                       std::to_string(mark.column + 1) + ": malformed YAML: " + why);
  };
  YAML::Node node;
  try {
    // yaml-cpp 0.7 never gets past a ',' outside a flow collection (", a", "[a], b"): it returns
    // an empty document there again and again, so YAML::LoadAll would not return. A document
    // that starts where the one before it started is that ',', and refused.
    std::istringstream in(text);
    YAML::Parser parser(in);
    DocumentStarts documents;
    // Three documents tell a second one ("a: 1\n---\nb: 2") from a ',' after the first.
    while (documents.starts.size() < 3 && parser.HandleNextDocument(documents)) {
      const auto& s = documents.starts;
      if (s.size() >= 2 && s.back().pos == s[s.size() - 2].pos) {
        const YAML::Mark& at = s.back();
        const char c = at.pos < static_cast<int>(text.size()) ? text[at.pos] : ',';
        throw malformed(at, std::string("a stray '") + c +
                                "' (allowed: ',' only between the items of a [...] list or "
                                "a {...} map)");
      }
    }
    if (documents.starts.size() > 1) {
      throw ConfigError(name + ": more than one YAML document (allowed: one)");
    }
    if (!documents.starts.empty()) node = YAML::Load(text);
  } catch (const YAML::DeepRecursion&) {  // yaml-cpp's own guard, far deeper than ours
    throw ConfigError(name + ": YAML nested deeper than " + std::to_string(kMaxYamlDepth) +
                      " levels (allowed: at most " + std::to_string(kMaxYamlDepth) + ")");
  } catch (const YAML::ParserException& e) {
    throw malformed(e.mark, e.msg);
  }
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

namespace td3sim {

YAML::Node read_yaml_file(const std::string& path, const std::string& kind) {
  return config_detail::load_file(path, kind, "");
}

}  // namespace td3sim
