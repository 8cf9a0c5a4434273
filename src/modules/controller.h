#pragma once
// controller: the accelerator's sequencer (paper Fig. 3), an SC_THREAD fed by a queue of host
// commands (decide, store, train, fence) that arrive through its PCIe-facing target socket. For a
// decision or a training iteration it asks its Datapath (td3/program.h) for the command's program
// (the golden agent computes it and records its ops, or, timing only, the config gives them) and
// times that program: it sends each op's descriptor to the unit that owns it, over one initiator
// socket per unit (`units`, bound in a loop by the top): a GEMM to the systolic array with its
// operands' fp32→BFP conversion and buffer traffic, the loss to the loss unit, optimizer steps
// and the target update to the WUU, random numbers to the LFSR unit, the batch from HBM.
//
// Timing: an op streams through its units, so it takes as long as the slowest of them (array,
// converter, each buffer's ports); ops and stages follow one another. The thread keeps a local
// time offset (loosely timed) and waits it out at every stage boundary and at the end of every
// command, so the host, a second process, sees the accelerator's time.
//
// Flow (hw.flow):
//  - sequential (the paper's): every host request blocks until the controller has done it, so
//    host, PCIe and accelerator take turns;
//  - overlapped: a transition and a train request are posted (the host goes on at once), and a
//    decision request may be served at a stage boundary of the training iteration in progress
//    where td3::policy_settled says the actor has its final weights for the iteration. So the
//    host's MuJoCo step and the PCIe transfers of step t+1 run beside the training of step t
//    whenever that iteration leaves the actor alone (policy_delay − 1 of every policy_delay
//    iterations), and beside its target update otherwise. The agent computes a command whole
//    when the controller takes it, so it computes the same numbers, in the same order, in both
//    flows: the decision sees the actor it would see after the iteration.
//
// Weight update (hw.weight_update):
//  - after_backprop (the paper's Fig. 3): the WUU steps a network's parameters in its own stage,
//    after the whole BP;
//  - layerwise: BP makes a layer's weight gradient, then the delta below it, which reads that
//    layer's old weights for the last time; from then on the WUU may step that
//    layer, so it does, beside the rest of BP on the array, one layer after another in the order
//    BP frees them. The WU stage then waits only for what is left (the agent computes the same
//    numbers in both modes). Not modelled: the
//    WUU's weight-buffer traffic and the array's weight reads sharing the buffer's ports.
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

#include "modules/clock.h"
#include "modules/costs.h"
#include "modules/params.h"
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
std::vector<std::string> trace_values();

class Controller : public sc_core::sc_module, public Accounted {
 public:
  static constexpr uint64_t kState = 0x0000, kAction = 0x1000, kRandom = 0x2000,
                            kTransition = 0x3000, kTrain = 0x4000, kFence = 0x5000;

  tlm_utils::simple_target_socket<Controller> host{"host"};
  // One initiator socket per Unit, in its order, of the unit protocol (unit_protocol.h).
  sc_core::sc_vector<UnitInitiatorSocket<Controller>> units{"unit", kUnitCount};

  // `tracer` may be null;
  // `parallel_heads`: the array is split by critic heads (Split::heads), so the two heads' GEMMs
  // run side by side: each head's ops follow one another from the point where the heads fork,
  // and the next other op starts when the slower head is done.
  Controller(sc_core::sc_module_name name, td3::Datapath& datapath, const ClockDomain& clock,
             Tracer* tracer, bool parallel_heads = false, Flow flow = Flow::sequential,
             WeightUpdate weight_update = WeightUpdate::after_backprop);

  Flow flow() const { return flow_; }
  bool idle() const { return queue_.empty() && running_ == 0; }

  // Accelerator cycles spent in each stage since the start (or the restored checkpoint).
  const std::array<uint64_t, td3::kStageCount>& stage_cycles() const { return stage_cycles_; }
  void restore_stage_cycles(const std::array<uint64_t, td3::kStageCount>& c) { stage_cycles_ = c; }

  // Accounted: busy while a stage runs (the cycles of stage_cycles()); its FFs and LUTs; no
  // energy of its own (its sequencing is in the static power).
  Resources resources(const Costing& k) const override {
    return {k.resources.controller_ff, k.resources.controller_lut, 0, 0};
  }
  double energy_pj(const Counts&, const Costing&) const override { return 0.0; }
  UnitStats& stats() override { return stats_; }
  const UnitStats& stats() const override { return stats_; }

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
  void store(const Command& c);
  void train();
  void complete(const Command& c);
  // At a stage boundary of a training iteration: serves the first queued decision when no train
  // request is queued before it and the actor is settled for stage `next`.
  void serve_decision_before(td3::Stage next);

