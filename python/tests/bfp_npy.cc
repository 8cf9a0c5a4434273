// The C++ path of td3sim.bfp's tests: quantizes (or multiplies) .npy arrays with td3sim's numerics
// library directly, without the module, so that the tests hold the binding to the library's bits.
//   bfp_npy quantize IN OUT MANTISSA EXPONENT ROUNDING BLOCK TILE OPERAND SEED
//   bfp_npy gemm A B OUT MANTISSA EXPONENT ROUNDING BLOCK TILE ACCUMULATOR SEED
// SEED -1: none (stochastic rounding needs one). Arrays are float32, 2-D.
#include <cstdio>
#include <cstdlib>
#include <string>

#include "io/npy.h"
#include "numerics/bfp.h"
#include "numerics/gemm.h"

namespace {

using namespace td3sim;
using namespace td3sim::numerics;

template <class E>
E pick(const std::string& text, std::initializer_list<std::pair<const char*, E>> names) {
  for (const auto& [name, value] : names) {
    if (text == name) return value;
  }
  std::fprintf(stderr, "bfp_npy: unknown value '%s'\n", text.c_str());
  std::exit(2);
}

NumberFormat format_of(char** arg) {
  NumberFormat f;
  f.kind = Kind::bfp;
  f.mantissa_bits = std::atoi(arg[0]);
  f.exponent_bits = std::atoi(arg[1]);
  f.rounding = pick<Rounding>(arg[2], {{"nearest_even", Rounding::nearest_even},
                                       {"truncate", Rounding::truncate},
                                       {"stochastic", Rounding::stochastic}});
  f.block = pick<BlockShape>(arg[3], {{"whole", BlockShape::whole},
                                      {"row", BlockShape::row},
                                      {"column", BlockShape::column},
                                      {"tile", BlockShape::tile}});
  f.tile = std::atoi(arg[4]);
  return f;
}

Matrix read(const char* path) {
  const NpyArray<float> a = read_npy<float>(path);
  const Index rows = a.shape.size() == 2 ? a.shape[0] : 1;
  const Index cols = a.shape.back();
  return Eigen::Map<const Matrix>(a.data.data(), rows, cols);
}

void write(const char* path, const Matrix& m) {
  write_npy<float>(path, m.data(), {m.rows(), m.cols()});
}

}  // namespace

int main(int argc, char** argv) {
  const std::string command = argc > 1 ? argv[1] : "";
  if (command == "quantize" && argc == 11) {
    const NumberFormat f = format_of(argv + 4);
    const Operand role =
        pick<Operand>(argv[9], {{"left", Operand::left}, {"right", Operand::right}});
    const long long seed = std::atoll(argv[10]);
    const Matrix x = read(argv[2]);
    Rng rng(static_cast<uint64_t>(seed));
    write(argv[3], seed < 0 ? fake_quantize(x, f, role) : fake_quantize(x, f, role, rng));
    return 0;
  }
  if (command == "gemm" && argc == 12) {
    const GemmFormat f = same_format(format_of(argv + 5), std::atoi(argv[10]));
    const long long seed = std::atoll(argv[11]);
    const Matrix a = read(argv[2]), b = read(argv[3]);
    Rng rng(static_cast<uint64_t>(seed));
    write(argv[4], seed < 0 ? gemm(a, b, f) : gemm(a, b, f, rng));
    return 0;
  }
  std::fprintf(stderr,
               "usage: bfp_npy quantize IN OUT M E ROUNDING BLOCK TILE OPERAND SEED\n"
               "       bfp_npy gemm A B OUT M E ROUNDING BLOCK TILE ACCUMULATOR SEED\n");
  return 2;
}
