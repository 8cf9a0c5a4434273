#pragma once
// The AVX-512 register-tile kernels of the BFP GEMM (internal to gemm.cc), built where the CPU
// target has them: the int16 kernel (TD3SIM_INT16_GEMM) and the IFMA kernel (TD3SIM_IFMA_GEMM).
// Each computes exact integer sums of mantissa products for one register tile; gemm.cc packs the
// operands, chooses the kernel and scales the sums.

#include <cstdint>

#include "numerics/gemm_exact.h"
#include "numerics/matrix.h"

#if defined(__AVX512F__) && defined(__AVX512BW__) && defined(__AVX512DQ__)
#include <immintrin.h>
#define TD3SIM_INT16_GEMM 1
#if defined(__AVX512IFMA__)
#define TD3SIM_IFMA_GEMM 1
#endif
#endif

namespace td3sim::numerics::gemm_kernels {

using gemm_exact::Int128;
using gemm_exact::UInt128;

#ifdef TD3SIM_INT16_GEMM
// The int16 kernel: mantissas below 2^15 in magnitude, multiplied in pairs along k
// (vpdpwssd with AVX-512 VNNI, else vpmaddwd + vpaddd) into int32 lanes. A is packed as int16 rows
// of even length, B into panels of 16 columns whose int32 lanes hold the int16 pair
// (B(2p, j), B(2p + 1, j)); odd lengths and partial panels are padded with zeros. The int32 sums
// are flushed to double after each chunk of k, short enough that no chunk sum can pass 2^31 - 1;
// the doubles hold the exact segment sums as long as the double path's bound holds.
constexpr int kPanelWidth = 16;       // columns per B panel: one zmm of int32
constexpr int kKernelRows = 8;        // rows of A per register tile
constexpr int kKernelPanels = 2;      // B panels per register tile
constexpr Index kMinInt16Chunk = 16;  // shorter int32-safe chunks: not worth it, use doubles

inline __m512i multiply_add_pairs(__m512i sum, __m512i a, __m512i b) {
#ifdef __AVX512VNNI__
  // The instruction itself: GCC 12 surrounds _mm512_dpwssd_epi32 with register copies that halve
  // the kernel's speed.
  __asm__("vpdpwssd %2, %1, %0" : "+v"(sum) : "v"(a), "v"(b));
  return sum;
#else
  return _mm512_add_epi32(sum, _mm512_madd_epi16(a, b));
#endif
}

// The register tile's result for one output tile: C(r, j) = fp32(S_rj * row_scale[r] *
// col_scale[j]) (exact products of doubles, one rounding, as evaluate_in_double), j < width.
struct Int16Tile {
  const int16_t* a;  // kRows packed rows of A, a_stride apart
  Index a_stride;
  const int32_t* b;  // kPanels packed panels of B, panel_stride apart
  Index panel_stride;
  Index pairs, chunk_pairs;
  const double* row_scale;
  const double* col_scale;
  // The same scales in fp32, used when the whole sum fits one chunk and every scaling stays in
  // fp32's normal range (fp32_result): fp32(S) rounds once, the two scalings are then exact.
  const float* row_scale_fp32;
  const float* col_scale_fp32;
  bool fp32_result;
  Index width;  // valid columns, <= kPanels * kPanelWidth
  float* c;
  Index c_stride;
  double* partial;  // kKernelRows * kKernelPanels * kPanelWidth: sums of the earlier chunks
};

template <int kRows, int kPanels>
inline void int16_tile(const Int16Tile& t) {
  constexpr int kSums = kRows * kPanels;
  __m512i sums[kSums];
  for (Index begin = 0;; begin += t.chunk_pairs) {
    const Index end = std::min(t.pairs, begin + t.chunk_pairs);
#pragma GCC unroll 16
    for (int s = 0; s < kSums; ++s) sums[s] = _mm512_setzero_si512();
    for (Index p = begin; p < end; ++p) {
      const __m512i first = _mm512_loadu_si512(t.b + p * kPanelWidth);
      const __m512i second =
          kPanels > 1 ? _mm512_loadu_si512(t.b + t.panel_stride + p * kPanelWidth) : first;
#pragma GCC unroll 16
      for (int r = 0; r < kRows; ++r) {
        int32_t pair;
        std::memcpy(&pair, t.a + r * t.a_stride + 2 * p, sizeof pair);
        const __m512i broadcast = _mm512_set1_epi32(pair);
        sums[r * kPanels] = multiply_add_pairs(sums[r * kPanels], broadcast, first);
        if (kPanels > 1) {
          sums[r * kPanels + 1] = multiply_add_pairs(sums[r * kPanels + 1], broadcast, second);
        }
      }
    }
    const bool last = end == t.pairs;
    if (t.fp32_result) {
#pragma GCC unroll 16
      for (int s = 0; s < kSums; ++s) {
        const int r = s / kPanels, v = s % kPanels;
        const Index lanes = std::clamp<Index>(t.width - v * kPanelWidth, 0, kPanelWidth);
        const auto mask = static_cast<__mmask16>(lanes == kPanelWidth ? 0xffff : (1 << lanes) - 1);
        const __m512 values = _mm512_mul_ps(
            _mm512_mul_ps(_mm512_cvtepi32_ps(sums[s]), _mm512_set1_ps(t.row_scale_fp32[r])),
            _mm512_maskz_loadu_ps(mask, t.col_scale_fp32 + v * kPanelWidth));
        _mm512_mask_storeu_ps(t.c + r * t.c_stride + v * kPanelWidth, mask, values);
      }
      break;
    }
#pragma GCC unroll 16
    for (int s = 0; s < kSums; ++s) {
      const int r = s / kPanels, v = s % kPanels;
      double* partial = t.partial + s * kPanelWidth;
      __m512d low = _mm512_cvtepi32_pd(_mm512_castsi512_si256(sums[s]));
      __m512d high = _mm512_cvtepi32_pd(_mm512_extracti64x4_epi64(sums[s], 1));
      if (begin != 0) {
        low = _mm512_add_pd(low, _mm512_loadu_pd(partial));
        high = _mm512_add_pd(high, _mm512_loadu_pd(partial + 8));
      }
      if (!last) {
        _mm512_storeu_pd(partial, low);
        _mm512_storeu_pd(partial + 8, high);
        continue;
      }
      const Index lanes = std::clamp<Index>(t.width - v * kPanelWidth, 0, kPanelWidth);
      const auto mask = static_cast<__mmask16>(lanes == kPanelWidth ? 0xffff : (1 << lanes) - 1);
      const double* col_scale = t.col_scale + v * kPanelWidth;
      const __m512d row_scale = _mm512_set1_pd(t.row_scale[r]);
      low = _mm512_mul_pd(_mm512_mul_pd(low, row_scale),
                          _mm512_maskz_loadu_pd(static_cast<__mmask8>(mask), col_scale));
      high = _mm512_mul_pd(_mm512_mul_pd(high, row_scale),
                           _mm512_maskz_loadu_pd(static_cast<__mmask8>(mask >> 8), col_scale + 8));
      const __m512 values = _mm512_insertf32x8(_mm512_castps256_ps512(_mm512_cvtpd_ps(low)),
                                               _mm512_cvtpd_ps(high), 1);
      _mm512_mask_storeu_ps(t.c + r * t.c_stride + v * kPanelWidth, mask, values);
    }
    if (last) break;
  }
}

template <int kPanels>
inline void int16_tile_rows(int rows, const Int16Tile& t) {
  switch (rows) {
    case 1:
      return int16_tile<1, kPanels>(t);
    case 2:
      return int16_tile<2, kPanels>(t);
    case 3:
      return int16_tile<3, kPanels>(t);
    case 4:
      return int16_tile<4, kPanels>(t);
    case 5:
      return int16_tile<5, kPanels>(t);
    case 6:
      return int16_tile<6, kPanels>(t);
    case 7:
      return int16_tile<7, kPanels>(t);
    default:
      return int16_tile<8, kPanels>(t);
  }
}
#endif  // TD3SIM_INT16_GEMM

#ifdef TD3SIM_IFMA_GEMM
// The IFMA kernel: exact int64 sums of products of mantissas of up to 24 bits, 8 outputs per zmm,
// by vpmadd52luq (the low 52 bits of the product of two unsigned 52-bit lanes, added to a 64-bit
// lane). It multiplies unsigned operands, so each mantissa is offset to a' = q + 2^m in
// [1, 2^(m+1)); a product a'b' < 2^50 is then exact in 52 bits, and
//   sum_k a'b' = sum_k ab + 2^mB sum_k a + 2^mA sum_k b + L 2^(mA + mB),
// so S = sum_k ab follows from the row and column sums of the mantissas. The lanes add modulo
// 2^64, which is harmless: S itself is below 2^63 in magnitude wherever this kernel runs.
// A is packed row by row, B as panels of 8 columns as [k][column]; rows and columns past the
// edges are zeros, whose results are never stored.
constexpr int kIfmaRows = 6;    // rows of A per register tile
constexpr int kIfmaPanels = 4;  // panels of 8 columns per register tile: 24 accumulators
constexpr int kIfmaLanes = 8;

inline __m512i multiply_add_low52(__m512i sum, __m512i a, __m512i b) {
  // The instruction itself, for the same reason as multiply_add_pairs.
  __asm__("vpmadd52luq %2, %1, %0" : "+v"(sum) : "v"(a), "v"(b));
  return sum;
}

struct IfmaTile {
  const uint64_t* a[kIfmaRows];  // the tile's rows of offset mantissas
  const uint64_t* b;             // kIfmaPanels panels of offset mantissas, panel_stride apart
  Index panel_stride;
  Index length;
  const uint64_t* row_offset;  // per row: 2^mB sum_k a + L 2^(mA + mB)
  const uint64_t* col_offset;  // per column: 2^mA sum_k b
  int64_t* sums;               // kIfmaRows x kIfmaPanels x 8: S of every output of the tile
};

inline void ifma_tile(const IfmaTile& t) {
  __m512i acc[kIfmaRows][kIfmaPanels];
#pragma GCC unroll 32
  for (int r = 0; r < kIfmaRows; ++r) {
    for (int p = 0; p < kIfmaPanels; ++p) acc[r][p] = _mm512_setzero_si512();
  }
  for (Index k = 0; k < t.length; ++k) {
    __m512i b[kIfmaPanels];
#pragma GCC unroll 4
    for (int p = 0; p < kIfmaPanels; ++p) {
      b[p] = _mm512_loadu_si512(t.b + p * t.panel_stride + k * kIfmaLanes);
    }
#pragma GCC unroll 6
    for (int r = 0; r < kIfmaRows; ++r) {
      const __m512i a = _mm512_set1_epi64(static_cast<long long>(t.a[r][k]));
#pragma GCC unroll 4
      for (int p = 0; p < kIfmaPanels; ++p) acc[r][p] = multiply_add_low52(acc[r][p], a, b[p]);
    }
  }
#pragma GCC unroll 6
  for (int r = 0; r < kIfmaRows; ++r) {
    const __m512i row = _mm512_set1_epi64(static_cast<long long>(t.row_offset[r]));
#pragma GCC unroll 4
    for (int p = 0; p < kIfmaPanels; ++p) {
      const __m512i col = _mm512_loadu_si512(t.col_offset + p * kIfmaLanes);
      const __m512i sum = _mm512_sub_epi64(_mm512_sub_epi64(acc[r][p], row), col);
      _mm512_storeu_si512(t.sums + (r * kIfmaPanels + p) * kIfmaLanes, sum);
    }
  }
}
#endif  // TD3SIM_IFMA_GEMM

}  // namespace td3sim::numerics::gemm_kernels
