#include "numerics/gemm.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "numerics/gemm_exact.h"
#include "numerics/gemm_kernels.h"

namespace td3sim::numerics {
namespace {

using namespace gemm_exact;
#ifdef TD3SIM_INT16_GEMM
using namespace gemm_kernels;
#endif

using DoubleMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// The AVX-512 register-tile kernels (gemm_kernels.h) are used below where they are built.

std::string shapes(const char* kernel, Index a_rows, Index a_cols, Index b_rows, Index b_cols) {
  return std::string(kernel) + ": A is " + std::to_string(a_rows) + "x" + std::to_string(a_cols) +
         ", B is " + std::to_string(b_rows) + "x" + std::to_string(b_cols) +
         ": inner dimensions differ";
}

// Scratch buffers reused across calls on one thread, so that the training loop's many
// same-shaped GEMMs allocate (and page-fault) nothing but their results.
struct Workspace {
  DoubleMatrix a_double, b_double, products, b_magnitude;
  Eigen::Matrix<int64_t, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> sums;
  Eigen::VectorXd row_l1, row_max;
  Eigen::RowVectorXd col_l1, col_max, a_magnitude_row, magnitude_row;
  Matrix segment_values;
  std::vector<int16_t> a_int16;  // the int16 kernel's packed A
  std::vector<int32_t> b_pairs;  // and B
  std::vector<float> row_scale_fp32, col_scale_fp32;
  std::vector<uint64_t> a_offset, b_offset;      // the IFMA kernel's packed A and B
  std::vector<uint64_t> row_offset, col_offset;  // and its corrections
  std::vector<int64_t> accumulators64;
  std::vector<Int128> accumulators128;
};

Workspace& thread_workspace() {
  thread_local Workspace workspace;
  return workspace;
}

class BfpGemm {
 public:
  BfpGemm(const BfpMatrix& a, const BfpMatrix& b, int accumulator_bits, BfpKernels kernels)
      : a_(a), b_(b), kernels_(kernels) {
    if (a.cols() != b.rows()) {
      throw std::invalid_argument(shapes("bfp_gemm", a.rows(), a.cols(), b.rows(), b.cols()));
    }
    if (accumulator_bits != 0 &&
        (accumulator_bits < kMinAccumulatorBits || accumulator_bits > kMaxAccumulatorBits)) {
      throw std::invalid_argument(
          "bfp_gemm: accumulator_bits = " + std::to_string(accumulator_bits) +
          ": allowed 0 (exact) or [" + std::to_string(kMinAccumulatorBits) + ", " +
          std::to_string(kMaxAccumulatorBits) + "]");
    }
    if (accumulator_bits != 0) {
      accumulator_limit_ = static_cast<int64_t>((UInt128{1} << (accumulator_bits - 1)) - 1);
    }
    max_product_ =
        ((UInt128{1} << a.format.mantissa_bits) - 1) * ((UInt128{1} << b.format.mantissa_bits) - 1);
  }

  void run(Matrix& result) {
    const Index rows = a_.rows(), cols = b_.cols();
    result.resize(rows, cols);
    if (a_.cols() == 0) result.setZero();
    row_exponent_.resize(rows);
    row_scale_.resize(rows);
    col_exponent_.resize(cols);
    col_scale_.resize(cols);
    bool first = true;
    for (const Segment& segment : reduction_segments(a_.cols(), a_.block_cols, b_.block_rows)) {
      set_scales(segment);
      if (first) {
        evaluate(segment, result);
        first = false;
      } else {
        work_.segment_values.resize(rows, cols);
        evaluate(segment, work_.segment_values);
        result += work_.segment_values;
      }
    }
    apply_non_finite(result);
  }

 private:
  bool saturates(UInt128 bound) const {
    return accumulator_limit_ != 0 && bound > static_cast<UInt128>(accumulator_limit_);
  }

