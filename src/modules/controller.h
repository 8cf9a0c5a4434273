#pragma once
// controller: the accelerator's sequencer (paper Fig. 3) in SystemC, an SC_THREAD fed by a queue
// of host commands (decide, store, train, fence) that arrive through its PCIe-facing target
// socket. What it does with each command is its Sequencer's (sequencer.h, plain C++: the program
// of each command fed to the timeline); the controller gives the timeline a proxy of each unit,
// so each request the timeline makes goes as the op's descriptor (or the access) to the unit that
// owns it, over one initiator socket per unit (`units`, bound in a loop by the top): a GEMM to
// the systolic array with its operands' fp32→BFP conversion and buffer traffic, the loss to the
// loss unit, optimizer steps and the target update to the WUU, random numbers to the LFSR unit,
// the batch from HBM.
// The thread keeps a local time offset (loosely timed) and waits it out at every boundary where a
// decision may be served and at the end of every command, so the host, a second process, sees
// the accelerator's time; where the two processes meet it uses SystemC's events (a command
// queue, `arrived_` and `done_`).
//
// Flow (hw.flow):
//  - sequential (the paper's): every host request blocks until the controller has done it, so
//    host, PCIe and accelerator take turns;
//  - overlapped: a transition and a train request are posted (the host goes on at once), and a
//    decision request may be served at a stage boundary of the training iteration in progress
//    where td3::policy_settled says the actor has its final weights for the iteration. So the
//    host's MuJoCo step and the PCIe transfers of step t+1 run beside the training of step t
//    whenever that iteration leaves the actor alone (policy_delay − 1 of every policy_delay
//    iterations), and beside its target update otherwise.
//
// Weight update (hw.weight_update): after_backprop (the paper's Fig. 3: the WUU steps a network
// in its own stage, after the whole BP) or layerwise (timeline.h); the agent computes the same
// numbers in both. Not modelled: the WUU's weight-buffer traffic and the array's weight reads
// sharing the buffer's ports.
//
// Host-visible registers (the PCIe bridge's address map):
//   kState       write obs_dim fp32: s_t for the next decision (a register; no work)
//   kAction      read act_dim fp32: π(s_t) + exploration noise (decision stage)
//   kRandom      read act_dim fp32: a uniform action (random start steps)
//   kTransition  write one packed transition, passed on to the HBM replay buffer
//   kTrain       write (any data): one training iteration
//   kFence       read 4 bytes: completes when every earlier request has been done

#include <tlm_utils/simple_initiator_socket.h>
#include <tlm_utils/simple_target_socket.h>
#include <array>
#include <cstdint>
#include <deque>
#include <exception>
#include <memory>
#include <systemc>
#include <unordered_set>
#include <vector>

#include "modules/costs.h"
#include "modules/kernel_clock.h"
#include "modules/params.h"
#include "modules/sequencer.h"
#include "modules/timeline.h"
#include "modules/tracer.h"
#include "modules/unit.h"
#include "modules/unit_protocol.h"
#include "modules/units.h"
#include "td3/program.h"

namespace td3sim::modules {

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
std::vector<TraceSignal> trace_values();  // in TraceValue's order, each in its module's scope
std::vector<std::string> trace_order();   // the modules in pipeline order, for the save file

class Controller : public sc_core::sc_module, private Observer {
 public:
  static constexpr uint64_t kState = 0x0000, kAction = 0x1000, kRandom = 0x2000,
                            kTransition = 0x3000, kTrain = 0x4000, kFence = 0x5000;

  tlm_utils::simple_target_socket<Controller> host{"host"};
  // One initiator socket per Unit, in its order, of the unit protocol (unit_protocol.h).
  sc_core::sc_vector<UnitInitiatorSocket<Controller>> units{"unit", kUnitCount};

