#pragma once
// GEMM kernels per number format: C = A * B with A (M x K) the left and B (K x N) the right
// operand. fp32 is Eigen's float product (its summation order is Eigen's: deterministic for a
// given build and machine, not a fixed k order), or the same bits faster (fp32_gemm with
// transpose flags, which the golden agent uses). BFP follows the semantics in numerics/bfp.h
// exactly: integer mantissa products accumulated exactly or in a saturating w-bit accumulator per k
// segment, each segment scaled by its two shared exponents and rounded once to fp32, segments
// summed in fp32. No timing or hardware activity is modelled here.
//
// Fast paths, all bit-identical to the scalar integer kernel (bfp_gemm_scalar), per segment of
// length L:
//  - int16 (built with AVX-512 F/BW/DQ, -march=native here; VNNI's vpdpwssd where present, else
//    vpmaddwd + vpaddd): where the double path's bound below holds, both mA, mB <= 15 (mantissas
//    fit int16) and the chunk c = floor((2^31 - 1) / ((2^mA - 1)(2^mB - 1))) is at least 16
//    (BFP12: c = 128; BFP13 x BFP14: 16). Mantissa pairs along k are multiplied and summed in
//    int32 lanes, which cannot overflow within c consecutive k; every c the sums are added into
//    doubles, exact below 2^53. Each output is then scaled and rounded as in the double path, or,
//    for a sum of one chunk whose scalings stay in fp32's normal range, converted to fp32 (one
//    rounding of the integer) and scaled exactly by the two fp32 powers of two.
//  - int64 by IFMA (AVX-512 IFMA's vpmadd52luq, where the build has it): where the int16 kernel
//    does not apply, the accumulator cannot saturate and the sum fits int64 (BFP16 to BFP24).
//    Mantissas offset to be positive are multiplied exactly in 52 bits and summed in int64 lanes;
//    the offsets' contribution, known from the row and column sums, is subtracted. Each output is
//    then rounded once: int64 to fp32 and two exact power-of-two scalings where they stay in
//    fp32's normal range, else as the scalar kernel rounds.
//  - double: Eigen multiplies the mantissas as doubles. Exact when L (2^mA - 1)(2^mB - 1) <= 2^53,
//    since every partial sum, in any order and with or without FMA, is then an integer below
//    2^53 (BFP12: L up to about 5e8; BFP24: L <= 32). Scaling by 2^sA and 2^sB in double is exact
//    (the product stays within [2^-298, 2^254], far inside double's range), and one conversion to
//    float rounds correctly, subnormal results and overflow to inf included.
//  - runs of k: when that bound fails but the sum fits int64 (BFP24 at K = 256), the segment is cut
//    into runs of floor(2^53 / ((2^mA - 1)(2^mB - 1))) k (BFP24: 32) that meet it; one exact double
//    GEMM per run, the runs' sums added in int64, then rounded once (int64 to float rounds
//    correctly, and the power-of-two scale is exact unless the result is subnormal, where an exact
//    integer rounding takes over).
//  - narrow accumulator: it can only saturate where sum_k |qA_ik qB_kj| exceeds its limit; a
//    norm bound, then an exact GEMM of magnitudes, pick the rows that the saturating scalar kernel
//    recomputes.
// Everything else runs the scalar kernel (int64, or int128 where int64 could overflow). The default
// floating-point environment is assumed (round to nearest, no flush-to-zero: no -ffast-math).

#include "numerics/bfp.h"
#include "numerics/format.h"
#include "numerics/matrix.h"
#include "numerics/random.h"

namespace td3sim::numerics {

// C = A * B in the given format: fp32_gemm for kind fp32, otherwise both operands quantized
// (A as Operand::left, B as Operand::right) and bfp_gemm. The Rng overloads serve stochastic
// rounding, drawing for A first, then for B; the others throw std::invalid_argument for it.
Matrix gemm(const ConstMatrixRef& a, const ConstMatrixRef& b, const GemmFormat& format);
Matrix gemm(const ConstMatrixRef& a, const ConstMatrixRef& b, const GemmFormat& format, Rng& rng);

// Eigen's single-precision product.
Matrix fp32_gemm(const ConstMatrixRef& a, const ConstMatrixRef& b);

// op(A)·op(B) with op a transpose where asked (as BLAS's sgemm), bit for bit Eigen's product of
// the same expressions (a.transpose() * b, ...), faster. The columns of C whose sums Eigen forms
// in one of two known orders (see Fp32Columns) are computed in that order by AVX-512 kernels that
// need no packing of A, and Eigen computes the rest. Without AVX-512, and for shapes Eigen takes
// other paths for, Eigen computes all of it.
void fp32_gemm(const Matrix& a, bool transpose_a, const Matrix& b, bool transpose_b, Matrix& out);

// How Eigen sums the columns of C (M x N) = A (M x K) · B (K x N) on this machine, from its own
// blocking sizes: [0, chain) as one FMA chain over k in order; [chain, split) by even and odd k
// apart over the first 8·floor(K/8) k, then the two added and the rest chained on (C's last
// M mod 4 rows: one chain); the rest otherwise. All zero where fp32_gemm leaves it all to Eigen.
struct Fp32Columns {
  Index chain = 0, split = 0;
};
Fp32Columns eigen_fp32_columns(Index m, Index k, Index n);

// BFP product of quantized operands; accumulator_bits: 0 (exact) or in [2, 64].
Matrix bfp_gemm(const BfpMatrix& a, const BfpMatrix& b, int accumulator_bits = 0);

// Which of the kernels above a BFP product may use. Every choice gives the same bits; tests and
// benchmarks pick one to check or time it.
enum class BfpKernels {
  all,       // every fast path of this build (int16 and IFMA need AVX-512)
  portable,  // the ones any CPU runs: the double GEMM, runs of k and the scalar kernel
  scalar,    // the scalar integer kernel alone
};
Matrix bfp_gemm(const BfpMatrix& a, const BfpMatrix& b, int accumulator_bits, BfpKernels kernels);
void bfp_gemm(const BfpMatrix& a, const BfpMatrix& b, int accumulator_bits, BfpKernels kernels,
              Matrix& out);

// The same result by the scalar integer kernel alone (for tests and benchmarks).
Matrix bfp_gemm_scalar(const BfpMatrix& a, const BfpMatrix& b, int accumulator_bits = 0);

// The same, writing into `out` (which must not alias an operand) and reusing its storage: with
// these, a steady loop of same-shaped GEMMs allocates nothing (a fresh 256 x 256 result costs
// more in page faults than the product itself).
void gemm(const ConstMatrixRef& a, const ConstMatrixRef& b, const GemmFormat& format, Matrix& out);
void gemm(const ConstMatrixRef& a, const ConstMatrixRef& b, const GemmFormat& format, Rng& rng,
          Matrix& out);
void fp32_gemm(const ConstMatrixRef& a, const ConstMatrixRef& b, Matrix& out);
void bfp_gemm(const BfpMatrix& a, const BfpMatrix& b, int accumulator_bits, Matrix& out);

}  // namespace td3sim::numerics
