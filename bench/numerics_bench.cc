// GEMM and quantization times of the numerics layer at the training loop's shapes (Google
// Benchmark): the fp32 product and Eigen's (same bits); the whole BFP12 and BFP24 GEMMs (both
// operands quantized, nearest even, whole-matrix blocks, exact accumulator: TD3lite's and BFP24's
// configuration); the BFP12 and BFP24 products of already quantized operands, BFP24's also by
// the portable kernels; and the quantization of one operand alone. Arguments: M, K, N.
//   numerics_bench --benchmark_filter=/256/256/256
#include <benchmark/benchmark.h>

#include <array>

#include "numerics/bfp.h"
#include "numerics/gemm.h"

namespace {

using td3sim::numerics::BfpMatrix;
using td3sim::numerics::Index;
using td3sim::numerics::Matrix;
using td3sim::numerics::NumberFormat;
using td3sim::numerics::Operand;

NumberFormat bfp(int mantissa_bits) {
  NumberFormat format;
  format.kind = td3sim::numerics::Kind::bfp;
  format.mantissa_bits = mantissa_bits;
  return format;
}
NumberFormat bfp12() {
  return bfp(12);
}

// Activation-like values: uniform in [-0.7, 0.7), with a few exact zeros. (Not [-1, 1): its
// maximum would nearly always round up to 2^0 and bump the exponent, which real data does with
// probability about 2^-m.)
Matrix operand(Index rows, Index cols, unsigned seed) {
  td3sim::numerics::Rng rng(seed);
  Matrix x(rows, cols);
  for (Index i = 0; i < x.size(); ++i) {
    x.data()[i] = i % 17 == 0 ? 0.0f : static_cast<float>(rng.uniform(-0.7, 0.7));
  }
  return x;
}

struct Shapes {
  Matrix a, b, out;
  explicit Shapes(const benchmark::State& state)
      : a(operand(state.range(0), state.range(1), 1)),
        b(operand(state.range(1), state.range(2), 2)) {}
};

// The golden agent's fp32 product (kernels for the columns Eigen sums in known orders) against
// Eigen's own product, whose bits it gives.
void BM_Fp32Gemm(benchmark::State& state) {
  Shapes s(state);
  for (auto _ : state) {
    td3sim::numerics::fp32_gemm(s.a, false, s.b, false, s.out);
    benchmark::DoNotOptimize(s.out.data());
  }
}

void BM_Fp32GemmEigen(benchmark::State& state) {
  Shapes s(state);
  for (auto _ : state) {
    td3sim::numerics::fp32_gemm(s.a, s.b, s.out);
    benchmark::DoNotOptimize(s.out.data());
  }
}

template <int kMantissaBits>
void BM_BfpGemm(benchmark::State& state) {
  Shapes s(state);
  const auto format = td3sim::numerics::same_format(bfp(kMantissaBits));
  for (auto _ : state) {
    td3sim::numerics::gemm(s.a, s.b, format, s.out);
    benchmark::DoNotOptimize(s.out.data());
  }
}

// The product of quantized operands by a kernel set: this build's (all), or the portable ones
// alone (what a CPU without AVX-512 runs; BFP24: runs of 32 k in double, summed in int64).
template <int kMantissaBits, td3sim::numerics::BfpKernels kKernels>
void BM_BfpProduct(benchmark::State& state) {
  Shapes s(state);
  const BfpMatrix qa = td3sim::numerics::quantize(s.a, bfp(kMantissaBits), Operand::left);
  const BfpMatrix qb = td3sim::numerics::quantize(s.b, bfp(kMantissaBits), Operand::right);
  for (auto _ : state) {
    td3sim::numerics::bfp_gemm(qa, qb, 0, kKernels, s.out);
    benchmark::DoNotOptimize(s.out.data());
  }
}

// Both operands of the GEMM, as gemm() quantizes them.
void BM_Bfp12QuantizeOnly(benchmark::State& state) {
  Shapes s(state);
  BfpMatrix qa, qb;
  for (auto _ : state) {
    td3sim::numerics::quantize(s.a, bfp12(), Operand::left, qa);
    td3sim::numerics::quantize(s.b, bfp12(), Operand::right, qb);
    benchmark::DoNotOptimize(qa.mantissas.data());
    benchmark::DoNotOptimize(qb.mantissas.data());
  }
}

// 256^3; forward of a 300-wide layer; gradient (inputs^T . deltas, reduction over the batch);
// backward (deltas . W^T); a narrow first layer (Hopper: 11 + 3 inputs) and its gradient.
void training_shapes(benchmark::internal::Benchmark* b) {
  b->ArgNames({"M", "K", "N"});
  for (const auto& shape : {std::array<int64_t, 3>{256, 256, 256},
                            {256, 300, 256},
                            {300, 256, 256},
                            {256, 256, 300},
                            {256, 14, 300},
                            {14, 256, 300}}) {
    b->Args({shape[0], shape[1], shape[2]});
  }
  b->Unit(benchmark::kMicrosecond);
}

BENCHMARK(BM_Fp32Gemm)->Apply(training_shapes);
BENCHMARK(BM_Fp32GemmEigen)->Apply(training_shapes);
BENCHMARK_TEMPLATE(BM_BfpGemm, 12)->Apply(training_shapes);
BENCHMARK_TEMPLATE(BM_BfpGemm, 24)->Apply(training_shapes);
using td3sim::numerics::BfpKernels;
BENCHMARK_TEMPLATE(BM_BfpProduct, 12, BfpKernels::all)->Apply(training_shapes);
BENCHMARK_TEMPLATE(BM_BfpProduct, 24, BfpKernels::all)->Apply(training_shapes);
BENCHMARK_TEMPLATE(BM_BfpProduct, 24, BfpKernels::portable)->Apply(training_shapes);
BENCHMARK(BM_Bfp12QuantizeOnly)->Apply(training_shapes);

}  // namespace

BENCHMARK_MAIN();
