#pragma once
// td3sim's unit protocol: how the controller talks to its units. It is a protocol of its own
// (TLM-2.0 LRM §14.2.2: a non-base protocol gets its own protocol-types class, so a socket of
// another protocol cannot be bound to a unit; the compiler refuses it). Its payload is the generic
// payload, with these rules:
//  - An op (a GEMM, fp32 work, random numbers, a replay sample, a format conversion) has command
//    TLM_IGNORE_COMMAND and no data, and carries an OpExtension, which is mandatory (a unit answers
//    TLM_COMMAND_ERROR_RESPONSE without one): the op's descriptor (td3/schedule.h), never code.
//    The unit times and counts it and adds its cycles to the delay; the math is the golden
//    agent's, done before the op is sent (td3/program.h). Units are UnitModules: the shell
//    (unit_module.h) decodes the payload for the unit's plain C++ model (unit_model.h).
//  - Memory traffic to a BRAM buffer is a read or write of data_length bytes with a null data
//    pointer: the data stay in the agent's matrices, so the transaction carries timing and
//    occupancy, not bytes. An OccupancyExtension, optional, says what the access does to the
//    buffer's occupancy (TLM_IGNORE_COMMAND with zero length: occupancy only).
//  - A transition written to the HBM replay buffer carries its data (a real pointer), as in the
//    base protocol; HBM's debug transport reads and writes the raw storage.
//  - The delay argument is the initiator's local time offset on the way in (loosely timed);
//    the target adds its own cycles.

#include <tlm_utils/simple_initiator_socket.h>
#include <tlm_utils/simple_target_socket.h>
#include <cstdint>
#include <tlm>

#include "modules/unit_model.h"

namespace td3sim::modules {

struct unit_protocol_types {
  using tlm_payload_type = tlm::tlm_generic_payload;
  using tlm_phase_type = tlm::tlm_phase;
};
template <class Module>
using UnitTargetSocket = tlm_utils::simple_target_socket<Module, 32, unit_protocol_types>;
template <class Module>
using UnitInitiatorSocket = tlm_utils::simple_initiator_socket<Module, 32, unit_protocol_types>;
using UnitTargetSocketBase = tlm::tlm_target_socket<32, unit_protocol_types>;

// What a memory access does to a buffer's occupancy (modules::Occupancy, unit_model.h), carried
// on the access.
struct OccupancyExtension : tlm::tlm_extension<OccupancyExtension>, Occupancy {
  tlm::tlm_extension_base* clone() const override { return new OccupancyExtension(*this); }
  void copy_from(const tlm::tlm_extension_base& other) override {
    *this = static_cast<const OccupancyExtension&>(other);
  }
};

// An op's descriptor (modules::OpRequest, unit_model.h), carried on an op payload.
struct OpExtension : tlm::tlm_extension<OpExtension>, OpRequest {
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

}  // namespace td3sim::modules
