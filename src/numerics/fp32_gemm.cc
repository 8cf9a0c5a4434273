// fp32 GEMM with Eigen's bits, faster (see gemm.h). Eigen multiplies a row-major C = A·B as the
// column-major Cᵀ = Bᵀ·Aᵀ. Its GEBP kernel walks C's columns in blocks of mc (its cache blocking)
// and, inside a block, in register tiles of 3 and then 2 packets of columns, whose every output
// is one FMA chain over k in order from +0, added once to the zeroed result (which turns -0 into
// +0). The block's next columns take tiles of 1, 1/2 and 1/4 packet, which (for C's rows in
// groups of 4) chain even and odd k apart over the first 8·floor(K/8) k, add the two, and chain
// the rest of k on; C's last M mod 4 rows chain all of k there. The block's last columns (fewer
// than a quarter packet) take yet other paths. Where Eigen keeps the whole depth in one block,
// those regions are a prefix [0, chain), a run [chain, split) and a suffix of C's columns; the
// kernels below compute the first two as Eigen does, and Eigen itself computes the suffix, as a
// product of its own that takes the same paths.
#include <Eigen/Core>
#include <algorithm>
#include <stdexcept>
#include <string>
#include <vector>

#include "numerics/gemm.h"

#if defined(__AVX512F__) && defined(__FMA__)
#include <immintrin.h>
#define TD3SIM_FP32_CHAIN_KERNEL 1
#endif

