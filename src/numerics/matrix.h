#pragma once
// Dense matrix types of the numerics layer. Row-major, as the accelerator's buffers store
// activations (one sample per row) and weights (one input neuron per row).

#include <Eigen/Core>
#include <cstdint>

namespace td3sim::numerics {

using Index = Eigen::Index;
using Matrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using IntMatrix = Eigen::Matrix<int32_t, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// out = xᵀ, by 8 x 8 blocks in registers where AVX has them (several times Eigen's strided copy
// at the training sizes). `out` must not alias x.
void transpose(const Matrix& x, Matrix& out);

}  // namespace td3sim::numerics
