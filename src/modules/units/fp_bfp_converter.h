#pragma once
// fp_bfp_converter: takes blocks of fp32 values to BFP on their way into the systolic array
// (max-exponent search, mantissa alignment and rounding). Contract: one transaction converts
// `elements` values (OpExtension kind convert) in latency + ceil(elements / elements_per_cycle)
// cycles, added to the delay. The numbers themselves are quantized inside the GEMM's own code
// (numerics/), so this unit only times and counts. Not modelled: the back conversion, which the
// array's output stage does with its one scaling per result.

#include <string>

#include "modules/costs.h"
#include "modules/params.h"
#include "modules/unit.h"
#include "modules/unit_model.h"

namespace td3sim::modules {

class FpBfpConverter : public UnitModel {
 public:
  FpBfpConverter(const std::string& name, const ConverterConfig& config, const UnitContext& = {});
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
  Status op(OpRequest& r, uint64_t& cycles) override;  // kind convert

 private:
  ConverterConfig config_;
};

}  // namespace td3sim::modules
