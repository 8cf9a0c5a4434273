#include "numerics/gemm.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "numerics/bfp_test_util.h"

namespace td3sim::numerics {
namespace {

using testing::random_matrix;

__extension__ typedef __int128 Int128;

constexpr float kInf = std::numeric_limits<float>::infinity();

NumberFormat bfp(int mantissa_bits, BlockShape block = BlockShape::whole, int tile = 16) {
  return NumberFormat{Kind::bfp, mantissa_bits, 8, Rounding::nearest_even, block, tile};
}

// The GEMM of bfp.h written out directly: for every output, k in order, a new segment wherever
// either operand's block changes; int64 products summed in int128 (clamped after each addition
// for a w-bit accumulator); each segment rounded to fp32 once via long double, which holds the
// sum exactly (checked below 2^64); segments summed in fp32. Non-finite outputs come from an IEEE
// double dot product of the dequantized operands.
Matrix reference_gemm(const BfpMatrix& a, const BfpMatrix& b, int accumulator_bits = 0) {
  const Index rows = a.rows(), depth = a.cols(), cols = b.cols();
  const Int128 limit = accumulator_bits == 0 ? 0 : (Int128{1} << (accumulator_bits - 1)) - 1;
  const int a_offset = a.format.mantissa_bits - 1, b_offset = b.format.mantissa_bits - 1;
  Matrix c = Matrix::Zero(rows, cols);
  for (Index i = 0; i < rows; ++i) {
    for (Index j = 0; j < cols; ++j) {
      float sum = 0.0f;
      bool first = true;
      for (Index k = 0; k < depth;) {
        const Index a_block = k / a.block_cols, b_block = k / b.block_rows;
        Int128 accumulator = 0;
        Index end = k;
        for (; end < depth && end / a.block_cols == a_block && end / b.block_rows == b_block;
             ++end) {
          accumulator += static_cast<int64_t>(a.mantissas(i, end)) * b.mantissas(end, j);
          if (limit != 0) accumulator = std::clamp(accumulator, -limit, limit);
        }
        EXPECT_LT(accumulator < 0 ? -accumulator : accumulator, Int128{1} << 64);
        const int scale = a.exponent_at(i, k) - a_offset + b.exponent_at(k, j) - b_offset;
        const auto value =
            static_cast<float>(std::ldexp(static_cast<long double>(accumulator), scale));
        sum = first ? value : sum + value;
        first = false;
        k = end;
      }
      c(i, j) = sum;
    }
  }
  if (!a.non_finite.empty() || !b.non_finite.empty()) {
    const Matrix da = dequantize(a), db = dequantize(b);
    for (Index i = 0; i < rows; ++i) {
      for (Index j = 0; j < cols; ++j) {
        double dot = 0;
        for (Index k = 0; k < depth; ++k) dot += static_cast<double>(da(i, k)) * db(k, j);
        if (!std::isfinite(dot)) c(i, j) = static_cast<float>(dot);
      }
    }
  }
  return c;
}

uint32_t bits_of(float value) {
  uint32_t bits;
  std::memcpy(&bits, &value, sizeof bits);
  return bits;
}

// Bit-for-bit equality; any NaN equals any NaN.
::testing::AssertionResult identical(const Matrix& actual, const Matrix& expected) {
  if (actual.rows() != expected.rows() || actual.cols() != expected.cols()) {
    return ::testing::AssertionFailure() << "shape " << actual.rows() << "x" << actual.cols()
                                         << " vs " << expected.rows() << "x" << expected.cols();
  }
  for (Index i = 0; i < actual.rows(); ++i) {
    for (Index j = 0; j < actual.cols(); ++j) {
      const float x = actual(i, j), y = expected(i, j);
      if (std::isnan(x) && std::isnan(y)) continue;
      if (bits_of(x) != bits_of(y)) {
        std::ostringstream values;
        values << std::hexfloat << x << " vs " << y;
        return ::testing::AssertionFailure() << "at (" << i << "," << j << "): " << values.str();
      }
    }
  }
  return ::testing::AssertionSuccess();
}

struct BlockPair {
  NumberFormat left, right;
};

std::string describe(const BlockPair& pair, Index rows, Index depth, Index cols) {
  return to_string(pair.left) + " x " + to_string(pair.right) + " at " + std::to_string(rows) +
         "x" + std::to_string(depth) + "x" + std::to_string(cols);
}

std::vector<BlockPair> block_pairs(int m_left, int m_right) {
  const auto left = [&](BlockShape shape, int tile = 16) { return bfp(m_left, shape, tile); };
  const auto right = [&](BlockShape shape, int tile = 16) { return bfp(m_right, shape, tile); };
  return {
      {left(BlockShape::whole), right(BlockShape::whole)},
      {left(BlockShape::row), right(BlockShape::column)},
      {left(BlockShape::tile), right(BlockShape::tile)},
      {left(BlockShape::tile, 7), right(BlockShape::tile, 16)},  // refinement of both tilings
      {left(BlockShape::tile, 5), right(BlockShape::whole)},
      {left(BlockShape::column), right(BlockShape::whole)},  // every k its own segment
      {left(BlockShape::whole), right(BlockShape::row)},
  };
}

// Each kernel set of bfp_gemm (this build's fast paths; the portable ones, which machines
// without AVX-512 run; the scalar kernel) gives `expected` bit for bit.
void expect_every_kernel_set(const BfpMatrix& qa, const BfpMatrix& qb, int accumulator_bits,
                             const Matrix& expected) {
  for (const BfpKernels kernels : {BfpKernels::all, BfpKernels::portable, BfpKernels::scalar}) {
    EXPECT_TRUE(identical(bfp_gemm(qa, qb, accumulator_bits, kernels), expected))
        << "kernels " << static_cast<int>(kernels) << " (0 all, 1 portable, 2 scalar)";
  }
}

void expect_kernels_match_reference(const Matrix& a, const Matrix& b, const BlockPair& pair,
                                    int accumulator_bits = 0) {
  SCOPED_TRACE(describe(pair, a.rows(), a.cols(), b.cols()) + " acc " +
               std::to_string(accumulator_bits));
  const BfpMatrix qa = quantize(a, pair.left, Operand::left);
  const BfpMatrix qb = quantize(b, pair.right, Operand::right);
  const Matrix expected = reference_gemm(qa, qb, accumulator_bits);
  expect_every_kernel_set(qa, qb, accumulator_bits, expected);
}

TEST(BfpGemm, BitIdenticalToTheScalarReference) {
  Rng rng(21);
  const Index shapes[][3] = {{1, 1, 1}, {17, 33, 17}, {33, 17, 33}, {255, 257, 3}, {4, 255, 257}};
  const int mantissas[][2] = {{2, 2}, {5, 9}, {12, 12}, {16, 16}, {24, 24}};
  for (const auto& shape : shapes) {
    const Matrix a = random_matrix(shape[0], shape[1], rng, 12.0, 2);
    const Matrix b = random_matrix(shape[1], shape[2], rng, 12.0, -3);
    for (const auto& m : mantissas) {
      for (const BlockPair& pair : block_pairs(m[0], m[1])) {
        expect_kernels_match_reference(a, b, pair);
      }
    }
  }
}

TEST(BfpGemm, BitIdenticalForRandomShapes) {
  Rng rng(22);
  for (int trial = 0; trial < 30; ++trial) {
    const Index rows = 1 + rng.next_u64() % 40, depth = 1 + rng.next_u64() % 80,
                cols = 1 + rng.next_u64() % 40;
    const int m = 2 + static_cast<int>(rng.next_u64() % 23);
    const Matrix a = random_matrix(rows, depth, rng, 16.0);
    const Matrix b = random_matrix(depth, cols, rng, 16.0);
    const auto pairs = block_pairs(m, m);
    expect_kernels_match_reference(a, b, pairs[rng.next_u64() % pairs.size()]);
  }
}

// The training loop's size against the reference: BFP12 (int16 kernel, or a double GEMM) and
// BFP24 (K = 256 needs 56 bits: IFMA's int64 lanes, or runs of k in double summed in int64).
TEST(BfpGemm, BitIdenticalAtTrainingSizes) {
  Rng rng(23);
  const Matrix a = random_matrix(256, 256, rng, 8.0);
  const Matrix b = random_matrix(256, 256, rng, 8.0);
  for (const int m : {12, 24}) {
    const BfpMatrix qa = quantize(a, bfp(m), Operand::left);
    const BfpMatrix qb = quantize(b, bfp(m), Operand::right);
    SCOPED_TRACE("m = " + std::to_string(m));
    expect_every_kernel_set(qa, qb, 0, reference_gemm(qa, qb));
  }
}

// Every mantissa at +-(2^m - 1), so that sums reach the bound of the kernel under test, for K
// around `chunk` and 2 * chunk (and a few short K); M and N off the 8 x 32 register tile and the
// 16-column panels. Both kernels must agree with the reference bit for bit.
void expect_exact_at_mantissa_limits(int m_left, int m_right, Index chunk, Rng& rng) {
  const int64_t max_a = (int64_t{1} << m_left) - 1, max_b = (int64_t{1} << m_right) - 1;
  std::vector<Index> depths = {1, 2, 15, 16, 17};
  for (const Index base : {chunk, 2 * chunk}) {
    for (const Index d : {base - 1, base, base + 1}) {
      if (d >= 1 && d <= 1100) depths.push_back(d);
    }
  }
  for (const Index depth : depths) {
    for (const bool random_signs : {false, true}) {
      const Index rows = 13, cols = 37;
      // 2 - 2^(1-m) has exponent 0 and mantissa 2^m - 1.
      const float top_a = 2.0f - std::ldexp(1.0f, 1 - m_left);
      const float top_b = 2.0f - std::ldexp(1.0f, 1 - m_right);
      Matrix a = Matrix::Constant(rows, depth, top_a), b = Matrix::Constant(depth, cols, -top_b);
      if (random_signs) {
        for (Index i = 0; i < a.size(); ++i) {
          if (rng.next_u64() & 1) a.data()[i] = -a.data()[i];
        }
        for (Index i = 0; i < b.size(); ++i) {
          if (rng.next_u64() & 1) b.data()[i] = -b.data()[i];
        }
        a(rows - 1, depth - 1) = 0.0f;
      }
      SCOPED_TRACE("m " + std::to_string(m_left) + " x " + std::to_string(m_right) + ", K " +
                   std::to_string(depth) + (random_signs ? ", random signs" : ""));
      const BfpMatrix qa = quantize(a, bfp(m_left), Operand::left);
      const BfpMatrix qb = quantize(b, bfp(m_right), Operand::right);
      ASSERT_EQ(std::abs(qa.mantissas(0, 0)), max_a);
      ASSERT_EQ(std::abs(qb.mantissas(0, 0)), max_b);
      expect_every_kernel_set(qa, qb, 0, reference_gemm(qa, qb));
    }
  }
}

// The int16 kernel (mantissas below 2^15, flushing int32 sums every `chunk` k) at its limits.
// The mantissa pairs include ones just inside the kernel (m = 13 x 14: chunk 16; m = 15 x 2:
// |q| = 32767) and just outside it (14 x 14, 15 x 15, 16 x 16: the double GEMM).
TEST(BfpGemm, Int16KernelAtItsChunkBoundariesAndMantissaLimits) {
  Rng rng(32);
  const int mantissas[][2] = {{12, 12}, {13, 14}, {14, 14}, {15, 2}, {2, 15}, {15, 15}, {16, 16}};
  for (const auto& m : mantissas) {
    const int64_t max_product = ((int64_t{1} << m[0]) - 1) * ((int64_t{1} << m[1]) - 1);
    expect_exact_at_mantissa_limits(m[0], m[1], ((int64_t{1} << 31) - 1) / max_product, rng);
  }
}

// Wide mantissas, where a segment's sum can pass 2^53, at their largest sums: in the IFMA
// kernel, where the mantissa offsets and their corrections are then largest too, and in the
// portable runs of k, each exact in a double, summed in int64 (20 x 24: runs of 512 once K passes
// it; 23 x 24: 64; 24 x 24, BFP24: 32). (These sums' dropped bits sit far from an fp32 tie, so they
// hold the kernel's exactness at its limits, not the run length: Bfp24RunsStopAt32Products... does
// that.)
TEST(BfpGemm, WideMantissasAtTheirExactRunBoundariesAndLimits) {
  Rng rng(35);
  const int mantissas[][2] = {{20, 24}, {23, 24}, {24, 24}};
  for (const auto& m : mantissas) {
    const double max_product =
        std::ldexp(1.0, m[0] + m[1]) - std::ldexp(1.0, m[0]) - std::ldexp(1.0, m[1]) + 1;
    expect_exact_at_mantissa_limits(m[0], m[1],
                                    static_cast<Index>(std::ldexp(1.0, 53) / max_product), rng);
  }
}

// The int16 kernel rounds a one-chunk sum in fp32 when both scalings stay in fp32's normal range
// and in double otherwise, the IFMA kernel (m = 16, 24) in fp32 or as the scalar kernel does:
// operand exponents around both edges of that range (results near the subnormal range and near
// overflow), with row and column blocks (scales per output), tiles, M, N, K off the kernels'
// blocking.
TEST(BfpGemm, ResultScalingAtTheEdgesOfTheFp32Range) {
  Rng rng(33);
  const int cases[][2] = {{-52, -56}, {-52, -54}, {-52, -53}, {-52, -52}, {-52, -50},
                          {60, 55},   {60, 57},   {60, 58},   {60, 59},   {60, 61}};
  for (const auto& top : cases) {
    const Matrix a = random_matrix(13, 100, rng, 6.0, top[0]);
    const Matrix b = random_matrix(100, 37, rng, 6.0, top[1]);
    for (const int m : {8, 12, 16, 24}) {
      for (const BlockPair& pair : block_pairs(m, m)) expect_kernels_match_reference(a, b, pair);
    }
  }
}

// Training shapes other than 256^3: the forward of a narrow first layer (one chunk, fp32
// rounding), a 300-wide layer, the gradient with its reduction over the batch.
TEST(BfpGemm, BitIdenticalAtOtherTrainingShapes) {
  Rng rng(34);
  const Index shapes[][3] = {{256, 14, 300}, {256, 300, 256}, {14, 256, 300}, {300, 256, 11}};
  for (const auto& shape : shapes) {
    const Matrix a = random_matrix(shape[0], shape[1], rng, 8.0);
    const Matrix b = random_matrix(shape[1], shape[2], rng, 8.0);
    const BfpMatrix qa = quantize(a, bfp(12), Operand::left);
    const BfpMatrix qb = quantize(b, bfp(12), Operand::right);
    EXPECT_TRUE(identical(bfp_gemm(qa, qb), reference_gemm(qa, qb)))
        << shape[0] << "x" << shape[1] << "x" << shape[2];
  }
}

// A BFP24 sum whose lowest bit decides the fp32 rounding: 256 products of 2^23 * 2^23, one of
// 2^23 * 2^7 and one of 1 * 1 make S = 2^54 + 2^30 + 1, so C = fp32(256 + 2^-16 + 2^-46). The
// 2^-16 is half an ulp of fp32 at 256, and only the last term lifts it above the tie: the exact
// result is 256 + 2^-15. A double accumulator (ulp 4 at 2^54) loses that 1, and rounding to
// even then gives 256.
TEST(BfpGemm, Bfp24SumsKeepTheLowBitThatBreaksAnFp32Tie) {
  Matrix a = Matrix::Constant(1, 258, 1.0f), b = Matrix::Constant(258, 1, 1.0f);
  b(256, 0) = std::ldexp(1.0f, -16);
  a(0, 257) = b(257, 0) = std::ldexp(1.0f, -23);
  const float exact = 256.0f + std::ldexp(1.0f, -15);
  EXPECT_EQ(gemm(a, b, same_format(bfp(24)))(0, 0), exact);
  expect_kernels_match_reference(a, b, {bfp(24), bfp(24)});
}

// 33 equal BFP24 products p = a * b: every partial sum of up to 32 of them is exact in a double,
// and only the last addition, to the odd S = 33 p above 2^53, must round (to S - 1 or S + 1,
// whichever is even in the double's last place). The pairs are chosen so that this decides S's
// fp32 rounding: for a1 b1, S ends 2^29 - 1 below a multiple of 2^30 and S + 1 is a tie that
// rounds up; for a2 b2, S ends 2^29 + 1 above one and S - 1 is a tie that rounds down. So the
// result is right only if the 33 products are not summed in one double GEMM: runs of 32 must be.
TEST(BfpGemm, Bfp24RunsStopAt32ProductsWhereTheThirtyThirdWouldRound) {
  const int64_t a1 = 16744449, b1 = 16776223, a2 = 16694191, b2 = 16764271;
  Matrix a(2, 33), b(33, 2);
  a.row(0).setConstant(std::ldexp(static_cast<float>(a1), -23));
  a.row(1).setConstant(std::ldexp(static_cast<float>(a2), -23));
  b.col(0).setConstant(std::ldexp(static_cast<float>(b1), -23));
  b.col(1).setConstant(std::ldexp(static_cast<float>(b2), -23));
  const Matrix c = gemm(a, b, same_format(bfp(24)));
  // x87 long double holds the 54-bit sums exactly; the cast to float rounds once.
  const auto exact = [](int64_t x, int64_t y) {
    return static_cast<float>(std::ldexp(static_cast<long double>(33 * x * y), -46));
  };
  EXPECT_EQ(c(0, 0), exact(a1, b1));
  EXPECT_EQ(c(1, 1), exact(a2, b2));
  expect_kernels_match_reference(a, b, {bfp(24), bfp(24)});
}

// Positive BFP24 operands with few significant bits: sums beyond 2^53 whose dropped bits are
// often exactly half an ulp, in the normal and in the subnormal range of the result.
TEST(BfpGemm, SumsBeyondTwoToThe53RoundToNearestEven) {
  Rng rng(31);
  struct Case {
    int significant_bits, exponent;
  };
  for (const Case c : {Case{9, 0}, Case{3, -74}}) {
    const auto operand = [&](Index rows, Index cols) {
      Matrix x(rows, cols);
      for (Index i = 0; i < x.size(); ++i) {
        const int top = 1 << (c.significant_bits - 1);
        const auto leading = static_cast<float>(top + top / 2 + rng.next_u64() % (top / 2));
        x.data()[i] = std::ldexp(leading, c.exponent - c.significant_bits + 1);
      }
      return x;
    };
    const Matrix a = operand(8, 128), b = operand(128, 8);
    expect_kernels_match_reference(a, b, {bfp(24), bfp(24)});
    if (c.exponent < 0) {
      const Matrix result = gemm(a, b, same_format(bfp(24)));
      EXPECT_EQ(std::fpclassify(result(0, 0)), FP_SUBNORMAL);
    }
  }
}

// S = 2^54 + 2^45 + 2^44 - 1 scaled by 2^-194 lands in the subnormal range, where 9 + 1 bits are
// kept: the correct result is (2^9 + 1) * 2^-149, while rounding S to 24 bits first would make a
// tie and round up to (2^9 + 2) * 2^-149.
TEST(BfpGemm, SubnormalResultsOfWideSumsAreRoundedOnce) {
  const int e = -74;
  Matrix a(1, 129), b(129, 1);
  a.leftCols(128).setConstant(std::ldexp(static_cast<float>((1 << 24) - (1 << 14)), e - 23));
  a(0, 128) = std::ldexp(static_cast<float>((1 << 23) - 1), e - 23);
  b.topRows(128).setConstant(std::ldexp(1.0f, e));
  b(128, 0) = std::ldexp(1.0f + std::ldexp(1.0f, -23), e);
  const BfpMatrix qa = quantize(a, bfp(24), Operand::left);
  const BfpMatrix qb = quantize(b, bfp(24), Operand::right);
  const float expected = std::ldexp(static_cast<float>((1 << 9) + 1), -149);
  for (const BfpKernels kernels : {BfpKernels::all, BfpKernels::portable, BfpKernels::scalar}) {
    EXPECT_EQ(bfp_gemm(qa, qb, 0, kernels)(0, 0), expected) << static_cast<int>(kernels);
  }
  EXPECT_EQ(reference_gemm(qa, qb)(0, 0), expected);
}

TEST(BfpGemm, NarrowAccumulatorSaturatesAfterEachAdditionInKOrder) {
  Rng rng(24);
  const Matrix a = random_matrix(9, 300, rng, 2.0);
  const Matrix b = random_matrix(300, 11, rng, 2.0);
  for (const int m : {8, 12}) {
    for (const int bits : {2, 8, 16, 20, 24, 28, 32, 64}) {
      for (const BlockShape shape : {BlockShape::whole, BlockShape::tile}) {
        expect_kernels_match_reference(a, b, {bfp(m, shape, 64), bfp(m, shape, 64)}, bits);
      }
    }
  }
  const BfpMatrix qa = quantize(a, bfp(12), Operand::left);
  const BfpMatrix qb = quantize(b, bfp(12), Operand::right);
  EXPECT_FALSE(identical(bfp_gemm(qa, qb, 28), bfp_gemm(qa, qb)));  // it did saturate
  EXPECT_TRUE(identical(bfp_gemm(qa, qb, 40), bfp_gemm(qa, qb)));   // 300 * 2^24 < 2^39
}

TEST(BfpGemm, SaturationFollowsTheAdditionOrder) {
  Matrix a(1, 3), b(3, 1);
  a << 64, 64, -64;  // m = 8: mantissas 128, E = 6
  b << 1, 1, 1;      // mantissas 128, E = 0
  const BfpMatrix qa = quantize(a, bfp(8), Operand::left);
  const BfpMatrix qb = quantize(b, bfp(8), Operand::right);
  // Products 2^14; a 16-bit accumulator goes 16384, 32767 (saturated), 16383.
  EXPECT_EQ(bfp_gemm(qa, qb, 16)(0, 0), 16383.0f / 256);
  EXPECT_EQ(bfp_gemm_scalar(qa, qb, 16)(0, 0), 16383.0f / 256);
  EXPECT_EQ(bfp_gemm(qa, qb)(0, 0), 64.0f);
}

// Per-tile rounding, then fp32 sums: v = (1 + 2^-12)^2 rounds to 1 + 2^-11 in each one-element
// segment and the fp32 sum of three is exact, while the whole-block exact sum rounds up.
TEST(BfpGemm, TileSegmentsRoundSeparatelyAndSumInFp32) {
  const float v = 1.0f + std::ldexp(1.0f, -12);
  const Matrix a = Matrix::Constant(1, 3, v), b = Matrix::Constant(3, 1, v);
  const float tiled = 3.0f + 3 * std::ldexp(1.0f, -11);
  EXPECT_EQ(gemm(a, b, same_format(bfp(24, BlockShape::tile, 1)))(0, 0), tiled);
  EXPECT_EQ(gemm(a, b, same_format(bfp(24)))(0, 0), tiled + std::ldexp(1.0f, -22));
}

TEST(BfpGemm, SubnormalResultsRoundCorrectly) {
  Rng rng(25);
  const Matrix a = random_matrix(20, 70, rng, 6.0, -70);
  const Matrix b = random_matrix(70, 20, rng, 6.0, -72);
  for (const int m : {8, 24}) {
    for (const BlockShape shape : {BlockShape::whole, BlockShape::tile}) {
      expect_kernels_match_reference(a, b, {bfp(m, shape, 8), bfp(m, shape, 8)});
    }
  }
  const Matrix c = gemm(a, b, same_format(bfp(24)));
  const auto subnormal = [](float x) { return std::fpclassify(x) == FP_SUBNORMAL; };
  EXPECT_GT(std::count_if(c.data(), c.data() + c.size(), subnormal), 100);
}

TEST(BfpGemm, OverflowingResultsBecomeInfinite) {
  Rng rng(26);
  const Matrix a = random_matrix(8, 40, rng, 3.0, 64);
  const Matrix b = random_matrix(40, 8, rng, 3.0, 63);
  for (const int m : {8, 24}) expect_kernels_match_reference(a, b, {bfp(m), bfp(m)});
  const Matrix c = gemm(a, b, same_format(bfp(8)));
  EXPECT_TRUE((c.array().abs() == kInf).any());
}

TEST(BfpGemm, NonFiniteOperandsFollowIeeeRules) {
  Rng rng(27);
  Matrix a = random_matrix(5, 6, rng, 2.0), b = random_matrix(6, 7, rng, 2.0);
  a.row(3).setConstant(1.0f);
  a(1, 2) = std::numeric_limits<float>::quiet_NaN();
  a(3, 0) = kInf;
  a(0, 4) = 0.5f;
  b.row(0).setConstant(2.0f);
  b(0, 2) = 0.0f;   // inf * 0
  b(4, 5) = -kInf;  // with a(3, 4) = 1: +inf and -inf in one dot product
  for (const BlockPair& pair : block_pairs(12, 12)) expect_kernels_match_reference(a, b, pair);
  const Matrix c = gemm(a, b, same_format(bfp(12)));
  EXPECT_TRUE(c.row(1).array().isNaN().all());
  EXPECT_EQ(c(3, 0), kInf);
  EXPECT_TRUE(std::isnan(c(3, 2)));
  EXPECT_TRUE(std::isnan(c(3, 5)));
  EXPECT_EQ(c(0, 5), -kInf);
  EXPECT_TRUE(std::isfinite(c(0, 0)));
}

TEST(BfpGemm, EmptyOperands) {
  const BfpMatrix a = quantize(Matrix(3, 0), bfp(8), Operand::left);
  const BfpMatrix b = quantize(Matrix(0, 4), bfp(8), Operand::right);
  EXPECT_TRUE(identical(bfp_gemm(a, b), Matrix::Zero(3, 4)));
  const BfpMatrix none = quantize(Matrix(0, 3), bfp(8), Operand::left);
  EXPECT_EQ(bfp_gemm(none, quantize(Matrix::Ones(3, 2), bfp(8), Operand::right)).rows(), 0);
}

TEST(BfpGemm, RejectsBadOperandsAndAccumulators) {
  const BfpMatrix a = quantize(Matrix::Ones(2, 3), bfp(8), Operand::left);
  const BfpMatrix b = quantize(Matrix::Ones(2, 3), bfp(8), Operand::right);
  EXPECT_THROW(bfp_gemm(a, b), std::invalid_argument);
  const BfpMatrix c = quantize(Matrix::Ones(3, 2), bfp(8), Operand::right);
  EXPECT_THROW(bfp_gemm(a, c, 1), std::invalid_argument);
  EXPECT_THROW(bfp_gemm(a, c, 65), std::invalid_argument);
  GemmFormat mixed;
  mixed.right = bfp(8);
  EXPECT_THROW(gemm(Matrix::Ones(2, 3), Matrix::Ones(3, 2), mixed), std::invalid_argument);
  EXPECT_THROW(fp32_gemm(Matrix::Ones(2, 3), Matrix::Ones(2, 3)), std::invalid_argument);
}

TEST(Gemm, DispatchesOnTheFormat) {
  Rng rng(28);
  const Matrix a = random_matrix(6, 20, rng), b = random_matrix(20, 5, rng);
  Matrix eigen(6, 5);
  eigen.noalias() = a * b;
  EXPECT_TRUE(identical(gemm(a, b, GemmFormat{}), eigen));
  EXPECT_TRUE(identical(fp32_gemm(a, b), eigen));

  const GemmFormat tiles{bfp(10, BlockShape::tile, 8), bfp(6, BlockShape::column), 24};
  EXPECT_TRUE(identical(gemm(a, b, tiles), bfp_gemm(quantize(a, tiles.left, Operand::left),
                                                    quantize(b, tiles.right, Operand::right), 24)));

  NumberFormat stochastic = bfp(7);
  stochastic.rounding = Rounding::stochastic;
  EXPECT_THROW(gemm(a, b, same_format(stochastic)), std::invalid_argument);
  Rng first(29), second(29);
  const BfpMatrix qa = quantize(a, stochastic, Operand::left, second);  // A draws first
  const BfpMatrix qb = quantize(b, stochastic, Operand::right, second);
  EXPECT_TRUE(identical(gemm(a, b, same_format(stochastic), first), bfp_gemm(qa, qb)));
}

// fp32_gemm with transpose flags against Eigen's product of the same expressions, bit for bit,
// for all four transpose cases.
void expect_fp32_gemm_is_eigens(const Matrix& a, const Matrix& b) {
  const Index m = a.rows(), k = a.cols(), n = b.cols();
  const Fp32Columns columns = eigen_fp32_columns(m, k, n);
  SCOPED_TRACE(std::to_string(m) + "x" + std::to_string(k) + "x" + std::to_string(n) +
               ", kernel columns: chains " + std::to_string(columns.chain) + ", split to " +
               std::to_string(columns.split));
  const Matrix at = a.transpose(), bt = b.transpose();
  Matrix eigen(m, n), ours;
  eigen.noalias() = a * b;
  fp32_gemm(a, false, b, false, ours);
  EXPECT_TRUE(identical(ours, eigen));
  eigen.noalias() = at.transpose() * b;
  fp32_gemm(at, true, b, false, ours);
  EXPECT_TRUE(identical(ours, eigen)) << "A transposed";
  eigen.noalias() = a * bt.transpose();
  fp32_gemm(a, false, bt, true, ours);
  EXPECT_TRUE(identical(ours, eigen)) << "B transposed";
  eigen.noalias() = at.transpose() * bt.transpose();
  fp32_gemm(at, true, bt, true, ours);
  EXPECT_TRUE(identical(ours, eigen)) << "both transposed";
}

// The golden agent's three GEMMs of every layer, for the robots' input and output sizes, hidden
// 256 and the TS/HS 300-wide layers, batch 256 (forward: B x in x out; backward: B x out x in;
// gradient: in x B x out); a batch of one (the policy's decision); and random shapes, small ones
// included (Eigen's coefficient-wise and matrix-vector paths).
TEST(Fp32Gemm, BitIdenticalToEigensProductAtTrainingShapes) {
  Rng rng(36);
  std::vector<std::array<Index, 3>> shapes;
  for (const Index in : {4, 11, 14, 17, 23, 27, 35, 111, 119, 256, 300}) {
    for (const Index out : {1, 3, 6, 8, 256, 300}) {
      shapes.push_back({256, in, out});
      shapes.push_back({256, out, in});
      shapes.push_back({in, 256, out});
    }
    shapes.push_back({1, in, 256});
  }
  for (const auto& [m, k, n] : shapes) {
    expect_fp32_gemm_is_eigens(random_matrix(m, k, rng), random_matrix(k, n, rng));
  }
}

TEST(Fp32Gemm, BitIdenticalToEigensProductAtRandomShapes) {
  Rng rng(37);
  for (int trial = 0; trial < 60; ++trial) {
    const Index m = 1 + rng.next_u64() % 130, k = 1 + rng.next_u64() % 330,
                n = 1 + rng.next_u64() % 330;
    expect_fp32_gemm_is_eigens(random_matrix(m, k, rng), random_matrix(k, n, rng));
  }
}

// Sizes past Eigen's cache blocks: a depth it splits, and C's columns in several blocks of mc,
// where only a prefix of whole chain blocks is the kernels' (or none of it).
TEST(Fp32Gemm, BitIdenticalToEigensProductPastEigensBlocks) {
  Rng rng(39);
  const Index shapes[][3] = {{64, 1200, 64}, {40, 300, 2000}, {300, 700, 900}, {9, 2500, 77}};
  for (const auto& shape : shapes) {
    expect_fp32_gemm_is_eigens(random_matrix(shape[0], shape[1], rng),
                               random_matrix(shape[1], shape[2], rng));
  }
}

// Products that round to -0 (tiny negative terms): Eigen adds every chain to the zeroed result,
// which makes them +0, and so must the kernel.
TEST(Fp32Gemm, NegativeZeroSumsBecomePositiveZeroAsInEigen) {
  Matrix a = Matrix::Constant(16, 8, -1e-30f), b = Matrix::Constant(8, 96, 1e-30f);
  expect_fp32_gemm_is_eigens(a, b);
  Matrix c;
  fp32_gemm(a, false, b, false, c);
  EXPECT_FALSE(std::signbit(c(0, 0)));
  EXPECT_THROW(fp32_gemm(a, false, a, false, c), std::invalid_argument);
}

#if defined(__AVX512F__) && defined(__FMA__)
// On this build the kernels take part: they compute all columns of the training products
// 256 x 256 x 256 and 256 x 256 x 300, some of them split.
TEST(Fp32Gemm, TheKernelsComputeTheTrainingProducts) {
  for (const Index n : {256, 300}) {
    const Fp32Columns columns = eigen_fp32_columns(256, 256, n);
    EXPECT_GE(columns.chain, n - 31) << n;
    EXPECT_EQ(columns.split, n) << n;
  }
}
#endif

// The blocked transpose the agent uses for BFP operands (xᵀ, Wᵀ) against Eigen's, at sizes on
// and off its 8 x 8 blocks, and into a reused output of another shape.
TEST(Transpose, EqualsEigensTranspose) {
  Rng rng(38);
  Matrix out(3, 5);
  const Index shapes[][2] = {{1, 1}, {7, 9}, {8, 8}, {9, 7}, {17, 300}, {256, 256}, {300, 11}};
  for (const auto& shape : shapes) {
    const Matrix x = random_matrix(shape[0], shape[1], rng);
    transpose(x, out);
    const Matrix expected = x.transpose();
    EXPECT_TRUE(identical(out, expected)) << shape[0] << "x" << shape[1];
  }
}

// A sanity bound on the numbers: with entries in the top four binades of their block, each BFP24
// input errs by at most 2^-20 relative, each product by about 2^-19, and the sum is rounded once:
// |C - A*B| <= (2^-19 + 2^-24) * sum_k |a_ik b_kj| (plus terms of order 2^-40).
TEST(Gemm, Bfp24IsCloseToTheExactProduct) {
  Rng rng(30);
  const Matrix a = random_matrix(32, 64, rng, 4.0), b = random_matrix(64, 32, rng, 4.0);
  const Eigen::MatrixXd exact = a.cast<double>() * b.cast<double>();
  const Eigen::MatrixXd scale = a.cast<double>().cwiseAbs() * b.cast<double>().cwiseAbs();
  const Eigen::MatrixXd c = gemm(a, b, same_format(bfp(24))).cast<double>();
  const double bound = std::ldexp(1.0, -19) + std::ldexp(1.0, -24) + std::ldexp(1.0, -38);
  EXPECT_LE(((c - exact).cwiseAbs().array() / scale.array()).maxCoeff(), bound);
}

}  // namespace
}  // namespace td3sim::numerics
