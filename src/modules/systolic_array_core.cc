#include "modules/systolic_array_core.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "modules/ceil_div.h"

namespace td3sim::modules {

uint64_t ws_gemm_cycles(const ArrayShape& array, int64_t m, int64_t k, int64_t n) {
  if (array.rows < 1 || array.cols < 1 || m < 0 || k < 0 || n < 0) {
    throw std::invalid_argument("ws_gemm_cycles: array and GEMM sizes must be positive");
  }
  if (m == 0 || k == 0 || n == 0) return 0;
  return fold_cycles(array, m, ceil_div(k, array.rows) * ceil_div(n, array.cols));
}

uint64_t fold_cycles(const ArrayShape& array, int64_t m, int64_t folds) {
  if (m <= 0 || folds <= 0) return 0;
  const int64_t stream = m + array.rows + array.cols - 2;
  if (array.double_buffer) return static_cast<uint64_t>(array.rows + folds * stream);
  return static_cast<uint64_t>(folds * (array.rows + stream));
}

uint64_t gemm_cycles(const ArrayConfig& config, int64_t m, int64_t k, int64_t n, int head) {
  int64_t p = config.count;
  if (p < 1) throw std::invalid_argument("gemm_cycles: the array count must be at least 1");
  if (config.split == Split::heads) {
    if (p < 2) throw std::invalid_argument("gemm_cycles: a heads split needs at least 2 arrays");
    if (head >= 0) p = head == 0 ? p / 2 : p - p / 2;
  }
  if (config.split == Split::tiles) {
    // Every weight tile (K fold × N fold) is dealt out; each array streams all M rows.
    const int64_t folds = ceil_div(k, config.shape.rows) * ceil_div(n, config.shape.cols);
    if (m == 0 || folds == 0) return 0;
    return fold_cycles(config.shape, m, ceil_div(folds, p));
  }
  if (config.split != Split::output) return ws_gemm_cycles(config.shape, ceil_div(m, p), k, n);
  // Output split: the column folds are dealt out to the arrays, each streaming all M rows.
  const int64_t col_folds = ceil_div(n, config.shape.cols);
  return ws_gemm_cycles(config.shape, m, k, ceil_div(col_folds, p) * config.shape.cols);
}

double pe_area(const numerics::NumberFormat& pe, double fp32_adder_area) {
  if (pe.kind == numerics::Kind::fp32) return 24.0 * 24.0 + fp32_adder_area;
  const double bits = pe.mantissa_bits + 1;
  return bits * bits;
}

int arrays_for_budget(const ArrayConfig& config, const numerics::NumberFormat& pe) {
  const double per_array =
      double(config.shape.rows) * config.shape.cols * pe_area(pe, config.fp32_adder_area);
  return std::max(1, static_cast<int>(std::lround(config.multiplier_budget / per_array)));
}

PeLevelResult pe_level_gemm(const ArrayShape& array, const numerics::IntMatrix& a,
                            const numerics::IntMatrix& b) {
  if (a.cols() != b.rows()) throw std::invalid_argument("pe_level_gemm: A.cols != B.rows");
  const int R = array.rows, C = array.cols;
  const int64_t M = a.rows(), K = a.cols(), N = b.cols();
  PeLevelResult out;
  out.sums = IntSums::Zero(M, N);
  if (M == 0 || K == 0 || N == 0) return out;

  // PE registers, row-major [i * C + j]: stationary weight, input moving right, psum moving down.
  // With double buffering a shadow copy takes the next tile while the current one streams.
  std::vector<int64_t> weight(R * C), shadow(R * C), input(R * C), psum(R * C);
  std::vector<uint8_t> live(R * C);  // the input register holds a real element of A
  // One cycle of weight loading: tile row (R − 1 − c) of the tile at (k0, n0) enters at the top
  // of `regs` and the rows below shift down.
  auto shift_in = [&](std::vector<int64_t>& regs, int64_t k0, int64_t n0, int c) {
    for (int i = R - 1; i > 0; --i) {
      for (int j = 0; j < C; ++j) regs[i * C + j] = regs[(i - 1) * C + j];
    }
    const int64_t row = k0 + (R - 1 - c);
    for (int j = 0; j < C; ++j) regs[j] = row < K && n0 + j < N ? b(row, n0 + j) : 0;
  };
  std::vector<std::pair<int64_t, int64_t>> tiles;  // fold order: k outer, n inner
  for (int64_t k0 = 0; k0 < K; k0 += R) {
    for (int64_t n0 = 0; n0 < N; n0 += C) tiles.emplace_back(k0, n0);
  }
  for (size_t f = 0; f < tiles.size(); ++f) {
    const auto [k0, n0] = tiles[f];
    if (!array.double_buffer || f == 0) {
      for (int c = 0; c < R; ++c) {
        shift_in(weight, k0, n0, c);
        ++out.cycles;
      }
    } else {
      weight.swap(shadow);  // loaded during the previous fold's stream
    }
    std::fill(input.begin(), input.end(), 0);
    std::fill(psum.begin(), psum.end(), 0);
    std::fill(live.begin(), live.end(), 0);
    // Streaming: row i gets A(t − i, k0 + i) at cycle t; the bottom row emits S(t − (R−1) − j,
    // ·).
    const int64_t stream = M + R + C - 2;  // >= R, so the next tile fits in its first R cycles
    const bool prefetch = array.double_buffer && f + 1 < tiles.size();
    for (int64_t t = 0; t < stream; ++t) {
      if (prefetch && t < R) {
        shift_in(shadow, tiles[f + 1].first, tiles[f + 1].second, static_cast<int>(t));
      }
      for (int i = R - 1; i >= 0; --i) {  // bottom-right first: reads last cycle's neighbours
        for (int j = C - 1; j >= 0; --j) {
          const int p = i * C + j;
          int64_t x;
          bool real;
          if (j == 0) {
            const int64_t m = t - i;
            real = m >= 0 && m < M && k0 + i < K;
            x = real ? a(m, k0 + i) : 0;
          } else {
            x = input[p - 1];
            real = live[p - 1];
          }
          const int64_t above = i == 0 ? 0 : psum[p - C];
          psum[p] = above + x * weight[p];
          input[p] = x;
          live[p] = real;
          out.macs += real && n0 + j < N;
        }
      }
      for (int j = 0; j < C; ++j) {
        const int64_t m = t - (R - 1) - j;
        if (m >= 0 && m < M && n0 + j < N) out.sums(m, n0 + j) += psum[(R - 1) * C + j];
      }
      ++out.cycles;
    }
  }
  return out;
}

}  // namespace td3sim::modules
