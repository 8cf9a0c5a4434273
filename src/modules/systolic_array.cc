#include "modules/systolic_array.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "numerics/gemm.h"

namespace td3sim::modules {

using tlm::tlm_generic_payload;

SystolicArray::SystolicArray(sc_core::sc_module_name name, const ArrayConfig& config,
                             const ClockDomain& clock)
    : sc_module(name), config_(config), clock_(clock) {
  if (config.shape.rows < 1 || config.shape.cols < 1 || config.count < 1) {
    throw std::invalid_argument("systolic_array: rows, cols and count must be at least 1");
  }
  if (config.split == Split::heads && config.count < 2) {
    throw std::invalid_argument("systolic_array: split heads needs count >= 2 (one half per head)");
  }
  socket.register_b_transport(this, &SystolicArray::b_transport);
}

int64_t SystolicArray::pe_count() const {
  return int64_t{config_.count} * config_.shape.rows * config_.shape.cols;
}

Resources SystolicArray::resources(const Costing& k) const {
  const ResourceCosts& c = k.resources;
  const numerics::NumberFormat& pe = k.pe;
  Resources one;  // a PE whose multiplier is on DSP48E2s
  int weight_bits = 32;
  double multiplier_dsp = 0;
  if (pe.kind == numerics::Kind::fp32) {
    one = c.fp32_multiplier;
    one += c.fp32_adder;
    one.ff += c.fp32_pe_ff;
    multiplier_dsp = c.fp32_multiplier.dsp;
  } else {
    const int bits = numerics::operand_bits(pe);
    const int wide = std::max(c.dsp_a_bits, c.dsp_b_bits),
              narrow = std::min(c.dsp_a_bits, c.dsp_b_bits);
    one.dsp = multiplier_dsp = std::ceil(double(bits) / wide) * std::ceil(double(bits) / narrow);
    one.ff = c.pe_ff_per_bit * pe.mantissa_bits + c.pe_ff_base;
    one.lut = c.pe_lut_per_bit * pe.mantissa_bits + c.pe_lut_base;
    weight_bits = bits;
  }
  if (config_.shape.double_buffer) one.ff += weight_bits;
  if (config_.shape.pipelined_folds) one.ff += 1;  // the tag that tells a new fold's first row
  // The same PE with its multiplier in fabric: LUTs and FFs per bit-product instead of DSPs.
  const double products = pe_area(pe, 0);
  Resources fabric = one;
  fabric.dsp -= multiplier_dsp;
  fabric.lut += c.fabric_multiplier_lut_per_bit2 * products;
  fabric.ff += c.fabric_multiplier_ff_per_bit2 * products;
  const double on_dsp = std::round(config_.dsp_share * static_cast<double>(pe_count()));
  Resources total = one * on_dsp;
  total += fabric * (static_cast<double>(pe_count()) - on_dsp);
  return total;
}

void SystolicArray::b_transport(tlm_generic_payload& trans, sc_core::sc_time& delay) {
  OpExtension* op = op_of(trans);
  if (!op) return;
  const td3::GemmOp& g = op->gemm;
  uint64_t cycles = 0;
  if (op->compute) {
    (*op->compute)();
    cycles = gemm_cycles(config_, g.m, g.k, g.n, g.head);
  } else {
    cycles = run_explicit(*op);
  }
  const bool fp32 = !g.format || g.format->left.kind == numerics::Kind::fp32;
  stats_.busy(cycles);
  stats_.count(fp32 ? Counter::macs_fp32 : Counter::macs_bfp,
               static_cast<uint64_t>(g.m * g.k * g.n));
  stats_.count(Counter::gemms, 1);
  op->cycles = cycles;
  delay += clock_.time(cycles);
  trans.set_response_status(tlm::TLM_OK_RESPONSE);
}

uint64_t SystolicArray::run_explicit(const OpExtension& op) {
  if (!op.a || !op.b || !op.out) {
    throw std::invalid_argument("systolic_array: a GEMM needs its code or its two operands");
  }
  if (!config_.pe_level) {
    numerics::bfp_gemm(*op.a, *op.b, op.gemm.format ? op.gemm.format->accumulator_bits : 0,
                       *op.out);
    return gemm_cycles(config_, op.gemm.m, op.gemm.k, op.gemm.n);
  }
  const bool whole = op.a->exponents.size() == 1 && op.b->exponents.size() == 1;
  if (!whole || !op.a->non_finite.empty() || !op.b->non_finite.empty() || config_.count != 1) {
    throw std::invalid_argument(
        "systolic_array pe_level: one array, whole-matrix blocks and finite operands only");
  }
  const PeLevelResult r = pe_level_gemm(config_.shape, op.a->mantissas, op.b->mantissas);
  // The output stage: one scaling by both shared exponents, one rounding to fp32.
  const int shift = op.a->exponents(0, 0) - (op.a->format.mantissa_bits - 1) +
                    op.b->exponents(0, 0) - (op.b->format.mantissa_bits - 1);
  op.out->resize(r.sums.rows(), r.sums.cols());
  for (Eigen::Index i = 0; i < r.sums.size(); ++i) {
    op.out->data()[i] =
        static_cast<float>(std::ldexp(static_cast<double>(r.sums.data()[i]), shift));
  }
  return r.cycles;
}

}  // namespace td3sim::modules
