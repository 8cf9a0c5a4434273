#pragma once
// td3lite_top: the TD3lite accelerator built from a config (paper Fig. 4), with the host's PCIe
// bridge in front of it:
//
//   host thread ─ pcie_bridge ─> controller ─┬─> systolic_array
//                                            ├─> fp_bfp_converter
//                                            ├─> loss_unit, wuu
//                                            ├─> lfsr_noise
//                                            ├─> hbm_replay_buffer
//                                            └─> weight_buffer, intermediate_buffer,
//                                                gradient_buffer
//
// Two processes run: the host's SC_THREAD (run()), whose loop (env_bridge/host_loop.h) steps
// MuJoCo and calls decide / store / train through this top's AgentPort, each a PCIe
// transaction, and the controller's SC_THREAD, which serves them. The host runs ahead of the
// kernel by its own step time and annotates that offset on its next transaction (sync()).
// Each full iteration's time is measured on the kernel's clock (elapsed) and split into busy
// time by phase (host, PCIe and the controller's stages): in the sequential flow the phases
// follow one another and sum to the elapsed time; in the overlapped flow they overlap, and FIPS
// comes from the elapsed time.

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <systemc>
#include <vector>

#include "config/config.h"
#include "env_bridge/host_loop.h"
#include "env_bridge/pcie_bridge.h"
#include "modules/bram_buffer.h"
#include "modules/controller.h"
#include "modules/fp_bfp_converter.h"
#include "modules/fp_unit.h"
#include "modules/hbm_replay_buffer.h"
#include "modules/lfsr_noise.h"
#include "modules/systolic_array.h"
#include "modules/tracer.h"
#include "modules/unit_module.h"

namespace td3sim {

// Time of one or more full iterations, by phase. Accelerator stages in cycles of its clock,
// the host and the link in picoseconds.
struct IterationTime {
  std::array<uint64_t, td3::kStageCount> stage_cycles{};
  uint64_t host_ps = 0, pcie_ps = 0;
  uint64_t elapsed_ps = 0;  // on the kernel's clock, from the end of the previous iteration

  uint64_t accelerator_cycles() const;
  // The busy time of every phase, summed (the elapsed time when the phases do not overlap,
  // computed at the exact clock frequency).
  double busy_seconds(const modules::ClockDomain& clock) const;
  double elapsed_seconds() const { return static_cast<double>(elapsed_ps) * 1e-12; }
  // Cycles by reporting phase: host, pcie, then td3::Phase (host and PCIe converted at the
  // accelerator clock, so every phase is in one unit).
  std::vector<std::pair<std::string, double>> phase_cycles(const modules::ClockDomain& clock) const;
  static std::vector<std::string> phase_names();  // the order of phase_cycles
  IterationTime& operator+=(const IterationTime& o);
};

// "the design does not fit the <device>: lut 319% of its capacity" for the accelerator's
// resources (its report's "resources") when they do not fit; "" when they do.
std::string design_misfit(const nlohmann::json& resources);

class Td3liteTop : public sc_core::sc_module, public env::AgentPort {
 public:
  // `datapath`: what the accelerator computes (the golden agent, or nothing: timing only);
  // `trace_path`: where the VCD goes when config.trace.enabled.
  Td3liteTop(sc_core::sc_module_name name, const Config& config, td3::Datapath& datapath,
             const std::string& trace_path);

  // Runs `body` as the host thread and returns when it is done (rethrowing what it threw).
  // One call per process: SystemC elaborates once.
  void run(const std::function<void()>& body);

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

  // The seconds an IterationTime counts for in this flow: the busy sum (sequential) or the
  // elapsed time (overlapped).
  double seconds(const IterationTime& t) const;
  const modules::ClockDomain& clock() const { return clock_; }
  // The overlapped flow: training may still run when the host's calls return (until a fence).
  bool overlapped() const { return controller_.flow() == modules::Flow::overlapped; }

  const IterationTime& training_total() const { return training_total_; }
  int64_t training_iterations() const { return training_iterations_; }
  const IterationTime& last_iteration() const { return last_; }
  // summary.json's accelerator part: FIPS, time by phase and by unit, utilisation, traffic.
  nlohmann::json report() const;
  // Counters for checkpoints, and their restore on --resume.
  nlohmann::json save() const;
  void restore(const nlohmann::json& j);

  double fips() const;
  // FF, LUT, BRAM36 and DSP per module, the shell, the total and the device's capacity.
  nlohmann::json resources() const;

  // Static plus each module's energy per action × its actions in the training iterations over
  // their simulated time (the window of fips(); random start steps are outside it), in W, and
  // FIPS per W.
  nlohmann::json power() const;
  // The format of the array's PEs: the widest of the three GEMMs' (fp32 if any is fp32).
  numerics::NumberFormat pe_format() const;

 private:
  void sync();
  modules::Costing costing() const;

  Config config_;
  td3::Datapath& datapath_;
  modules::ClockDomain clock_;
  std::unique_ptr<modules::Tracer> tracer_;
  modules::Controller controller_;
  // The units, by modules::Unit (units.h): each one's model, built from the config by make_unit,
  // and the SystemC module around it that the controller's socket binds to.
  std::array<std::unique_ptr<modules::UnitModel>, modules::kUnitCount> units_;
  std::array<std::unique_ptr<modules::UnitModule>, modules::kUnitCount> modules_;
  std::unique_ptr<modules::UnitModel> make_unit(modules::Unit u);
  template <class U>
  U& unit(modules::Unit u) const {
    return static_cast<U&>(*units_[static_cast<size_t>(modules::index(u))]);
  }
  env::PcieBridge pcie_;

  sc_core::sc_time local_;  // how far the host's thread is ahead of the kernel
  std::function<void()> body_;
  std::exception_ptr error_;
  sc_core::sc_time body_end_;  // the kernel's time when the host's loop ended
  void host_thread();

  // The counters at the end of the previous iteration (or fence): each iteration counts what
  // happened since.
  sc_core::sc_time host_now() const;  // the kernel's time plus the host's local offset
  IterationTime since_mark();         // the time since the mark; moves the mark
  void add_actions_since_mark(bool training);
  std::array<uint64_t, td3::kStageCount> stages_at_mark_{};
  uint64_t pcie_at_mark_ = 0, host_ps_ = 0, host_at_mark_ = 0;
  sc_core::sc_time time_at_mark_;
  bool trained_ = false, last_trained_ = false;
  bool posted_ = false;  // a store or train was posted since the last fence
  // Everything that counts, by name: the units (modules::Unit's order), the PCIe bridge and the
  // controller; the one list that the report, the resources, the power and checkpoints are built
  // from.
  struct Entry {
    std::string name;
    modules::Accounted* unit;
  };
  std::vector<Entry> accounted_;
  size_t accounted_index(const std::string& name) const;
  // Each unit's counts at the mark, and summed over the training iterations (the window of FIPS
  // and power; the random start steps are not in it).
  std::vector<modules::Counts> counts_at_mark_, training_counts_;
  IterationTime last_, training_total_, all_total_;
  int64_t training_iterations_ = 0, all_iterations_ = 0;
};

}  // namespace td3sim
