#include "io/npy.h"

#include <cstring>
#include <limits>
#include <stdexcept>

#include "io/files.h"

namespace td3sim {

namespace {

template <class T>
const char* descr();
template <>
const char* descr<float>() {
  return "<f4";
}
template <>
const char* descr<double>() {
  return "<f8";
}

constexpr std::string_view kMagic("\x93NUMPY\x01\x00", 8);

int64_t count(const std::vector<int64_t>& shape) {
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  return n;
}

[[noreturn]] void malformed(const std::string& name, const std::string& why) {
  throw std::runtime_error("'" + name + "' is not a valid .npy file: " + why);
}

// The dimensions between the parentheses of the header's 'shape' entry.
std::vector<int64_t> parse_shape(const std::string& header, const std::string& name) {
  const size_t key = header.find("'shape'");
  const size_t open = key == std::string::npos ? key : header.find('(', key);
  const size_t close = open == std::string::npos ? open : header.find(')', open);
  if (close == std::string::npos) malformed(name, "its header has no shape");
  std::vector<int64_t> shape;
  for (size_t p = open + 1; p < close;) {
    while (p < close && (header[p] == ' ' || header[p] == ',')) ++p;
    if (p >= close) break;
    int64_t d = 0;
    bool digits = false;
    for (; p < close && header[p] >= '0' && header[p] <= '9'; ++p, digits = true) {
      if (d > (std::numeric_limits<int64_t>::max() - 9) / 10)
        malformed(name, "a dimension is too large");
      d = d * 10 + (header[p] - '0');
    }
    if (!digits) malformed(name, "its shape is not a list of non-negative integers");
    shape.push_back(d);
  }
  if (shape.size() > 2) malformed(name, "more than two dimensions");
  return shape;
}

}  // namespace

template <class T>
std::string npy_bytes(const T* data, const std::vector<int64_t>& shape) {
  std::string dims;
  for (int64_t d : shape) dims += std::to_string(d) + ", ";
  if (shape.size() > 1) dims.erase(dims.size() - 2);  // (3,) for one dimension, (2, 3) else
  std::string header = "{'descr': '" + std::string(descr<T>()) +
                       "', 'fortran_order': False, 'shape': (" + dims + "), }";
  const size_t unpadded = 10 + header.size() + 1;  // magic, version, length, header, newline
  header.append((64 - unpadded % 64) % 64, ' ');
  header += '\n';
  std::string out(kMagic);
  out += static_cast<char>(header.size() & 0xFF);
  out += static_cast<char>(header.size() >> 8);
  out += header;
  const size_t bytes = sizeof(T) * static_cast<size_t>(count(shape));
  if (bytes > 0) out.append(reinterpret_cast<const char*>(data), bytes);
  return out;
}

template <class T>
NpyArray<T> parse_npy(std::string_view bytes, const std::string& name) {
  if (bytes.size() < 10 || bytes.substr(0, 8) != kMagic) malformed(name, "no version 1.0 magic");
  const size_t length = static_cast<unsigned char>(bytes[8]) |
                        (static_cast<size_t>(static_cast<unsigned char>(bytes[9])) << 8);
  if (bytes.size() < 10 + length) malformed(name, "its header is cut short");
  const std::string header(bytes.substr(10, length));
  if (header.find(std::string("'descr': '") + descr<T>() + "'") == std::string::npos ||
      header.find("'fortran_order': False") == std::string::npos) {
    throw std::runtime_error("'" + name + "' does not hold a C-order " + descr<T>() + " array");
  }
  NpyArray<T> a;
  a.shape = parse_shape(header, name);
  const std::string_view payload = bytes.substr(10 + length);
  uint64_t n = 1;
  for (int64_t d : a.shape) {
    if (d != 0 && n > payload.size() / static_cast<uint64_t>(d)) {
      malformed(name, "its shape needs more data than the file holds");
    }
    n *= static_cast<uint64_t>(d);
  }
  if (payload.size() != n * sizeof(T)) {
    malformed(name, "it holds " + std::to_string(payload.size()) + " data bytes, its shape says " +
                        std::to_string(n * sizeof(T)));
  }
  a.data.resize(n);
  if (n > 0) std::memcpy(a.data.data(), payload.data(), payload.size());
  return a;
}

template <class T>
void write_npy(const std::string& path, const T* data, const std::vector<int64_t>& shape) {
  write_file_durably(path, npy_bytes(data, shape));
}

template <class T>
NpyArray<T> read_npy(const std::string& path) {
  return parse_npy<T>(read_file(path), path);
}

template std::string npy_bytes<float>(const float*, const std::vector<int64_t>&);
template std::string npy_bytes<double>(const double*, const std::vector<int64_t>&);
template NpyArray<float> parse_npy<float>(std::string_view, const std::string&);
template NpyArray<double> parse_npy<double>(std::string_view, const std::string&);
template void write_npy<float>(const std::string&, const float*, const std::vector<int64_t>&);
template void write_npy<double>(const std::string&, const double*, const std::vector<int64_t>&);
template NpyArray<float> read_npy<float>(const std::string&);
template NpyArray<double> read_npy<double>(const std::string&);

}  // namespace td3sim
