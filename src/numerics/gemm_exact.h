#pragma once
// The exact integer arithmetic of the BFP GEMM (internal to gemm.cc): 128-bit sums, the ranges of
// k over which both operands' shared exponents are fixed, and the one rounding of an exact sum to
// fp32.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#include "numerics/matrix.h"

namespace td3sim::numerics::gemm_exact {

__extension__ typedef __int128 Int128;
__extension__ typedef unsigned __int128 UInt128;

constexpr UInt128 kExactInDouble = UInt128{1} << 53;
constexpr UInt128 kExactInInt64 = UInt128{1} << 63;

// A range of k over which both operands' shared exponents are fixed for every output.
struct Segment {
  Index begin = 0;
  Index end = 0;
  Index length() const { return end - begin; }
};

inline std::vector<Segment> reduction_segments(Index depth, Index a_block_cols,
                                               Index b_block_rows) {
  std::vector<Segment> segments;
  for (Index k = 0; k < depth;) {
    const Index next_a = (k / a_block_cols + 1) * a_block_cols;
    const Index next_b = (k / b_block_rows + 1) * b_block_rows;
    const Index end = std::min({depth, next_a, next_b});
    segments.push_back({k, end});
    k = end;
  }
  return segments;
}

inline int bit_length(UInt128 value) {
  const auto high = static_cast<uint64_t>(value >> 64);
  const auto low = static_cast<uint64_t>(value);
  if (high != 0) return 128 - __builtin_clzll(high);
  return low != 0 ? 64 - __builtin_clzll(low) : 0;
}

// 2^exponent for exponent in [-1022, 1023] (ldexp's value, without the call).
inline double power_of_two(int exponent) {
  const uint64_t bits = static_cast<uint64_t>(exponent + 1023) << 52;
  double value;
  std::memcpy(&value, &bits, sizeof value);
  return value;
}

// Round-to-nearest-even fp32 value of sum * 2^scale_exponent, where row_scale * col_scale is
// 2^scale_exponent split into two factors that are each exact doubles.
inline float round_to_float(Int128 sum, int scale_exponent, double row_scale, double col_scale) {
  const UInt128 magnitude = sum < 0 ? -static_cast<UInt128>(sum) : static_cast<UInt128>(sum);
  if (magnitude <= kExactInDouble) {
    return static_cast<float>(static_cast<double>(static_cast<int64_t>(sum)) * row_scale *
                              col_scale);
  }
  if (magnitude < kExactInInt64) {
    // int64 -> float rounds once (to nearest even); scaling that by 2^scale_exponent is exact
    // unless the result falls below the normal range, where the subnormal grid is coarser.
    const double scaled =
        static_cast<double>(static_cast<float>(static_cast<int64_t>(sum))) * row_scale * col_scale;
    if (std::fabs(scaled) >= std::numeric_limits<float>::min()) return static_cast<float>(scaled);
  }
  const int leading_exponent = bit_length(magnitude) - 1 + scale_exponent;
  const int last_kept_exponent = std::max(leading_exponent - 23, -149);
  const int dropped_bits = last_kept_exponent - scale_exponent;  // > 0 since magnitude > 2^53
  float rounded = 0.0f;
  if (dropped_bits < 128) {
    UInt128 kept = magnitude >> dropped_bits;
    const UInt128 remainder = magnitude - (kept << dropped_bits);
    const UInt128 half = UInt128{1} << (dropped_bits - 1);
    if (remainder > half || (remainder == half && (kept & 1) != 0)) ++kept;
    rounded = std::ldexp(static_cast<float>(static_cast<uint64_t>(kept)), last_kept_exponent);
  }
  return sum < 0 ? -rounded : rounded;
}

}  // namespace td3sim::numerics::gemm_exact
