#pragma once
// The plain-C++ core of the systolic_array module: timing of a weight-stationary R×C array and a
// clocked PE-level model for validation (the SystemC shell around it comes with the accelerator
// model). Contract:
//  - closed form: one (M×K)·(K×N) GEMM on one array without weight double-buffering takes
//    ceil(K/R)·ceil(N/C)·(2R + C + M − 2) cycles (the SCALE-Sim WS form): per fold, R cycles to
//    shift the weight tile in, then M + R + C − 2 to stream M skewed input rows through and
//    drain the last partial sum;
//  - pe_level: registers per PE (stationary weight, input passed right, partial sum passed
//    down), inputs skewed by one cycle per row, outputs leaving the bottom row; it computes the
//    exact integer sums of BFP mantissas (int64 accumulators) and counts its cycles.
//  - double-buffered weights: a shadow register per PE takes the next fold's tile during the
//    first R cycles of the current fold's stream, so only the first fold pays its R load cycles:
//    R + ceil(K/R)·ceil(N/C)·(M + R + C − 2);
//  - P arrays: a batch split gives each array ceil(M/P) rows of A (all arrays at once, the
//    slowest decides); an output split deals the ceil(N/C) column folds out to the arrays.
// Not modelled here: stalls on memory (the systolic_array module adds those).

#include <cstdint>

#include "numerics/matrix.h"

namespace td3sim::modules {

struct ArrayShape {
  int rows = 16;               // R: PEs along the reduction dimension (weight rows)
  int cols = 16;               // C: PEs along the output dimension (weight columns)
  bool double_buffer = false;  // shadow weight registers: the next tile loads while one streams
};

// How P arrays share the work: batch: every GEMM on all arrays, rows of A dealt out; output:
// every GEMM on all arrays, column folds dealt out; heads: the twin critics' own layers run side
// by side, Q1's on one half of the arrays and Q2's on the other (batch split within a half),
// everything else on all arrays (batch split).
enum class Split { batch, output, heads };

// The systolic_array module's parameters.
struct ArrayConfig {
  ArrayShape shape;            // one array
  int count = 1;               // P: identical arrays working on one GEMM at a time
  Split split = Split::batch;  // batch: rows of A; output: column folds; heads: see Split
  bool pe_level = false;       // testbenches: GEMMs with explicit operands on the clocked PE model
};

// Cycles of one (M×K)·(K×N) GEMM on one array (closed forms above).
uint64_t ws_gemm_cycles(const ArrayShape& array, int64_t m, int64_t k, int64_t n);
// The same on the config's P arrays; `head`: the critic head the GEMM belongs to, or -1.
uint64_t gemm_cycles(const ArrayConfig& config, int64_t m, int64_t k, int64_t n, int head = -1);

using IntSums = Eigen::Matrix<int64_t, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct PeLevelResult {
  IntSums sums;         // S = A·B over integer mantissas, exact
  uint64_t cycles = 0;  // clock cycles the array took
  uint64_t macs = 0;    // multiply-accumulates of PEs that held a real operand pair
};

// Runs A (M×K) · B (K×N) cycle by cycle on the PE array.
PeLevelResult pe_level_gemm(const ArrayShape& array, const numerics::IntMatrix& a,
                            const numerics::IntMatrix& b);

}  // namespace td3sim::modules