  // A command's program, op by op, each to its unit.
  void run(const td3::Program& program);
  void stage(td3::Stage s);
  void gemm(const td3::GemmOp& op);
  void loss(const td3::FpOp& op);
  void update(const td3::FpOp& op);
  void noise(const td3::NoiseOp& op);
  void sample(const td3::SampleOp& op);

  // One transaction to a unit, starting `offset` cycles into the current op; returns its cycles
  // (and traces the unit busy for them). send: the op payload, which the unit must accept.
  uint64_t transport(Unit u, tlm::tlm_generic_payload& p, uint64_t offset);
  uint64_t send(Unit u, uint64_t offset = 0);
  // A buffer access of `bytes` (null data: unit_protocol.h) and what it does to occupancy.
  uint64_t memory(Unit buffer, tlm::tlm_command command, int64_t bytes, uint64_t offset = 0,
                  const OccupancyExtension& occupancy = {});
  void occupy(Unit buffer, const OccupancyExtension& change);  // occupancy only, no time
  void advance(uint64_t cycles);  // the thread's local time, and its stage's, move on
  void sync();                    // the kernel's time catches up with the local time
  void begin_stage(td3::Stage s);
  void close_stage();
  void join_heads();  // the heads split: time moves on by the slower head's cycles
  // Layerwise weight update: hands stream `stream`'s open layer (see open_updates_) to the WUU;
  // flush_updates joins the heads and hands every open layer over (the streams move on).
  void issue_update(int stream);
  void flush_updates();
  // The buffer traffic of a WUU op, starting `offset` cycles into the current op; its cycles.
  uint64_t update_traffic(const td3::FpOp& f, uint64_t offset);
  sc_core::sc_time now() const;  // the kernel's time plus the local offset

  td3::Datapath& datapath_;
  ClockDomain clock_;
  Tracer* tracer_;
  bool parallel_heads_;
  Flow flow_;
  WeightUpdate weight_update_;
  OpPayload op_;
  tlm::tlm_generic_payload memory_payload_;
  std::unique_ptr<OccupancyExtension> occupancy_ = std::make_unique<OccupancyExtension>();
  std::vector<float> state_;  // the kState register
  std::array<uint64_t, td3::kStageCount> stage_cycles_{};
  UnitStats stats_;

  std::deque<Command> queue_;
  sc_core::sc_event arrived_, done_;
  uint64_t next_id_ = 1;
  std::unordered_set<uint64_t> finished_;  // awaited commands done, until their waiter sees them
  size_t running_ = 0;                     // commands taken from the queue, not yet complete
  std::exception_ptr error_;               // what stopped the controller's thread

  uint64_t local_ = 0;  // cycles the thread is ahead of the kernel
  int current_stage_ = -1;
  bool training_ = false, updates_actor_ = false, serving_decision_ = false;
  // Intermediate-buffer bytes that die at the end of each stage (td3::results_die_after).
  std::array<int64_t, td3::kStageCount> dying_{};
  std::array<uint64_t, 2> head_cycles_{};  // cycles of each head since the fork

  // Layerwise weight update. A stream is the ops that follow one another: index 0 for all ops,
  // or, with the heads split, 1 + the head for a head's GEMMs beside the other's. A stream's open
  // layer is the last one whose weight gradient it made, until the delta that reads its weights
  // has run (or the stream moves on without one); then the WUU gets it.
  struct OpenUpdate {
    bool open = false;
    td3::Net net = td3::Net::actor;
    int64_t rows = 0, cols = 0;  // the gradient's active shape (weights rows × cols, cols biases)
    uint64_t ready = 0;          // the cycle from which the WUU may step it
  };
  std::array<OpenUpdate, 3> open_updates_{};
  uint64_t cycle_ = 0;     // cycles advanced since the start: the controller's own clock
  uint64_t wuu_free_ = 0;  // the cycle at which the WUU is done with the layers it was given
  std::array<int64_t, td3::kNetCount> issued_{};  // parameters of each net given to it so far
};

}  // namespace td3sim::modules
