#include "modules/fp_bfp_converter.h"

#include <stdexcept>

namespace td3sim::modules {

FpBfpConverter::FpBfpConverter(sc_core::sc_module_name name, const ConverterConfig& config,
                               const ClockDomain& clock)
    : UnitModule(name, clock), config_(config) {
  if (config.elements_per_cycle < 1 || config.latency < 0) {
    throw std::invalid_argument("fp_bfp_converter: elements_per_cycle >= 1, latency >= 0");
  }
}

uint64_t FpBfpConverter::cycles(int64_t elements) const {
  if (elements <= 0) return 0;
  return static_cast<uint64_t>(config_.latency + (elements + config_.elements_per_cycle - 1) /
                                                     config_.elements_per_cycle);
}

void FpBfpConverter::transport(tlm::tlm_generic_payload& trans, sc_core::sc_time& delay) {
  OpExtension* op = op_of(trans);
  if (!op) return;
  op->cycles = cycles(op->elements);
  stats_.busy(op->cycles);
  stats_.count(Counter::conversions, static_cast<uint64_t>(op->elements));
  delay += clock_.time(op->cycles);
  trans.set_response_status(tlm::TLM_OK_RESPONSE);
}

OpExtension* op_of(tlm::tlm_generic_payload& trans) {
  OpExtension* op = nullptr;
  trans.get_extension(op);
  if (!op) trans.set_response_status(tlm::TLM_COMMAND_ERROR_RESPONSE);
  return op;
}

}  // namespace td3sim::modules
