#pragma once
// The behaviour of a unit, in plain C++ (no SystemC): what it does with one request (an op's
// descriptor, or a memory access), the cycles that takes, and its counters, resources and energy
// (Accounted, unit.h). Every unit of the accelerator is a UnitModel; the timeline (timeline.h)
// builds the requests and sends each to a unit's Target:
//  - in the plain engine (accelerator/engine.h), the model itself;
//  - in the SystemC model, the controller's proxy, whose TLM transaction reaches the UnitModule
//    (unit_module.h) around the model: it decodes the payload into the same request and adds the
//    cycles to the delay.
// So the timing of a unit is written once, and both models give the same cycles and counts.

#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>

#include "modules/systolic_array_core.h"
#include "modules/unit.h"
#include "numerics/bfp.h"
#include "numerics/matrix.h"
#include "td3/replay_buffer.h"
#include "td3/schedule.h"

namespace td3sim::modules {

// What an access does to a buffer's occupancy (the intermediate results that live in it).
struct Occupancy {
  int64_t fill = 0;     // bytes that now live in the buffer
  int64_t release = 0;  // bytes that are dead
  bool drain = false;   // everything dynamic is dead
  bool any() const { return fill != 0 || release != 0 || drain; }
};

// An op for a unit: its descriptor (td3/schedule.h), never code. The unit times and counts it;
// the math is the golden agent's.
struct OpRequest {
  enum class Kind { gemm, fp, noise, sample, convert };
  Kind kind = Kind::gemm;
  uint64_t offset = 0;  // it starts this many cycles after the timeline's present (a shell's use)
  td3::GemmOp gemm;
  td3::FpOp fp;
  td3::NoiseOp noise;
  td3::SampleOp sample;
  int64_t elements = 0;  // convert: values to take from fp32 to BFP
  // A GEMM's explicit BFP operands and result (testbenches, `td3sim gemm`): data, which the
  // array computes with its own exact or PE-level model to validate it; null in a training op.
  const numerics::BfpMatrix* a = nullptr;
  const numerics::BfpMatrix* b = nullptr;
  numerics::Matrix* out = nullptr;
  uint64_t cycles = 0;  // set by the unit
  GemmTraffic traffic;  // gemm: set by the array, the operand words its dataflow moves
};

// A memory access: a read or write of `bytes` (the data stay in the agent's matrices, so `data`
// is null, but for a transition stored in HBM), or, with neither, what it does to occupancy only.
struct Access {
  enum class Command { read, write, none };
  Command command = Command::none;
  uint64_t offset = 0;  // as OpRequest::offset
  uint64_t address = 0;
  const unsigned char* data = nullptr;
  int64_t bytes = 0;
  Occupancy occupancy;
};

// What a unit may need of the run beyond its own parameters (the HBM replay buffer: the ring's
// size, the transitions' dimensions and their storage).
struct UnitContext {
  int64_t replay_capacity = 0;
  int obs_dim = 0, act_dim = 0;
  td3::ReplayBuffer* storage = nullptr;  // the agent's transitions, or none (timing only)
};

// A unit's answer: done, a request of a kind it does not serve, or an address it does not have.
enum class Status { ok, command_error, address_error };

// What the timeline asks of a unit: an op or an access, and the cycles it takes. A UnitModel
// answers itself; in the SystemC model the controller's proxy of a unit sends the request over
// the unit's socket to the shell that holds the model (controller.h).
class Target {
 public:
  virtual ~Target() = default;
  // An op: sets `cycles` (and the request's outputs) and counts it.
  virtual Status op(OpRequest& /*request*/, uint64_t& /*cycles*/) { return Status::command_error; }
  // A memory access: sets `cycles` and counts it.
  virtual Status access(const Access& /*access*/, uint64_t& /*cycles*/) {
    return Status::command_error;
  }
};

class UnitModel : public Accounted, public Target {
 public:
  explicit UnitModel(std::string name) : name_(std::move(name)) {}
  const std::string& name() const { return name_; }

  // Zero-time reads and writes of what the unit holds (`done`: bytes moved); none by default.
  virtual Status debug(bool /*write*/, uint64_t /*address*/, unsigned char* /*data*/,
                       size_t /*bytes*/, size_t& done) {
    done = 0;
    return Status::address_error;
  }
  // The value a trace shows for the unit after an access that changed its occupancy.
  virtual uint64_t level() const { return 0; }

  UnitStats& stats() override { return stats_; }
  const UnitStats& stats() const override { return stats_; }

 protected:
  UnitStats stats_;

 private:
  std::string name_;
};

}  // namespace td3sim::modules