  void set_scales(const Segment& segment) {
    const int a_offset = a_.format.mantissa_bits - 1, b_offset = b_.format.mantissa_bits - 1;
    const Index a_block_col = segment.begin / a_.block_cols;
    for (Index i = 0; i < a_.rows(); ++i) {
      row_exponent_[i] = a_.exponents(i / a_.block_rows, a_block_col) - a_offset;
      row_scale_[i] = power_of_two(row_exponent_[i]);
    }
    const Index b_block_row = segment.begin / b_.block_rows;
    for (Index j = 0; j < b_.cols(); ++j) {
      col_exponent_[j] = b_.exponents(b_block_row, j / b_.block_cols) - b_offset;
      col_scale_[j] = power_of_two(col_exponent_[j]);
    }
  }

  void evaluate(const Segment& segment, Matrix& values) {
    const UInt128 bound = static_cast<UInt128>(segment.length()) * max_product_;
    const bool fast = kernels_ != BfpKernels::scalar, native = kernels_ == BfpKernels::all;
    const Index chunk = native ? int16_chunk() : 0;
    if (fast && bound <= kExactInDouble && chunk > 0) {
      evaluate_int16(segment, chunk, values);
      if (saturates(bound)) recompute_saturating_rows(segment, bound, values);
      return;
    }
    if (native && have_ifma() && !saturates(bound) && bound < kExactInInt64) {
      evaluate_ifma(segment, bound, values);
      return;
    }
    if (fast && bound <= kExactInDouble) {
      evaluate_in_double(segment, values);
      if (saturates(bound)) recompute_saturating_rows(segment, bound, values);
      return;
    }
    if (fast && !saturates(bound) && bound < kExactInInt64) {
      evaluate_k_chunks(segment, values);
      return;
    }
    for (Index i = 0; i < a_.rows(); ++i) evaluate_row_scalar(segment, bound, i, values);
  }

