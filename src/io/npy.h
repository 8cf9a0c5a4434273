#pragma once
// NumPy .npy files (format version 1.0, little-endian, C order), which numpy.load reads as they
// are: float32 and float64 arrays of one or two dimensions, for checkpoints and cross-checks.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace td3sim {

template <class T>
struct NpyArray {
  std::vector<int64_t> shape;
  std::vector<T> data;
};

// T: float or double. The bytes of a .npy file holding `data` with `shape`.
template <class T>
std::string npy_bytes(const T* data, const std::vector<int64_t>& shape);
// Parses the bytes of a .npy file; throws std::runtime_error naming `name` when they are not a
// well-formed C-order array of T whose data is exactly as long as its shape says.
template <class T>
NpyArray<T> parse_npy(std::string_view bytes, const std::string& name);

// The same through a file, written durably (files.h); errors name the file.
template <class T>
void write_npy(const std::string& path, const T* data, const std::vector<int64_t>& shape);
template <class T>
NpyArray<T> read_npy(const std::string& path);

}  // namespace td3sim
