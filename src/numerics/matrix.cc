#include "numerics/matrix.h"

#if defined(__AVX__)
#include <immintrin.h>
#endif

namespace td3sim::numerics {

namespace {

#if defined(__AVX__)
// The 8 x 8 block of x at (i, j) into out at (j, i): eight row loads, the classic three rounds of
// unpack, shuffle and lane permute, eight row stores.
void transpose_block(const float* x, Index ldx, float* out, Index ldo) {
  __m256 r[8], t[8];
  for (int q = 0; q < 8; ++q) r[q] = _mm256_loadu_ps(x + q * ldx);
  for (int q = 0; q < 8; q += 2) {
    t[q] = _mm256_unpacklo_ps(r[q], r[q + 1]);
    t[q + 1] = _mm256_unpackhi_ps(r[q], r[q + 1]);
  }
  for (int q = 0; q < 8; q += 4) {
    r[q] = _mm256_shuffle_ps(t[q], t[q + 2], _MM_SHUFFLE(1, 0, 1, 0));
    r[q + 1] = _mm256_shuffle_ps(t[q], t[q + 2], _MM_SHUFFLE(3, 2, 3, 2));
    r[q + 2] = _mm256_shuffle_ps(t[q + 1], t[q + 3], _MM_SHUFFLE(1, 0, 1, 0));
    r[q + 3] = _mm256_shuffle_ps(t[q + 1], t[q + 3], _MM_SHUFFLE(3, 2, 3, 2));
  }
  for (int q = 0; q < 4; ++q) {
    _mm256_storeu_ps(out + q * ldo, _mm256_permute2f128_ps(r[q], r[q + 4], 0x20));
    _mm256_storeu_ps(out + (q + 4) * ldo, _mm256_permute2f128_ps(r[q], r[q + 4], 0x31));
  }
}
#endif

}  // namespace

void transpose(const Matrix& x, Matrix& out) {
  const Index rows = x.rows(), cols = x.cols();
  out.resize(cols, rows);
  const float* in = x.data();
  float* o = out.data();
  Index full_rows = 0, full_cols = 0;
#if defined(__AVX__)
  full_rows = rows / 8 * 8;
  full_cols = cols / 8 * 8;
  for (Index i = 0; i < full_rows; i += 8) {
    for (Index j = 0; j < full_cols; j += 8)
      transpose_block(in + i * cols + j, cols, o + j * rows + i, rows);
  }
#endif
  for (Index i = 0; i < rows; ++i) {
    for (Index j = i < full_rows ? full_cols : 0; j < cols; ++j) o[j * rows + i] = in[i * cols + j];
  }
}

}  // namespace td3sim::numerics