  static constexpr bool have_ifma() {
#ifdef TD3SIM_IFMA_GEMM
    return true;
#else
    return false;
#endif
  }

#ifdef TD3SIM_IFMA_GEMM
  void evaluate_ifma(const Segment& segment, UInt128 bound, Matrix& values) {
    const Index rows = a_.rows(), cols = b_.cols(), length = segment.length();
    if (rows == 0 || cols == 0) return;
    const int m_a = a_.format.mantissa_bits, m_b = b_.format.mantissa_bits;
    const Index row_tiles = (rows + kIfmaRows - 1) / kIfmaRows;
    const Index panels = (cols + kIfmaLanes - 1) / kIfmaLanes;
    const Index padded_panels = (panels + kIfmaPanels - 1) / kIfmaPanels * kIfmaPanels;
    const Index padded_cols = padded_panels * kIfmaLanes;
    const Index panel_stride = length * kIfmaLanes;
    const uint64_t a_shift = uint64_t{1} << m_a, b_shift = uint64_t{1} << m_b;

    // A: offset mantissas row by row, then one row of zeros for the tiles' padding rows; the row
    // corrections. (Buffers are resized, not refilled: a fill of the whole buffer costs 3% of
    // BFP24's iteration.)
    work_.a_offset.resize(static_cast<size_t>((rows + 1) * length));
    work_.row_offset.assign(static_cast<size_t>(row_tiles * kIfmaRows), 0);
    std::fill(work_.a_offset.begin() + rows * length, work_.a_offset.end(), 0);
    const __m512i a_bias = _mm512_set1_epi64(static_cast<long long>(a_shift));
    for (Index i = 0; i < rows; ++i) {
      const int32_t* in = a_.mantissas.row(i).data() + segment.begin;
      uint64_t* out = work_.a_offset.data() + i * length;
      __m512i sum = _mm512_setzero_si512();
      for (Index k = 0; k < length; k += kIfmaLanes) {
        const Index width = std::min<Index>(kIfmaLanes, length - k);
        const auto mask = static_cast<__mmask8>((1u << width) - 1);
        const __m512i q = _mm512_cvtepi32_epi64(_mm256_maskz_loadu_epi32(mask, in + k));
        sum = _mm512_add_epi64(sum, q);
        _mm512_mask_storeu_epi64(out + k, mask, _mm512_add_epi64(q, a_bias));
      }
      work_.row_offset[i] = (static_cast<uint64_t>(_mm512_reduce_add_epi64(sum)) << m_b) +
                            (static_cast<uint64_t>(length) << (m_a + m_b));
    }
    const uint64_t* zero_row = work_.a_offset.data() + rows * length;
    // B: offset mantissas as panels of 8 columns, [k][column]; the column corrections.
    work_.b_offset.resize(static_cast<size_t>(padded_panels * panel_stride));
    std::fill(work_.b_offset.begin() + panels * panel_stride, work_.b_offset.end(), 0);
    work_.col_offset.assign(static_cast<size_t>(padded_cols), 0);
    const __m512i b_bias = _mm512_set1_epi64(static_cast<long long>(b_shift));
    const Index b_stride = b_.mantissas.outerStride();
    for (Index panel = 0; panel < panels; ++panel) {
      const Index first = panel * kIfmaLanes, width = std::min<Index>(kIfmaLanes, cols - first);
      const auto mask = static_cast<__mmask8>((1u << width) - 1);
      const int32_t* in = b_.mantissas.data() + segment.begin * b_stride + first;
      uint64_t* out = work_.b_offset.data() + panel * panel_stride;
      __m512i sum = _mm512_setzero_si512();
      for (Index k = 0; k < length; ++k) {
        const __m512i q = _mm512_cvtepi32_epi64(_mm256_maskz_loadu_epi32(mask, in + k * b_stride));
        sum = _mm512_add_epi64(sum, q);
        _mm512_storeu_si512(out + k * kIfmaLanes, _mm512_maskz_add_epi64(mask, q, b_bias));
      }
      _mm512_storeu_si512(work_.col_offset.data() + first, _mm512_slli_epi64(sum, m_a));
    }

    const bool fp32_result = fp32_scalings_exact(bit_length(bound));
    if (fp32_result) {
      work_.row_scale_fp32.assign(row_scale_.begin(), row_scale_.end());
      work_.col_scale_fp32.assign(col_scale_.begin(), col_scale_.end());
      work_.col_scale_fp32.resize(static_cast<size_t>(padded_cols), 1.0f);
    }
    const float* const row_scale_fp32 = work_.row_scale_fp32.data();
    const float* const col_scale_fp32 = work_.col_scale_fp32.data();
    alignas(64) int64_t sums[kIfmaRows * kIfmaPanels * kIfmaLanes];
    IfmaTile tile{};
    tile.panel_stride = panel_stride;
    tile.length = length;
    tile.sums = sums;
    for (Index panel = 0; panel < padded_panels; panel += kIfmaPanels) {
      const Index first = panel * kIfmaLanes;
      tile.b = work_.b_offset.data() + panel * panel_stride;
      tile.col_offset = work_.col_offset.data() + first;
      for (Index t = 0; t < row_tiles; ++t) {
        const Index i0 = t * kIfmaRows;
        const int tile_rows = static_cast<int>(std::min<Index>(kIfmaRows, rows - i0));
        for (int r = 0; r < kIfmaRows; ++r) {
          tile.a[r] = r < tile_rows ? work_.a_offset.data() + (i0 + r) * length : zero_row;
        }
        tile.row_offset = work_.row_offset.data() + i0;
        ifma_tile(tile);
        for (int r = 0; r < tile_rows; ++r) {
          const Index i = i0 + r;
          float* out = values.row(i).data();
          const __m256 row_scale = _mm256_set1_ps(fp32_result ? row_scale_fp32[i] : 1.0f);
          for (int p = 0; p < kIfmaPanels; ++p) {
            const Index j0 = first + p * kIfmaLanes;
            if (j0 >= cols) break;
            const int64_t* s = sums + (r * kIfmaPanels + p) * kIfmaLanes;
            const Index width = std::min<Index>(kIfmaLanes, cols - j0);
            if (fp32_result) {
              // int64 -> fp32 rounds once; both scalings are then exact.
              const __m256 v =
                  _mm256_mul_ps(_mm256_mul_ps(_mm512_cvtepi64_ps(_mm512_load_si512(s)), row_scale),
                                _mm256_loadu_ps(col_scale_fp32 + j0));
              _mm256_mask_storeu_ps(out + j0, static_cast<__mmask8>((1u << width) - 1), v);
            } else {
              for (Index j = j0; j < j0 + width; ++j) {
                out[j] = round_to_float(s[j - j0], row_exponent_[i] + col_exponent_[j],
                                        row_scale_[i], col_scale_[j]);
              }
            }
          }
        }
      }
    }
  }
#else
  void evaluate_ifma(const Segment&, UInt128, Matrix&) {}
#endif

