#pragma once
// engine: the plain driver of the accelerator (no SystemC kernel, no processes). It times the
// host's commands with the same Sequencer, timeline and unit models as the SystemC top
// (top/td3lite_top.h), the timeline calling the models directly, and keeps the host's and the
// controller's time itself, in picoseconds since the start. The rules are the SystemC model's,
// written as arithmetic:
//  - a write crosses the link (pcie_link.h) before the accelerator acts on it, a read's data
//    after the accelerator produced them; the host's MuJoCo step is the Accelerator's;
//  - the controller takes commands in the order they arrive, each when it arrives or when the
//    one before it is done, whichever is later;
//  - sequential flow: every request blocks, so the host waits for each command's end;
//  - overlapped flow: stores and train requests are posted (the host goes on at once); a
//    decision requested while an iteration trains is served at the first stage boundary where
//    the actor is settled (td3::policy_settled) and that the request has reached (its arrival at
//    or before the boundary's time), else when the iteration is done; a fence waits for all.
// So the engine gives the SystemC model's cycles, FIPS, resources and power exactly
// (tests/cli/engine_test.cc), at a fraction of its cost: the design-space exploration's engine.
// It keeps no VCD trace (that needs the kernel's time) and no per-iteration split of an
// overlapped iteration's stages (it times a posted iteration when the next request arrives, so
// its cycles join the iteration in which the host sees them); totals over the training window
// are the SystemC model's.

#include <cstdint>
#include <deque>
#include <nlohmann/json.hpp>
#include <vector>

#include "accelerator/accelerator.h"
#include "config/config.h"
#include "env_bridge/host_loop.h"
#include "modules/sequencer.h"
#include "td3/program.h"

namespace td3sim {

class Engine : public env::AgentPort {
 public:
  Engine(const Config& config, td3::Datapath& datapath);

  // env::AgentPort: the host's side of one full iteration, as in Td3liteTop.
  void begin_iteration(int64_t step) override;
  std::vector<float> decide(const std::vector<float>& obs, bool random) override;
  void host_step(double measured_seconds) override;
  void store(const std::vector<float>& s, const std::vector<float>& a, float r,
             const std::vector<float>& s2, bool terminated) override;
  void train() override;
  void end_iteration() override;
  void fence() override;
  // The host's loop is done: its time is the report's kernel_seconds.
  void finish() { accelerator_.finish(host_ps_); }

  const Accelerator& accelerator() const { return accelerator_; }
  uint64_t now_ps() const { return host_ps_; }  // the host's time

 private:
  struct Posted {  // a store or a train request on its way, and when it arrives
    bool train = false;
    uint64_t arrival_ps = 0;
    std::vector<float> transition;
  };
  // The controller's time: the end of the work it has been given.
  uint64_t controller_ps() const;
  // The controller takes a command that arrives at `arrival_ps`: it starts then, or when it is
  // done with the one before.
  void take(uint64_t arrival_ps);
  // The posted commands up to a decision that arrives at `arrival_ps` (null state: a fence).
  void run_posted(const std::vector<float>* state, bool random, std::vector<float>* action,
                  uint64_t arrival_ps, bool& served);

  Accelerator accelerator_;
  modules::Sequencer sequencer_;  // its timeline sends each request to the unit's model
  uint64_t host_ps_ = 0;
  uint64_t reply_ps_ = 0;  // when the last decision's action was ready
  // The controller's time is base_ps_ at sequencer cycle base_cycles_, and runs on from there.
  uint64_t base_ps_ = 0, base_cycles_ = 0;
  std::deque<Posted> posted_;
  bool trained_ = false, unfenced_ = false;
};

// The timing-only estimate, through the plain engine, in process: `fill` random steps and then
// `iterations` training iterations of the programs the config gives (td3/program.h), the host
// charging env.host_step_us per step (no MuJoCo, no training math, no SystemC). It is `td3sim
// estimate --timing-only --engine plain`'s report, which equals the full model's
// (tests/cli/engine_test.cc, tests/cli/timing_only_test.cc); the design-space exploration
// evaluates its points with it. The design runs at the clock it closes at: timed at its requested
// clock first, and again at its achieved one when it does not close there (resources do not
// depend on the clock). ConfigError when the config asks for a measured host step. The DSE
// leaves the report's GEMM table out (Accelerator::report).
nlohmann::json timing_estimate(const Config& config, int64_t fill, int64_t iterations,
                               Accelerator::Gemms gemms = Accelerator::Gemms::included);

// The config of the design as Vitis would build it: hw.achieved_mhz set to the clock it closes at
// (modules/timing_closure.h), from the resources a short timing-only run (a batch of random steps
// and two policy-delay periods of training) sizes. What `estimate` and `run` time.
Config implemented(const Config& config);

// Throws ConfigError (naming `what`) when `config` cannot be timed without the model: its host
// step is to be measured (hw.host.step_time: measured).
void check_timing_only(const Config& config, const std::string& what);

}  // namespace td3sim
