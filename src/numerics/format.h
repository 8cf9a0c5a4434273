#pragma once
// Number-format descriptions of the numerics layer: what one GEMM operand is stored as, and which
// format each of the three training GEMMs uses. Plain data with defaults (fp32 everywhere);
// `validate` is the one place that checks them. The meaning of every BFP field is spelled out in
// numerics/bfp.h.

#include <string>

namespace td3sim::numerics {

enum class Kind {
  fp32,  // IEEE single precision, Eigen float arithmetic
  bfp,   // block floating point: shared exponent per block, signed integer mantissas
};

enum class Rounding {
  nearest_even,  // round half to even
  truncate,      // toward zero (drop the shifted-out bits of the magnitude)
  stochastic,    // up with probability equal to the dropped fraction; needs an Rng
};

// Which values share one exponent. "Reduction dimension": a GEMM C = A·B sums over k, i.e. along
// the rows of the left operand A (M×K) and along the columns of the right operand B (K×N).
enum class BlockShape {
  whole,   // the whole matrix or vector (the paper's choice)
  row,     // each row
  column,  // each column
  tile,    // `tile` consecutive values along the reduction dimension (last tile may be shorter)
};

// Which side of a GEMM a matrix is on; decides the direction of BlockShape::tile.
enum class Operand {
  left,   // A (M×K): tiles run along a row
  right,  // B (K×N): tiles run down a column
};

inline constexpr int kMinMantissaBits = 2;
inline constexpr int kMaxMantissaBits = 24;  // the IEEE single significand, hidden bit included
inline constexpr int kMinExponentBits = 2;
inline constexpr int kMaxExponentBits = 8;  // the IEEE single exponent width
inline constexpr int kMinAccumulatorBits = 2;
inline constexpr int kMaxAccumulatorBits = 64;

struct NumberFormat {
  Kind kind = Kind::fp32;                      // fp32 ignores the fields below
  int mantissa_bits = 24;                      // m in [2, 24]: magnitude bits incl. the leading one
  int exponent_bits = 8;                       // e in [2, 8]: shared exponent width, bias 2^(e-1)-1
  Rounding rounding = Rounding::nearest_even;  // how mantissas are aligned to the shared exponent
  BlockShape block = BlockShape::whole;        // which values share an exponent
  int tile = 16;                               // block length for BlockShape::tile, >= 1
  bool operator==(const NumberFormat& o) const {
    return kind == o.kind && mantissa_bits == o.mantissa_bits && exponent_bits == o.exponent_bits &&
           rounding == o.rounding && block == o.block && tile == o.tile;
  }
  bool operator!=(const NumberFormat& o) const { return !(*this == o); }
};

// The width of one value as a multiplier takes it: 32 for fp32, sign and magnitude (m + 1) for
// BFP. Resources, buffer packing and MAC energy all read it here.
inline int operand_bits(const NumberFormat& f) {
  return f.kind == Kind::fp32 ? 32 : f.mantissa_bits + 1;
}

// The format of one GEMM C = A·B. Both operands must be of the same kind.
struct GemmFormat {
  NumberFormat left;   // A, M×K
  NumberFormat right;  // B, K×N
  int accumulator_bits =
      0;  // 0: exact integer accumulation; w in [2, 64]: saturating, two's complement
  bool operator==(const GemmFormat& o) const {
    return left == o.left && right == o.right && accumulator_bits == o.accumulator_bits;
  }
};

// The formats of the three GEMMs of MLP training (batch rows). Loss and optimizer stay fp32.
struct GemmFormats {
  GemmFormat forward;   // activations (batch×in) · weights (in×out)
  GemmFormat backward;  // deltas (batch×out) · weightsᵀ (out×in)
  GemmFormat gradient;  // inputsᵀ (in×batch) · deltas (batch×out)
};

// A GemmFormat whose two operands share one format.
GemmFormat same_format(const NumberFormat& format, int accumulator_bits = 0);

// Throw std::invalid_argument naming the bad field, its value and the allowed range. `name` is
// the prefix used in the message (e.g. "forward.left").
void validate(const NumberFormat& format, const std::string& name = "NumberFormat");
void validate(const GemmFormat& format, const std::string& name = "GemmFormat");
void validate(const GemmFormats& formats, const std::string& name = "GemmFormats");

std::string to_string(Kind kind);
std::string to_string(Rounding rounding);
std::string to_string(BlockShape block);
std::string to_string(const NumberFormat& format);  // e.g. "bfp m=12 e=8 nearest_even tile 16"

}  // namespace td3sim::numerics