  void evaluate_in_double(const Segment& segment, Matrix& values) {
    prepare_doubles();
    work_.products.noalias() = work_.a_double.middleCols(segment.begin, segment.length()) *
                               work_.b_double.middleRows(segment.begin, segment.length());
    for (Index i = 0; i < a_.rows(); ++i) {
      const double row_scale = row_scale_[i];
      const double* products = work_.products.row(i).data();
      float* out = values.row(i).data();
      for (Index j = 0; j < b_.cols(); ++j) {
        out[j] = static_cast<float>(products[j] * row_scale * col_scale_[j]);
      }
    }
  }

  // The longest run of k whose int32 sum cannot overflow, where the int16 kernel applies; else 0.
  Index int16_chunk() const {
#ifdef TD3SIM_INT16_GEMM
    if (a_.format.mantissa_bits > 15 || b_.format.mantissa_bits > 15) return 0;
    const auto chunk = static_cast<Index>(((UInt128{1} << 31) - 1) / max_product_);
    return chunk >= kMinInt16Chunk ? chunk : 0;
#else
    return 0;
#endif
  }

#ifdef TD3SIM_INT16_GEMM
  void evaluate_int16(const Segment& segment, Index chunk, Matrix& values) {
    const Index rows = a_.rows(), cols = b_.cols(), length = segment.length();
    if (rows == 0 || cols == 0) return;
    const Index pairs = (length + 1) / 2, padded = 2 * pairs;
    const Index panels = (cols + kPanelWidth - 1) / kPanelWidth;
    const Index panel_stride = pairs * kPanelWidth;
    work_.a_int16.resize(static_cast<size_t>(rows * padded));
    for (Index i = 0; i < rows; ++i) {
      const int32_t* in = a_.mantissas.row(i).data() + segment.begin;
      int16_t* out = work_.a_int16.data() + i * padded;
      for (Index k = 0; k < length; ++k) out[k] = static_cast<int16_t>(in[k]);
      if (padded != length) out[length] = 0;
    }
    work_.b_pairs.resize(static_cast<size_t>(panels * panel_stride));
    const __m512i low_half = _mm512_set1_epi32(0xffff);
    const Index b_stride = b_.mantissas.outerStride();
    for (Index panel = 0; panel < panels; ++panel) {
      const Index first = panel * kPanelWidth, width = std::min<Index>(kPanelWidth, cols - first);
      const auto mask = static_cast<__mmask16>(width == kPanelWidth ? 0xffff : (1u << width) - 1);
      const int32_t* in = b_.mantissas.data() + segment.begin * b_stride + first;
      int32_t* out = work_.b_pairs.data() + panel * panel_stride;
      for (Index p = 0; p < length / 2; ++p) {
        const __m512i low = _mm512_maskz_loadu_epi32(mask, in + 2 * p * b_stride);
        const __m512i high = _mm512_maskz_loadu_epi32(mask, in + (2 * p + 1) * b_stride);
        _mm512_storeu_si512(out + p * kPanelWidth, _mm512_or_si512(_mm512_and_si512(low, low_half),
                                                                   _mm512_slli_epi32(high, 16)));
      }
      if (length % 2 != 0) {
        const __m512i low = _mm512_maskz_loadu_epi32(mask, in + (length - 1) * b_stride);
        _mm512_storeu_si512(out + (pairs - 1) * kPanelWidth, _mm512_and_si512(low, low_half));
      }
    }
    alignas(64) double partial[kKernelRows * kKernelPanels * kPanelWidth];
    Int16Tile tile{};
    tile.a_stride = padded;
    tile.panel_stride = panel_stride;
    tile.pairs = pairs;
    tile.chunk_pairs = chunk / 2;
    tile.c_stride = values.outerStride();
    tile.partial = partial;
    tile.fp32_result = pairs <= tile.chunk_pairs && fp32_scalings_exact(31);
    if (tile.fp32_result) {
      work_.row_scale_fp32.assign(row_scale_.begin(), row_scale_.end());
      work_.col_scale_fp32.assign(col_scale_.begin(), col_scale_.end());
    }
    for (Index panel = 0; panel < panels; panel += kKernelPanels) {
      const bool two = panels - panel >= 2;
      const Index first = panel * kPanelWidth;
      tile.b = work_.b_pairs.data() + panel * panel_stride;
      tile.col_scale = col_scale_.data() + first;
      tile.col_scale_fp32 = work_.col_scale_fp32.data() + first;
      tile.width = std::min<Index>(cols - first, (two ? 2 : 1) * kPanelWidth);
      for (Index i0 = 0; i0 < rows; i0 += kKernelRows) {
        const int tile_rows = static_cast<int>(std::min<Index>(kKernelRows, rows - i0));
        tile.a = work_.a_int16.data() + i0 * padded;
        tile.row_scale = row_scale_.data() + i0;
        tile.row_scale_fp32 = work_.row_scale_fp32.data() + i0;
        tile.c = values.data() + i0 * tile.c_stride + first;
        if (two) {
          int16_tile_rows<2>(tile_rows, tile);
        } else {
          int16_tile_rows<1>(tile_rows, tile);
        }
      }
    }
  }

#else
  void evaluate_int16(const Segment&, Index, Matrix&) {}
#endif

