#pragma once
// The op descriptor that rides on a TLM-2.0 generic payload from the controller to a unit: what
// to do (a GEMM, fp32 work, random numbers, a replay sample, a format conversion), the code that
// computes it (run by the unit), and, on the way back, the cycles the unit took. Memory traffic
// needs no extension: a plain read or write of data_length bytes.

#include <cstdint>
#include <tlm>

#include "numerics/bfp.h"
#include "td3/schedule.h"

namespace td3sim::modules {

struct OpExtension : tlm::tlm_extension<OpExtension> {
  enum class Kind { gemm, fp, noise, sample, convert };
  Kind kind = Kind::gemm;
  td3::GemmOp gemm;
  td3::FpOp fp;
  td3::NoiseOp noise;
  td3::SampleOp sample;
  int64_t elements = 0;                   // convert: values to take from fp32 to BFP
  const td3::Compute* compute = nullptr;  // the op's code; the unit runs it
  // Explicit BFP operands and result (testbenches, `td3sim gemm`), instead of `compute`.
  const numerics::BfpMatrix* a = nullptr;
  const numerics::BfpMatrix* b = nullptr;
  numerics::Matrix* out = nullptr;
  uint64_t cycles = 0;  // set by the unit

  tlm::tlm_extension_base* clone() const override { return new OpExtension(*this); }
  void copy_from(const tlm::tlm_extension_base& other) override {
    *this = static_cast<const OpExtension&>(other);
  }
};

// A reusable payload for one initiator: the extension is owned by the payload.
class OpPayload {
 public:
  OpPayload() : ext_(new OpExtension) {
    payload_.set_extension(ext_);
    payload_.set_command(tlm::TLM_IGNORE_COMMAND);
  }
  OpPayload(const OpPayload&) = delete;
  OpPayload& operator=(const OpPayload&) = delete;
  OpExtension& ext() { return *ext_; }
  tlm::tlm_generic_payload& payload() {
    payload_.set_response_status(tlm::TLM_INCOMPLETE_RESPONSE);
    ext_->cycles = 0;
    return payload_;
  }

 private:
  tlm::tlm_generic_payload payload_;
  OpExtension* ext_;
};

// The extension of a payload that must carry one, or an error response when it does not.
OpExtension* op_of(tlm::tlm_generic_payload& trans);

}  // namespace td3sim::modules
