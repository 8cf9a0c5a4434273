#pragma once
// fp_bfp_converter: takes blocks of fp32 values to BFP on their way into the systolic array
// (max-exponent search, mantissa alignment and rounding). Contract: one transaction converts
// `elements` values (OpExtension kind convert) in latency + ceil(elements / elements_per_cycle)
// cycles, added to the delay. The numbers themselves are quantized inside the GEMM's own code
// (numerics/), so this unit only times and counts. Not modelled: the back conversion, which the
// array's output stage does with its one scaling per result.

#include <tlm_utils/simple_target_socket.h>
#include <systemc>

#include "modules/clock.h"
#include "modules/costs.h"
#include "modules/params.h"
#include "modules/unit.h"
#include "modules/unit_module.h"
#include "modules/unit_protocol.h"

namespace td3sim::modules {

class FpBfpConverter : public UnitModule {
 public:
  FpBfpConverter(sc_core::sc_module_name name, const ConverterConfig& config,
                 const ClockDomain& clock);
  uint64_t cycles(int64_t elements) const;
  // Per lane (element per cycle); none when the PEs are fp32 (nothing to convert).
  Resources resources(const Costing& k) const override {
    if (k.pe.kind == numerics::Kind::fp32) return {};
    return Resources{k.resources.converter_ff_per_lane, k.resources.converter_lut_per_lane, 0, 0} *
           config_.elements_per_cycle;
  }
  double energy_pj(const Counts& n, const Costing& k) const override {
    return of(n, Counter::conversions) * k.energy.conversion_pj;
  }

 private:
  void transport(tlm::tlm_generic_payload& trans, sc_core::sc_time& delay) override;

  ConverterConfig config_;
};

}  // namespace td3sim::modules