  // Both scales are fp32 values, and for integer sums S with 1 <= |S| <= 2^sum_bits (so that
  // fp32(S) <= 2^sum_bits too), S * 2^row_exponent and then * 2^col_exponent stay within fp32's
  // normal range [2^-126, 2^128) for every output.
  bool fp32_scalings_exact(int sum_bits) const {
    const auto [row_min, row_max] = std::minmax_element(row_exponent_.begin(), row_exponent_.end());
    const auto [col_min, col_max] = std::minmax_element(col_exponent_.begin(), col_exponent_.end());
    const int top = 127 - sum_bits;
    return *row_min >= -126 && *row_max <= top && *col_min >= -126 && *col_max <= 127 &&
           *row_min + *col_min >= -126 && *row_max + *col_max <= top;
  }

  // Runs of k short enough for their sums to be exact in a double (BFP24: 32, since its products
  // stay below 2^48; mantissas of at most 24 bits always allow 32), each one double GEMM, the runs'
  // sums added exactly in int64.
  void evaluate_k_chunks(const Segment& segment, Matrix& values) {
    const auto chunk = static_cast<Index>(kExactInDouble / max_product_);
    prepare_doubles();
    work_.sums.setZero(a_.rows(), b_.cols());
    for (Index begin = segment.begin; begin < segment.end; begin += chunk) {
      const Index length = std::min(chunk, segment.end - begin);
      work_.products.noalias() =
          work_.a_double.middleCols(begin, length) * work_.b_double.middleRows(begin, length);
      work_.sums += work_.products.cast<int64_t>();
    }
    round_sums(values);
  }

  void round_sums(Matrix& values) const {
    for (Index i = 0; i < a_.rows(); ++i) {
      for (Index j = 0; j < b_.cols(); ++j) {
        values(i, j) = round_to_float(work_.sums(i, j), row_exponent_[i] + col_exponent_[j],
                                      row_scale_[i], col_scale_[j]);
      }
    }
  }