namespace td3sim::numerics {
namespace {

using EigenTraits = Eigen::internal::gebp_traits<float, float>;

// Eigen's switch to a coefficient-wise product for tiny sizes (EIGEN_GEMM_TO_COEFFBASED_THRESHOLD
// in Eigen 3.4's GeneralProduct.h), and its matrix-vector path for a single row or column.
bool eigen_uses_gebp(Index m, Index k, Index n) {
  return m >= 2 && n >= 2 && k >= 1 && m + k + n >= 20;
}

}  // namespace

Fp32Columns eigen_fp32_columns(Index m, Index k, Index n) {
  if (!eigen_uses_gebp(m, k, n)) return {};
  // Eigen's blocking of the transposed product: kc over the depth, mc over C's columns, nc over
  // its rows.
  Index kc = k, mc = n, nc = m;
  Eigen::internal::computeProductBlockingSizes<float, float, 1, Index>(kc, mc, nc, Index{1});
  if (kc < k) return {};  // the depth is split: each block's chain is added to the last
  const Index packet = EigenTraits::LhsProgress;
  if (EigenTraits::mr < 3 * packet || EigenTraits::nr != 4) return {};  // another tiling
  Fp32Columns columns;
  for (Index begin = 0; begin < n; begin += mc) {
    if (columns.chain != begin) return {};  // an earlier block ended in other tiles
    const Index width = std::min(mc, n - begin);
    const Index three = width / (3 * packet) * (3 * packet);
    const Index two = three + (width - three) / (2 * packet) * (2 * packet);
    Index fractions = two;
    for (const Index lanes : {packet, packet / 2, packet / 4}) {
      fractions += (width - fractions) / lanes * lanes;
    }
    columns.chain = begin + two;
    columns.split = begin + fractions;
  }
  // The split tiles' row groups of 4 are counted per block of nc rows; one block is modelled.
  if (columns.split > columns.chain && nc < m) columns.split = columns.chain;
  const Index rest = n - columns.split;
  // Eigen alone on the suffix must take the paths it takes there in the whole product: GEBP in
  // one depth block, which rules out a single column (its matrix-vector path).
  if (rest != 0 && !eigen_uses_gebp(m, k, rest)) return {};
  return columns;
}

namespace {

#ifdef TD3SIM_FP32_CHAIN_KERNEL
constexpr int kPacket = 16;  // floats per zmm
constexpr int kTileRows = 8;
constexpr int kTilePanels = 3;  // 48 columns: 24 accumulators

// C(r, j) = +0 + sum_k A(r, k) B(k, j) as one FMA chain in k order, for kRows rows and kPanels
// packets of columns. A(r, k) is a[r * lda + k], or a[k * lda + r] when A is a transpose; B is
// row-major with stride ldb.
template <int kRows, int kPanels, bool kTransposedA>
void chain_tile(const float* a, Index lda, const float* b, Index ldb, Index depth, float* c,
                Index ldc) {
  __m512 acc[kRows][kPanels];
#pragma GCC unroll 24
  for (int r = 0; r < kRows; ++r) {
    for (int p = 0; p < kPanels; ++p) acc[r][p] = _mm512_setzero_ps();
  }
  // Row r of the tile, at k, is a[r] of column k (A transposed: one pointer per k) or, with
  // a row-major A, a0[r * lda] for r < 4 and a4[(r - 4) * lda] after: two moving pointers and
  // lda, 3 lda as scaled indices, so that the row addresses do not spill out of registers.
  const Index lda3 = 3 * lda;
  const float* a0 = a;
  const float* a4 = kRows > 4 ? a + 4 * lda : a;
  const float* b_row = b;
  for (Index k = 0; k < depth; ++k) {
    __m512 row[kPanels];
#pragma GCC unroll 3
    for (int p = 0; p < kPanels; ++p) row[p] = _mm512_loadu_ps(b_row + p * kPacket);
#pragma GCC unroll 8
    for (int r = 0; r < kRows; ++r) {
      float x;
      if constexpr (kTransposedA) {
        x = a0[r];
      } else {
        const float* base = r < 4 ? a0 : a4;
        const int q = r % 4;
        x = q == 0 ? base[0] : q == 1 ? base[lda] : q == 2 ? base[2 * lda] : base[lda3];
      }
      const __m512 v = _mm512_set1_ps(x);
#pragma GCC unroll 3
      for (int p = 0; p < kPanels; ++p) acc[r][p] = _mm512_fmadd_ps(v, row[p], acc[r][p]);
    }
    if constexpr (kTransposedA) {
      a0 += lda;
    } else {
      ++a0;
      ++a4;
    }
    b_row += ldb;
  }
  const __m512 zero = _mm512_setzero_ps();
#pragma GCC unroll 24
  for (int r = 0; r < kRows; ++r) {
    for (int p = 0; p < kPanels; ++p) {
      _mm512_storeu_ps(c + r * ldc + p * kPacket, _mm512_add_ps(acc[r][p], zero));
    }
  }
}

template <int kPanels, bool kTransposedA>
void chain_tile_rows(int rows, const float* a, Index lda, const float* b, Index ldb, Index depth,
                     float* c, Index ldc) {
  switch (rows) {
#define TD3SIM_ROWS(n) \
  case n:              \
    return chain_tile<n, kPanels, kTransposedA>(a, lda, b, ldb, depth, c, ldc);
    TD3SIM_ROWS(1)
    TD3SIM_ROWS(2)
    TD3SIM_ROWS(3)
    TD3SIM_ROWS(4)
    TD3SIM_ROWS(5)
    TD3SIM_ROWS(6)
    TD3SIM_ROWS(7)
#undef TD3SIM_ROWS
    default:
      return chain_tile<kTileRows, kPanels, kTransposedA>(a, lda, b, ldb, depth, c, ldc);
  }
}

// The split tiles' columns (fewer than 2 packets, as masks of the two) for kRows rows: with kSplit,
// even and odd k chained apart over the first 8·floor(K/8), the two added, the rest of k chained
// on (Eigen's tiles of a packet or a fraction of one, for C's rows in groups of 4); without, one
// chain over all of k (the rows past the last group of 4).
template <int kRows, int kPanels, bool kSplit, bool kTransposedA>
void split_tile(const float* a, Index lda, const float* b, Index ldb, Index depth, float* c,
                Index ldc, const __mmask16 (&masks)[2]) {
  __m512 even[kRows][kPanels], odd[kRows][kPanels];
#pragma GCC unroll 16
  for (int r = 0; r < kRows; ++r) {
    for (int p = 0; p < kPanels; ++p) even[r][p] = odd[r][p] = _mm512_setzero_ps();
  }
  const auto at = [&](int r, Index k) { return kTransposedA ? a[k * lda + r] : a[r * lda + k]; };
  const auto step = [&](Index k, __m512(&acc)[kRows][kPanels]) {
    __m512 row[kPanels];
#pragma GCC unroll 2
    for (int p = 0; p < kPanels; ++p) {
      row[p] = _mm512_maskz_loadu_ps(masks[p], b + k * ldb + p * kPacket);
    }
#pragma GCC unroll 8
    for (int r = 0; r < kRows; ++r) {
      const __m512 v = _mm512_set1_ps(at(r, k));
#pragma GCC unroll 2
      for (int p = 0; p < kPanels; ++p) acc[r][p] = _mm512_fmadd_ps(v, row[p], acc[r][p]);
    }
  };
  Index k = 0;
  if constexpr (kSplit) {
    for (; k < (depth & ~Index{7}); k += 2) {
      step(k, even);
      step(k + 1, odd);
    }
#pragma GCC unroll 16
    for (int r = 0; r < kRows; ++r) {
      for (int p = 0; p < kPanels; ++p) even[r][p] = _mm512_add_ps(even[r][p], odd[r][p]);
    }
  }
  for (; k < depth; ++k) step(k, even);
  const __m512 zero = _mm512_setzero_ps();
#pragma GCC unroll 16
  for (int r = 0; r < kRows; ++r) {
    for (int p = 0; p < kPanels; ++p) {
      _mm512_mask_storeu_ps(c + r * ldc + p * kPacket, masks[p], _mm512_add_ps(even[r][p], zero));
    }
  }
}

// The split tiles over all rows: groups of 4 rows split (two groups per tile where they can),
// the last M mod 4 rows one chain each.
template <int kPanels, bool kTransposedA>
void split_columns(const float* a, Index lda, const float* b, Index ldb, Index depth, float* c,
                   Index ldc, Index rows, const __mmask16 (&masks)[2]) {
  const auto row_a = [&](Index i) { return a + (kTransposedA ? i : i * lda); };
  const Index groups = rows / 4 * 4;
  Index i = 0;
  for (; i + 8 <= groups; i += 8) {
    split_tile<8, kPanels, true, kTransposedA>(row_a(i), lda, b, ldb, depth, c + i * ldc, ldc,
                                               masks);
  }
  if (i < groups) {
    split_tile<4, kPanels, true, kTransposedA>(row_a(i), lda, b, ldb, depth, c + i * ldc, ldc,
                                               masks);
  }
  float* const c_rest = c + groups * ldc;
  switch (rows - groups) {
    case 1:
      return split_tile<1, kPanels, false, kTransposedA>(row_a(groups), lda, b, ldb, depth, c_rest,
                                                         ldc, masks);
    case 2:
      return split_tile<2, kPanels, false, kTransposedA>(row_a(groups), lda, b, ldb, depth, c_rest,
                                                         ldc, masks);
    case 3:
      return split_tile<3, kPanels, false, kTransposedA>(row_a(groups), lda, b, ldb, depth, c_rest,
                                                         ldc, masks);
    default:
      return;
  }
}

// Columns [0, chain) of C = op(A)·B as single chains and [chain, split) as the split tiles
// above; B row-major with stride ldb.
template <bool kTransposedA>
void kernel_columns(const Matrix& a, const float* b, Index ldb, const Fp32Columns& columns,
                    Matrix& c) {
  const Index rows = c.rows(), depth = kTransposedA ? a.rows() : a.cols();
  const Index lda = a.outerStride(), ldc = c.outerStride();
  const Index chain = columns.chain;
  if (columns.split > chain) {
    const Index width = columns.split - chain;  // < 2 packets
    const auto lanes = [](Index n) {
      return static_cast<__mmask16>(n >= kPacket ? 0xffff : n <= 0 ? 0 : (1u << n) - 1);
    };
    const __mmask16 masks[2] = {lanes(width), lanes(width - kPacket)};
    if (width > kPacket) {
      split_columns<2, kTransposedA>(a.data(), lda, b + chain, ldb, depth, c.data() + chain, ldc,
                                     rows, masks);
    } else {
      split_columns<1, kTransposedA>(a.data(), lda, b + chain, ldb, depth, c.data() + chain, ldc,
                                     rows, masks);
    }
  }
  for (Index j = 0; j < chain; j += kTilePanels * kPacket) {
    const int panels = static_cast<int>(std::min<Index>(kTilePanels, (chain - j) / kPacket));
    for (Index i = 0; i < rows; i += kTileRows) {
      const int tile_rows = static_cast<int>(std::min<Index>(kTileRows, rows - i));
      const float* a_tile = a.data() + (kTransposedA ? i : i * lda);
      float* c_tile = c.data() + i * ldc + j;
      if (panels == 3) {
        chain_tile_rows<3, kTransposedA>(tile_rows, a_tile, lda, b + j, ldb, depth, c_tile, ldc);
      } else if (panels == 2) {
        chain_tile_rows<2, kTransposedA>(tile_rows, a_tile, lda, b + j, ldb, depth, c_tile, ldc);
      } else {
        chain_tile_rows<1, kTransposedA>(tile_rows, a_tile, lda, b + j, ldb, depth, c_tile, ldc);
      }
    }
  }
}
#endif  // TD3SIM_FP32_CHAIN_KERNEL

// Eigen's product of the operands as given, into `out` (or a block of it).
template <class Out>
void eigen_product(const Matrix& a, bool transpose_a, const Matrix& b, bool transpose_b,
                   Index first_col, Out&& out) {
  const Index cols = out.cols();
  if (transpose_a && transpose_b) {
    out.noalias() = a.transpose() * b.transpose().middleCols(first_col, cols);
  } else if (transpose_a) {
    out.noalias() = a.transpose() * b.middleCols(first_col, cols);
  } else if (transpose_b) {
    out.noalias() = a * b.transpose().middleCols(first_col, cols);
  } else {
    out.noalias() = a * b.middleCols(first_col, cols);
  }
}

}  // namespace

void fp32_gemm(const Matrix& a, bool transpose_a, const Matrix& b, bool transpose_b, Matrix& out) {
  const Index m = transpose_a ? a.cols() : a.rows(), k = transpose_a ? a.rows() : a.cols();
  const Index k_b = transpose_b ? b.cols() : b.rows(), n = transpose_b ? b.rows() : b.cols();
  if (k != k_b) {
    throw std::invalid_argument("fp32_gemm: op(A) is " + std::to_string(m) + "x" +
                                std::to_string(k) + ", op(B) is " + std::to_string(k_b) + "x" +
                                std::to_string(n) + ": inner dimensions differ");
  }
  out.resize(m, n);
  Fp32Columns columns;
#ifdef TD3SIM_FP32_CHAIN_KERNEL
  if (EigenTraits::LhsProgress == kPacket) columns = eigen_fp32_columns(m, k, n);
#endif
  const Index ours = columns.split;
  if (ours == 0) {
    eigen_product(a, transpose_a, b, transpose_b, 0, out);
    return;
  }
#ifdef TD3SIM_FP32_CHAIN_KERNEL
  const float* b_rows = b.data();
  Index ldb = b.outerStride();
  if (transpose_b) {
    // Bᵀ's first columns as a row-major K x ours block (Eigen packs its operands too), padded by
    // a packet so that the split tiles' masked loads stay inside it.
    thread_local std::vector<float> packed;
    ldb = ours;
    packed.resize(static_cast<size_t>(k * ldb + kPacket));
    constexpr Index kBlock = 16;
    for (Index j0 = 0; j0 < ours; j0 += kBlock) {
      for (Index k0 = 0; k0 < k; k0 += kBlock) {
        const Index j1 = std::min(ours, j0 + kBlock), k1 = std::min(k, k0 + kBlock);
        for (Index j = j0; j < j1; ++j) {
          for (Index kk = k0; kk < k1; ++kk) packed[kk * ldb + j] = b(j, kk);
        }
      }
    }
    b_rows = packed.data();
  }
  if (transpose_a) {
    kernel_columns<true>(a, b_rows, ldb, columns, out);
  } else {
    kernel_columns<false>(a, b_rows, ldb, columns, out);
  }
#endif
  if (ours < n) eigen_product(a, transpose_a, b, transpose_b, ours, out.rightCols(n - ours));
}

Matrix fp32_gemm(const ConstMatrixRef& a, const ConstMatrixRef& b) {
  Matrix out;
  fp32_gemm(a, b, out);
  return out;
}

void fp32_gemm(const ConstMatrixRef& a, const ConstMatrixRef& b, Matrix& out) {
  if (a.cols() != b.rows()) {
    throw std::invalid_argument("fp32_gemm: A is " + std::to_string(a.rows()) + "x" +
                                std::to_string(a.cols()) + ", B is " + std::to_string(b.rows()) +
                                "x" + std::to_string(b.cols()) + ": inner dimensions differ");
  }
  out.resize(a.rows(), b.cols());
  out.noalias() = a * b;
}

}  // namespace td3sim::numerics
