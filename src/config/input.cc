#include "config/input.h"

#include <cctype>
#include <string>

namespace td3sim {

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

}  // namespace td3sim
