// systolic_array module: the fast model and the pe_level model on the same BFP operands give
// bit-identical results and the closed form's cycles, annotated as delay at 160 MHz.
#include <gtest/gtest.h>

#include <cstring>

#include "modules/units/systolic_array.h"
#include "numerics/bfp.h"
#include "numerics/gemm.h"
#include "support/testbench.h"

namespace td3sim::modules {
namespace {

using testing_support::Shelled;
using testing_support::Testbench;

numerics::Matrix random_matrix(numerics::Index rows, numerics::Index cols, numerics::Rng& rng) {
  numerics::Matrix m(rows, cols);
  for (numerics::Index i = 0; i < m.size(); ++i) m.data()[i] = float(rng.normal());
  return m;
}

struct Shape {
  int rows, cols;
  bool double_buffer;
  int64_t m, k, n;
};

class ArrayModule : public testing::TestWithParam<Shape> {};

TEST_P(ArrayModule, FastAndPeLevelAgreeBitForBitAndInCycles) {
  const Shape s = GetParam();
  ArrayConfig fast_config;
  fast_config.shape = {s.rows, s.cols, s.double_buffer};
  ArrayConfig pe_config = fast_config;
  pe_config.pe_level = true;
  const KernelClock clock(ClockDomain(160.0));
  Testbench tb("tb", 2);
  Shelled<SystolicArray> fast(clock, "fast", fast_config), pe(clock, "pe", pe_config);
  tb.sockets[0].bind(fast.socket);
  tb.sockets[1].bind(pe.socket);

  numerics::Rng rng(static_cast<uint64_t>(s.m * 131 + s.k * 7 + s.n));
  numerics::NumberFormat bfp12;
  bfp12.kind = numerics::Kind::bfp;
  bfp12.mantissa_bits = 12;
  const numerics::GemmFormat format = numerics::same_format(bfp12, 0);
  const numerics::BfpMatrix a =
      numerics::quantize(random_matrix(s.m, s.k, rng), bfp12, numerics::Operand::left);
  const numerics::BfpMatrix b =
      numerics::quantize(random_matrix(s.k, s.n, rng), bfp12, numerics::Operand::right);
  numerics::Matrix out_fast, out_pe;
  sc_core::sc_time delay_fast, delay_pe;
  uint64_t cycles_fast = 0, cycles_pe = 0;
  tb.run([&] {
    for (int which = 0; which < 2; ++which) {
      OpPayload op;
      op.ext().kind = OpExtension::Kind::gemm;
      op.ext().gemm = {td3::GemmKind::forward, td3::Net::actor, s.m, s.k, s.n, format};
      op.ext().a = &a;
      op.ext().b = &b;
      op.ext().out = which == 0 ? &out_fast : &out_pe;
      tlm::tlm_generic_payload& p = op.payload();
      (which == 0 ? delay_fast : delay_pe) = tb.transport(which, p);
      EXPECT_EQ(p.get_response_status(), tlm::TLM_OK_RESPONSE);
      (which == 0 ? cycles_fast : cycles_pe) = op.ext().cycles;
    }
  });
  const uint64_t closed = ws_gemm_cycles(fast_config.shape, s.m, s.k, s.n);
  EXPECT_EQ(cycles_fast, closed);
  EXPECT_EQ(cycles_pe, closed);
  EXPECT_EQ(delay_fast, sc_core::sc_time::from_value(closed * 6250));
  EXPECT_EQ(delay_pe, delay_fast);
  ASSERT_EQ(out_fast.rows(), s.m);
  ASSERT_EQ(out_pe.cols(), s.n);
  EXPECT_EQ(std::memcmp(out_fast.data(), out_pe.data(), sizeof(float) * out_fast.size()), 0);
  // And the fast path is the numerics layer's own GEMM.
  EXPECT_EQ(out_fast, numerics::bfp_gemm(a, b));
}

INSTANTIATE_TEST_SUITE_P(Shapes, ArrayModule,
                         testing::Values(Shape{4, 4, false, 8, 8, 8}, Shape{4, 4, true, 8, 8, 8},
                                         Shape{4, 3, false, 5, 7, 11}, Shape{3, 5, true, 9, 13, 6},
                                         Shape{8, 8, false, 1, 17, 9},
                                         Shape{16, 16, true, 33, 40, 20},
                                         Shape{16, 16, false, 20, 3, 35}));

TEST(ArrayModuleTiming, PapersGemmTakes77312Cycles) {
  ArrayConfig config;  // one 16×16 array, no double buffering
  const KernelClock clock(ClockDomain(160.0));
  Testbench tb("tb", 1);
  Shelled<SystolicArray> array(clock, "array", config);
  tb.sockets[0].bind(array.socket);
  sc_core::sc_time delay;
  tb.run([&] {
    OpPayload op;
    op.ext().kind = OpExtension::Kind::gemm;
    op.ext().gemm = {td3::GemmKind::forward, td3::Net::critic, 256, 256, 256, {}};
    delay = tb.transport(0, op.payload());
    EXPECT_EQ(op.ext().cycles, 77312u);
  });
  EXPECT_EQ(delay, sc_core::sc_time(483.2, sc_core::SC_US));
  EXPECT_EQ(array.stats().busy_cycles(), 77312u);
  EXPECT_EQ(array.stats().action(Counter::macs_fp32), 256u * 256u * 256u);
}

TEST(ArrayModuleTiming, SeveralArraysSplitTheBatchOrTheOutputColumns) {
  ArrayConfig batch;
  batch.count = 4;
  batch.split = Split::batch;
  ArrayConfig output = batch;
  output.split = Split::output;
  // 4 arrays on M = 256: each streams 64 rows; on N = 256: each takes 4 of the 16 column folds.
  EXPECT_EQ(gemm_cycles(batch, 256, 256, 256), 16u * 16u * (32 + 16 + 64 - 2));
  EXPECT_EQ(gemm_cycles(output, 256, 256, 256), 16u * 4u * (32 + 16 + 256 - 2));
  EXPECT_EQ(gemm_cycles(batch, 1, 256, 256), ws_gemm_cycles({16, 16}, 1, 256, 256));
}

}  // namespace
}  // namespace td3sim::modules
