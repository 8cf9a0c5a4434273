#pragma once
// ceil(a / b) for a >= 0, b > 0: the count of b-sized pieces that cover a (folds, beats, words).

#include <cstdint>

namespace td3sim::modules {

constexpr int64_t ceil_div(int64_t a, int64_t b) {
  return (a + b - 1) / b;
}

}  // namespace td3sim::modules