  // `tracer` may be null; `parallel_heads`: the array is split by critic heads (Split::heads), so
  // the two heads' GEMMs run side by side (timeline.h).
  Controller(sc_core::sc_module_name name, td3::Datapath& datapath, const ClockDomain& clock,
             Tracer* tracer, bool parallel_heads = false, Flow flow = Flow::sequential,
             WeightUpdate weight_update = WeightUpdate::after_backprop);

  Flow flow() const { return sequencer_.flow(); }
  bool idle() const { return queue_.empty() && running_ == 0; }
  // What the controller does with each command, its stage cycles and its accounting.
  Sequencer& sequencer() { return sequencer_; }
  const Sequencer& sequencer() const { return sequencer_; }
  const std::array<uint64_t, td3::kStageCount>& stage_cycles() const {
    return sequencer_.stage_cycles();
  }

 private:
  struct Command {
    enum class Kind { decide, random, store, train, fence };
    explicit Command(Kind k) : kind(k) {}
    Kind kind;
    uint64_t id = 0;
    std::vector<float> data;         // decide: the state; store: the packed transition
    unsigned char* reply = nullptr;  // decide, random: where the action goes (the host waits)
    bool awaited = false;            // the host waits for it
    bool decision() const { return kind == Kind::decide || kind == Kind::random; }
  };

  // Host side (called in the host's thread).
  void b_transport(tlm::tlm_generic_payload& trans, sc_core::sc_time& delay);
  uint64_t post(Command c);
  void await(uint64_t id);

  // Controller side (its own thread).
  void serve();
  void execute(Command& c);
  void decide(Command& c, bool within_training);
  void complete(const Command& c);
  // At a stage boundary of a training iteration where the actor is settled: serves the first
  // queued decision when no train request is queued before it.
  void serve_decision_before(td3::Stage next);

  // A unit as the timeline sees it: each request becomes a transaction on the unit's socket.
  class Proxy : public Target {
   public:
    Proxy() = default;
    Proxy(Controller& c, Unit u) : c_(&c), u_(u) {}
    Status op(OpRequest& r, uint64_t& cycles) override { return c_->send(u_, r, cycles); }
    Status access(const Access& a, uint64_t& cycles) override { return c_->send(u_, a, cycles); }

   private:
    Controller* c_ = nullptr;
    Unit u_ = Unit::systolic_array;
  };
  Targets proxy_targets();
  // One transaction to unit `u`, starting `offset` cycles after the present; returns its status
  // and cycles (and traces the unit busy for them).
  Status send(Unit u, OpRequest& r, uint64_t& cycles);
  Status send(Unit u, const Access& a, uint64_t& cycles);
  // `op`: the op the payload carries, which the trace describes (a memory access: none).
  uint64_t transport(Unit u, tlm::tlm_generic_payload& p, uint64_t offset,
                     const OpRequest* op = nullptr);
  // Observer: the thread's local time moves on; the trace.
  void op_begins(OpCode code, uint64_t offset) override;
  void advanced(uint64_t cycles, int stage) override;
  void stage_begins(td3::Stage s) override;
  void stage_ends() override;
  void sync();                   // the kernel's time catches up with the local time
  sc_core::sc_time now() const;  // the kernel's time plus the local offset

  td3::Datapath& datapath_;
  KernelClock clock_;
  Tracer* tracer_;
  OpPayload op_;
  tlm::tlm_generic_payload memory_payload_;
  std::unique_ptr<OccupancyExtension> occupancy_ = std::make_unique<OccupancyExtension>();
  std::vector<float> state_;  // the kState register

  std::deque<Command> queue_;
  sc_core::sc_event arrived_, done_;
  uint64_t next_id_ = 1;
  std::unordered_set<uint64_t> finished_;  // awaited commands done, until their waiter sees them
  size_t running_ = 0;                     // commands taken from the queue, not yet complete
  std::exception_ptr error_;               // what stopped the controller's thread

  uint64_t local_ = 0;  // cycles the thread is ahead of the kernel
  std::array<Proxy, kUnitCount> proxies_;
  Sequencer sequencer_;
};

}  // namespace td3sim::modules
