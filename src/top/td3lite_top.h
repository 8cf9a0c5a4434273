#pragma once
// td3lite_top: the TD3lite accelerator in SystemC, built from a config (paper Fig. 4), with the
// host's PCIe bridge in front of it:
//
//   host thread ─ pcie_bridge ─> controller ─┬─> systolic_array
//                                            ├─> fp_bfp_converter
//                                            ├─> loss_unit, wuu
//                                            ├─> lfsr_noise
//                                            ├─> hbm_replay_buffer
//                                            └─> weight_buffer, intermediate_buffer,
//                                                gradient_buffer
//
// The units' models, the link's and the accounting are the plain Accelerator's
// (accelerator/accelerator.h); the top elaborates around them: a UnitModule shell per unit, bound
// in a loop to the controller's sockets, the controller over its Sequencer, the PCIe bridge over
// the link, the tracer. Two processes run: the host's SC_THREAD (run()), whose loop
// (env_bridge/host_loop.h) steps MuJoCo and calls decide / store / train through this top's
// AgentPort, each a PCIe transaction, and the controller's SC_THREAD, which serves them. The host
// runs ahead of the kernel by its own step time and annotates that offset on its next
// transaction (sync()). Each full iteration's time is measured on the kernel's clock and split by
// the Accelerator into busy time by phase: in the sequential flow the phases follow one another
// and sum to the elapsed time; in the overlapped flow they overlap, and FIPS comes from the
// elapsed time.

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <systemc>
#include <vector>

#include "accelerator/accelerator.h"
#include "config/config.h"
#include "env_bridge/host_loop.h"
#include "env_bridge/pcie_bridge.h"
#include "modules/controller.h"
#include "modules/kernel_clock.h"
#include "modules/tracer.h"
#include "modules/unit_module.h"

namespace td3sim {

class Td3liteTop : public sc_core::sc_module, public env::AgentPort {
 public:
  // `datapath`: what the accelerator computes (the golden agent, or nothing: timing only);
  // `trace_path`: where the VCD goes when config.trace.enabled.
  Td3liteTop(sc_core::sc_module_name name, const Config& config, td3::Datapath& datapath,
             const std::string& trace_path);

  // Runs `body` as the host thread and returns when it is done (rethrowing what it threw).
  // One call per process: SystemC elaborates once. With a trace, it closes the trace then and
  // writes its save file, filters and trace events (modules/tracer.h).
  void run(const std::function<void()>& body);
  // The trace's files, the VCD first; empty without a trace (or before run() returns).
  const std::vector<std::string>& trace_files() const { return trace_files_; }

  // env::AgentPort: the host's side of one full iteration, in order (step: its index). Each
  // iteration's time runs from the end of the previous one; end_iteration adds it to the totals
  // (the training totals for a training iteration); fence waits for the controller (a PCIe read
  // in the overlapped flow; nothing to wait for in the sequential one) and adds the time to the
  // last iteration's totals.
  void begin_iteration(int64_t step) override;
  std::vector<float> decide(const std::vector<float>& obs, bool random) override;
  void host_step(double measured_seconds) override;
  void store(const std::vector<float>& s, const std::vector<float>& a, float r,
             const std::vector<float>& s2, bool terminated) override;
  void train() override;
  void end_iteration() override;
  void fence() override;

  // The accelerator's models and accounting (accelerator/accelerator.h).
  const Accelerator& accelerator() const { return accelerator_; }
  double seconds(const IterationTime& t) const { return accelerator_.seconds(t); }
  const modules::ClockDomain& clock() const { return accelerator_.clock(); }
  // The overlapped flow: training may still run when the host's calls return (until a fence).
  bool overlapped() const { return accelerator_.overlapped(); }
  int64_t training_iterations() const { return accelerator_.training_iterations(); }
  // Each completed iteration's record, kept once keep_records(true) (accelerator.h).
  void keep_records(bool keep) { accelerator_.keep_records(keep); }
  std::vector<StepRecord> take_records() { return accelerator_.take_records(); }
  nlohmann::json report() const { return accelerator_.report(); }
  // hierarchy.json: the elaborated module tree (each object's name, kind and children; each
  // module's effective parameters, from the config), the socket bindings and the kernel.
  nlohmann::json hierarchy() const;
  nlohmann::json resources() const { return accelerator_.resources(); }
  nlohmann::json save() const { return accelerator_.save(); }
  void restore(const nlohmann::json& j) { accelerator_.restore(j, host_now().value()); }

 private:
  void sync();
  sc_core::sc_time host_now() const;  // the kernel's time plus the host's local offset
  void host_thread();

  Config config_;
  td3::Datapath& datapath_;
  Accelerator accelerator_;
  modules::KernelClock clock_;
  std::unique_ptr<modules::Tracer> tracer_;
  std::vector<std::string> trace_files_;
  modules::Controller controller_;
  std::vector<std::pair<std::string, std::string>> bindings_;  // initiator socket, target socket
  // The SystemC shell of each unit's model, by modules::Unit (units.h).
  std::array<std::unique_ptr<modules::UnitModule>, modules::kUnitCount> modules_;
  env::PcieBridge pcie_;

  sc_core::sc_time local_;  // how far the host's thread is ahead of the kernel
  std::function<void()> body_;
  std::exception_ptr error_;
  bool trained_ = false;
  bool posted_ = false;  // a store or train was posted since the last fence
};

}  // namespace td3sim
