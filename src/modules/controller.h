#pragma once
// controller: walks the TD3 schedule (paper Fig. 3) and issues the transactions. It is the
// agent's Executor (td3/schedule.h): the agent's code calls it at every stage and for every op,
// and the controller sends each op to the unit that owns it (a GEMM to the systolic array with
// its operands' fp32→BFP conversion and buffer traffic, the loss to the loss unit, optimizer
// steps and the target update to the WUU, random numbers to the LFSR unit, the batch from HBM).
//
// Timing: an op streams through its units, so it takes as long as the slowest of them (array,
// converter, each buffer's ports); ops and stages follow one another. The cycles of a host
// request (a state, an action, a transition, one training iteration) are added to the request's
// delay; the controller never waits.
//
// Host-visible registers (the PCIe bridge's address map):
//   kState       write obs_dim fp32: s_t for the next decision
//   kAction      read act_dim fp32: π(s_t) + exploration noise (decision stage)
//   kRandom      read act_dim fp32: a uniform action (random start steps)
//   kTransition  write one packed transition, passed on to the HBM replay buffer
//   kTrain       write (any data): one training iteration

#include <tlm_utils/simple_initiator_socket.h>
#include <tlm_utils/simple_target_socket.h>
#include <array>
#include <cstdint>
#include <systemc>
#include <vector>

#include "modules/bram_buffer.h"
#include "modules/clock.h"
#include "modules/costs.h"
#include "modules/op_extension.h"
#include "modules/tracer.h"
#include "modules/unit.h"
#include "td3/agent.h"

namespace td3sim::modules {

// The units a controller drives, in the order of its initiator sockets (and of trace signals).
enum class Unit {
  systolic_array,
  fp_bfp_converter,
  loss_unit,
  wuu,
  lfsr_noise,
  hbm,
  weight_buffer,
  intermediate_buffer,
  gradient_buffer,
};
inline constexpr int kUnitCount = 9;
const char* unit_name(Unit u);

// Trace signals: the busy bits are the units above, then `pcie` and `host` (the bridge's); the
// values below. `op` codes: 0 none, 1 forward GEMM, 2 backward GEMM, 3 gradient GEMM, 4 loss,
// 5 weight update, 6 random numbers, 7 replay sample.
enum TraceValue {
  kTracePhase,  // td3::Phase + 1 while a stage runs, 8 during the host's step, else 0
  kTraceStage,  // td3::Stage + 1 while a stage runs, else 0
  kTraceOp,
  kTraceHbmBytes,   // bytes in flight on HBM
  kTracePcieBytes,  // bytes in flight on PCIe
  kTraceWeightBytes,
  kTraceIntermediateBytes,
  kTraceGradientBytes,
};
inline constexpr int kTracePcieUnit = kUnitCount, kTraceHostUnit = kUnitCount + 1;
std::vector<std::string> trace_units();
std::vector<std::string> trace_values();

class Controller : public sc_core::sc_module, public td3::Executor {
 public:
  static constexpr uint64_t kState = 0x0000, kAction = 0x1000, kRandom = 0x2000,
                            kTransition = 0x3000, kTrain = 0x4000;

  tlm_utils::simple_target_socket<Controller> host{"host"};
  tlm_utils::simple_initiator_socket<Controller> array{"array"}, converter{"converter"},
      loss_unit{"loss_unit"}, wuu{"wuu"}, noise_unit{"noise_unit"}, hbm{"hbm"},
      weight_buffer{"weight_buffer"}, intermediate_buffer{"intermediate_buffer"},
      gradient_buffer{"gradient_buffer"};

  // `buffers`: weight, intermediate, gradient (for occupancy); `tracer` may be null;
  // `parallel_heads`: the array is split by critic heads (Split::heads), so the two heads' GEMMs
  // run side by side: each head's ops follow one another from the point where the heads fork,
  // and the next other op starts when the slower head is done.
  Controller(sc_core::sc_module_name name, td3::Agent& agent, const ClockDomain& clock,
             std::array<BramBuffer*, 3> buffers, Tracer* tracer, bool parallel_heads = false);

  // Accelerator cycles spent in each stage since the start (or the restored checkpoint).
  const std::array<uint64_t, td3::kStageCount>& stage_cycles() const { return stage_cycles_; }
  void restore_stage_cycles(const std::array<uint64_t, td3::kStageCount>& c) { stage_cycles_ = c; }

  Resources resources(const ResourceCosts& c) const {
    return {c.controller_ff, c.controller_lut, 0, 0};
  }

  // td3::Executor
  void stage(td3::Stage s) override;
  void gemm(const td3::GemmOp& op, td3::Compute compute) override;
  void loss(const td3::FpOp& op, td3::Compute compute) override;
  void update(const td3::FpOp& op, td3::Compute compute) override;
  void noise(const td3::NoiseOp& op) override;
  void sample(const td3::SampleOp& op) override;

 private:
  void b_transport(tlm::tlm_generic_payload& trans, sc_core::sc_time& delay);
  tlm_utils::simple_initiator_socket<Controller>& socket(Unit u);
  // One transaction to a unit, starting `offset` cycles into the current op; returns its cycles
  // (and traces the unit busy for them). send: the op payload, which the unit must accept.
  uint64_t transport(Unit u, tlm::tlm_generic_payload& p, uint64_t offset);
  uint64_t send(Unit u, uint64_t offset = 0);
  uint64_t memory(Unit buffer, tlm::tlm_command command, int64_t bytes, uint64_t offset = 0);
  void advance(uint64_t cycles);  // the current request's time moves on by `cycles`
  void close_stage();
  void join_heads();             // the heads split: time moves on by the slower head's cycles
  bool transient_stage() const;  // the current stage's results are dropped at its end
  sc_core::sc_time now() const;  // absolute time of the current request's cycle count

  td3::Agent& agent_;
  ClockDomain clock_;
  std::array<BramBuffer*, 3> buffers_;
  Tracer* tracer_;
  OpPayload op_;
  tlm::tlm_generic_payload memory_payload_;
  std::vector<float> state_;
  std::array<uint64_t, td3::kStageCount> stage_cycles_{};
  // The request being served: its start time and the cycles it has taken so far.
  sc_core::sc_time request_start_;
  uint64_t request_cycles_ = 0, stage_start_ = 0;
  int current_stage_ = -1;
  int64_t transient_ = 0;  // intermediate-buffer bytes the current stage releases at its end
  int64_t critic_fw_ = 0;  // the critics' FW activations: dead once critic_bp has used them
  bool parallel_heads_;
  std::array<uint64_t, 2> head_cycles_{};  // cycles of each head since the fork
};

}  // namespace td3sim::modules