  // A w-bit accumulator can only saturate where sum_k |qA_ik qB_kj| exceeds its limit. A cheap
  // bound, min(|a_i|_1 max|b_j|, max|a_i| |b_j|_1), clears most outputs; rows it does not clear
  // get the exact magnitude sums from a GEMM of |qA| and |qB|, and the rows that can saturate are
  // recomputed by the saturating scalar kernel.
  void recompute_saturating_rows(const Segment& segment, UInt128 bound, Matrix& values) {
    const Index rows = a_.rows(), cols = b_.cols();
    prepare_doubles();
    const auto a_part = work_.a_double.middleCols(segment.begin, segment.length());
    const auto b_part = work_.b_double.middleRows(segment.begin, segment.length());
    work_.row_l1 = a_part.cwiseAbs().rowwise().sum();
    work_.row_max = a_part.cwiseAbs().rowwise().maxCoeff();
    work_.col_l1 = b_part.cwiseAbs().colwise().sum();
    work_.col_max = b_part.cwiseAbs().colwise().maxCoeff();
    const double limit = static_cast<double>(accumulator_limit_) * (1 - 0x1.0p-50);
    std::vector<Index> uncleared_rows;
    for (Index i = 0; i < rows; ++i) {
      for (Index j = 0; j < cols; ++j) {
        const double cheap_bound =
            std::min(work_.row_l1(i) * work_.col_max(j), work_.row_max(i) * work_.col_l1(j));
        if (cheap_bound > limit) {
          uncleared_rows.push_back(i);
          break;
        }
      }
    }
    if (uncleared_rows.empty()) return;
    work_.b_magnitude = b_part.cwiseAbs();
    for (const Index i : uncleared_rows) {
      work_.a_magnitude_row = a_part.row(i).cwiseAbs();
      work_.magnitude_row.noalias() = work_.a_magnitude_row * work_.b_magnitude;
      if (work_.magnitude_row.maxCoeff() > static_cast<double>(accumulator_limit_)) {
        evaluate_row_scalar(segment, bound, i, values);
      }
    }
  }

  void prepare_doubles() {
    if (!doubles_ready_) {
      work_.a_double = a_.mantissas.cast<double>();
      work_.b_double = b_.mantissas.cast<double>();
      doubles_ready_ = true;
    }
  }

  // The integer kernel for output row i: k in increasing order for every output.
  void evaluate_row_scalar(const Segment& segment, UInt128 bound, Index i, Matrix& values) {
    if (saturates(bound)) {
      accumulate_row<int64_t, true>(segment, i, work_.accumulators64);
      convert_row(work_.accumulators64, i, values);
    } else if (bound < kExactInInt64) {
      accumulate_row<int64_t, false>(segment, i, work_.accumulators64);
      convert_row(work_.accumulators64, i, values);
    } else {
      accumulate_row<Int128, false>(segment, i, work_.accumulators128);
      convert_row(work_.accumulators128, i, values);
    }
  }

  template <typename Accumulator, bool kSaturate>
  void accumulate_row(const Segment& segment, Index i, std::vector<Accumulator>& accumulators) {
    const Index cols = b_.cols();
    accumulators.assign(cols, 0);
    Accumulator* acc = accumulators.data();
    const int32_t* a_row = a_.mantissas.row(i).data();
    const Int128 limit = accumulator_limit_;
    for (Index k = segment.begin; k < segment.end; ++k) {
      const int64_t a_value = a_row[k];
      if (a_value == 0) continue;
      const int32_t* b_row = b_.mantissas.row(k).data();
      for (Index j = 0; j < cols; ++j) {
        const int64_t product = a_value * b_row[j];
        if constexpr (kSaturate) {
          const Int128 sum = static_cast<Int128>(acc[j]) + product;
          acc[j] = static_cast<Accumulator>(std::clamp(sum, -limit, limit));
        } else {
          acc[j] += product;
        }
      }
    }
  }

  template <typename Accumulator>
  void convert_row(const std::vector<Accumulator>& sums, Index i, Matrix& values) const {
    for (Index j = 0; j < b_.cols(); ++j) {
      values(i, j) = round_to_float(sums[j], row_exponent_[i] + col_exponent_[j], row_scale_[i],
                                    col_scale_[j]);
    }
  }

  void apply_non_finite(Matrix& result) const {
    if (a_.non_finite.empty() && b_.non_finite.empty()) return;
    const Matrix a_values = dequantize(a_), b_values = dequantize(b_);
    std::vector<bool> row_hit(a_.rows(), false), col_hit(b_.cols(), false);
    for (const NonFiniteElement& element : a_.non_finite) row_hit[element.row] = true;
    for (const NonFiniteElement& element : b_.non_finite) col_hit[element.col] = true;
    const auto ieee_result = [&](Index i, Index j) {
      bool nan = false, positive = false, negative = false;
      for (Index k = 0; k < a_.cols(); ++k) {
        const float x = a_values(i, k), y = b_values(k, j);
        if (std::isfinite(x) && std::isfinite(y)) continue;
        const float term = x * y;
        if (std::isnan(term)) {
          nan = true;
        } else if (term > 0) {
          positive = true;
        } else {
          negative = true;
        }
      }
      if (nan || (positive && negative)) return std::numeric_limits<float>::quiet_NaN();
      return positive ? std::numeric_limits<float>::infinity()
                      : -std::numeric_limits<float>::infinity();
    };
    for (Index i = 0; i < result.rows(); ++i) {
      for (Index j = 0; j < result.cols(); ++j) {
        if (row_hit[i] || col_hit[j]) result(i, j) = ieee_result(i, j);
      }
    }
  }

  const BfpMatrix& a_;
  const BfpMatrix& b_;
  const BfpKernels kernels_;
  int64_t accumulator_limit_ = 0;  // 0: exact
  UInt128 max_product_ = 0;        // (2^mA - 1) * (2^mB - 1)
  std::vector<int> row_exponent_, col_exponent_;
  std::vector<double> row_scale_, col_scale_;
  bool doubles_ready_ = false;
  Workspace& work_ = thread_workspace();
};

void gemm_in_format(const ConstMatrixRef& a, const ConstMatrixRef& b, const GemmFormat& format,
                    Rng* rng, Matrix& out) {
  validate(format);
  if (format.left.kind == Kind::fp32) {
    fp32_gemm(a, b, out);
    return;
  }
  if (a.cols() != b.rows()) {
    throw std::invalid_argument(shapes("gemm", a.rows(), a.cols(), b.rows(), b.cols()));
  }
  thread_local BfpMatrix qa, qb;
  if (rng != nullptr) {
    quantize(a, format.left, Operand::left, *rng, qa);
    quantize(b, format.right, Operand::right, *rng, qb);
  } else {
    quantize(a, format.left, Operand::left, qa);
    quantize(b, format.right, Operand::right, qb);
  }
  bfp_gemm(qa, qb, format.accumulator_bits, out);
}

}  // namespace

Matrix gemm(const ConstMatrixRef& a, const ConstMatrixRef& b, const GemmFormat& format) {
  Matrix out;
  gemm_in_format(a, b, format, nullptr, out);
  return out;
}

Matrix gemm(const ConstMatrixRef& a, const ConstMatrixRef& b, const GemmFormat& format, Rng& rng) {
  Matrix out;
  gemm_in_format(a, b, format, &rng, out);
  return out;
}

void gemm(const ConstMatrixRef& a, const ConstMatrixRef& b, const GemmFormat& format, Matrix& out) {
  gemm_in_format(a, b, format, nullptr, out);
}

void gemm(const ConstMatrixRef& a, const ConstMatrixRef& b, const GemmFormat& format, Rng& rng,
          Matrix& out) {
  gemm_in_format(a, b, format, &rng, out);
}

Matrix bfp_gemm(const BfpMatrix& a, const BfpMatrix& b, int accumulator_bits) {
  Matrix out;
  bfp_gemm(a, b, accumulator_bits, out);
  return out;
}

void bfp_gemm(const BfpMatrix& a, const BfpMatrix& b, int accumulator_bits, Matrix& out) {
  BfpGemm(a, b, accumulator_bits, BfpKernels::all).run(out);
}

void bfp_gemm(const BfpMatrix& a, const BfpMatrix& b, int accumulator_bits, BfpKernels kernels,
              Matrix& out) {
  BfpGemm(a, b, accumulator_bits, kernels).run(out);
}

Matrix bfp_gemm(const BfpMatrix& a, const BfpMatrix& b, int accumulator_bits, BfpKernels kernels) {
  Matrix out;
  bfp_gemm(a, b, accumulator_bits, kernels, out);
  return out;
}

Matrix bfp_gemm_scalar(const BfpMatrix& a, const BfpMatrix& b, int accumulator_bits) {
  return bfp_gemm(a, b, accumulator_bits, BfpKernels::scalar);
}

}  // namespace td3sim::numerics
