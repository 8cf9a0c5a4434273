#pragma once
// accelerator: TD3lite as plain C++ (no SystemC): one model per entry of the unit table
// (modules/units.h) built from a config, the PCIe link, and the accounting both drivers share.
// A driver builds the controller's Sequencer over these units and attaches it:
//  - the SystemC top (top/td3lite_top.h) reaches the models through TLM sockets and shells;
//  - the plain engine (engine.h) calls them directly and keeps the host's time itself.
// The driver tells the accelerator where each full iteration ends (end_iteration) and where a
// fence completes, in its own time (picoseconds since the start); the controller tells it where
// each command begins and ends (modules::CommandObserver). Each full iteration's record joins
// its host side (host and PCIe time, the elapsed time on the host's side) with the stage cycles
// and unit actions of its own commands, wherever they ran; complete records are committed in
// order into the training totals and into the steady window of FIPS and power (whole policy
// periods, each iteration after a drained pipeline left out). Its report is summary.json's
// accelerator part: FIPS, time by phase and by unit, utilisation, buffers, HBM, resources and
// power, all built from one list of accounted parts found by name.

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "config/config.h"
#include "env_bridge/pcie_link.h"
#include "modules/clock.h"
#include "modules/sequencer.h"
#include "modules/unit_model.h"
#include "modules/units.h"
#include "td3/program.h"

namespace td3sim {

// Time of one or more full iterations, by phase. Accelerator stages in cycles of its clock,
// the host and the link in picoseconds.
struct IterationTime {
  std::array<uint64_t, td3::kStageCount> stage_cycles{};
  uint64_t host_ps = 0, pcie_ps = 0;
  uint64_t elapsed_ps = 0;  // in the driver's time, from the end of the previous iteration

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

// One full iteration (a host step and the controller's commands for it), once all of it is done:
// the host's side (host and PCIe time, and the elapsed time from the end of the previous
// iteration on the host's side) and the work of its own commands: its decision, its store and
// its training iteration, wherever they ran. In the overlapped flow the training of step t runs
// during the host's step t + 1, so the two complete apart; a record joins them by the step.
struct StepRecord {
  int64_t step = 0;            // the iteration's index in the run (0-based)
  int64_t training_index = 0;  // 1-based among the training iterations; 0: it did not train
  IterationTime time;
};

class Accelerator : private modules::CommandObserver {
 public:
  // `datapath`: what the accelerator computes (the golden agent, or nothing: timing only). The
  // weight buffer holds every network and the optimizer's state of the trained ones.
  Accelerator(const Config& config, td3::Datapath& datapath);

  const Config& config() const { return config_; }
  const modules::ClockDomain& clock() const { return clock_; }
  bool overlapped() const { return config_.hw.flow == modules::Flow::overlapped; }
  modules::UnitModel& unit(modules::Unit u) { return *units_[static_cast<size_t>(index(u))]; }
  template <class U>
  U& unit(modules::Unit u) const {
    return static_cast<U&>(*units_[static_cast<size_t>(index(u))]);
  }
  env::PcieLink& pcie() { return pcie_; }
  // The driver's controller: accounted as `controller`; its commands' stage cycles and actions
  // are the iterations' accelerator time and work. Called once, before the first iteration.
  void attach(modules::Sequencer& controller);
  // Keep each completed iteration's record for take_records() (cycles.csv's rows).
  void keep_records(bool keep) { keep_records_ = keep; }
  std::vector<StepRecord> take_records();

  // The host's side, in the driver's time. A MuJoCo step that took `measured_seconds` here: its
  // modelled picoseconds (hw.host.step_time: env.host_step_us, or the measured time), counted.
  // The host's end of a full iteration (`trained`: it trained; once its commands are done too,
  // its time and actions count for the training totals, and for FIPS and power when it completes
  // a policy period of the steady state); a fence completed (the controller is idle; its time
  // joins the last iteration's totals; in the overlapped flow the period in progress is dropped,
  // and so is the iteration after it, which refills the pipeline); the driver's end (the
  // report's kernel_seconds).
  uint64_t host_step(double measured_seconds);
  void end_iteration(bool trained, uint64_t now_ps);
  void fence(uint64_t now_ps);
  void finish(uint64_t now_ps) { end_ps_ = now_ps; }

  // The seconds an IterationTime counts for in this flow: the busy sum (sequential) or the
  // elapsed time (overlapped).
  double seconds(const IterationTime& t) const;
  const IterationTime& training_total() const { return training_.time; }
  int64_t training_iterations() const { return training_.iterations; }
  // The host's side of the last iteration that ended (host, PCIe and elapsed time).
  const IterationTime& last_iteration() const { return last_; }
  // Training iterations per second in the steady state (fips_window()), or over every training
  // iteration while fewer than one steady period has passed.
  double fips() const;
  // FIPS and power's window: training iterations in whole policy periods (td3.policy_delay
  // iterations, one actor step each), leaving out the first training iteration after the start
  // and after every fence (in the overlapped flow it refills the pipeline the fence drained) and
  // the fences' own time (the drain). Every such period takes the same time and actions, so FIPS
  // and power do not move with the number of iterations once it holds one period.
  struct Window {
    IterationTime time;
    int64_t iterations = 0;
    std::vector<modules::Counts> counts;  // by accounted part
    void add(const IterationTime& t, const std::vector<modules::Counts>& counts);
  };
  // The steady window, or, while it is empty, every training iteration's (steady() says which).
  const Window& fips_window() const { return steady() ? steady_ : training_; }
  bool steady() const { return steady_.iterations > 0; }
  // summary.json's accelerator part: FIPS, time by phase and by unit, utilisation, traffic, and
  // (`gemms`) the GEMM table and the wait counters, which cost as much to build as the rest and
  // which the DSE, reading none of them, leaves out.
  enum class Gemms { included, left_out };
  nlohmann::json report(Gemms gemms = Gemms::included) const;
  // FF, LUT, BRAM36 and DSP per module, the shell, the total and the device's capacity.
  nlohmann::json resources() const;
  // The design's timing closure at its requested clock (hw.clock_mhz), from its resources and its
  // PEs' combinational path (modules/timing_closure.h). Its achieved clock is the one the design
  // runs at once implemented (implemented() in engine.h).
  modules::Closure closure() const;
  // Static plus each module's energy per action × its actions in the training iterations over
  // their time (the window of fips(); random start steps are outside it), in W, and FIPS per W.
  nlohmann::json power() const;
  // The format of the array's PEs: the widest of the three GEMMs' (fp32 if any is fp32).
  numerics::NumberFormat pe_format() const;
  // Counters for checkpoints, and their restore on --resume (the next iteration starts at
  // `now_ps`).
  nlohmann::json save() const;
  void restore(const nlohmann::json& j, uint64_t now_ps);

 private:
  std::unique_ptr<modules::UnitModel> make_unit(modules::Unit u, td3::Datapath& datapath) const;
  modules::Costing costing() const;
  // Each unit's resources, then the shell's: the parts resources() and closure() add up.
  std::vector<std::pair<std::string, modules::Resources>> resource_parts() const;
  // The host's side since the mark (host, PCIe, elapsed time; the link's actions); moves it.
  IterationTime since_mark(uint64_t now_ps);
  modules::Counts link_actions_since_mark();
  // Every part's counters now (zeros for the link, which counts on the host's side).
  void counts_now(std::vector<modules::Counts>& now) const;
  void command_begins(modules::Command c) override;
  void command_ends(modules::Command c) override;
  // Commits the iterations at the front whose every part is done, in order.
  void commit_completed();
  void commit(StepRecord record, bool trained, const std::vector<modules::Counts>& counts,
              const std::vector<modules::GemmTiming>& gemms);
  void reset_period();
  nlohmann::json save_window(const Window& w) const;
  Window restore_window(const nlohmann::json& j) const;
  size_t accounted_index(const std::string& name) const;

  Config config_;
  modules::ClockDomain clock_;
  std::array<std::unique_ptr<modules::UnitModel>, modules::kUnitCount> units_;
  env::PcieLink pcie_;
  modules::Sequencer* controller_ = nullptr;

  // Everything that counts, by name: the units (modules::Unit's order), the PCIe link and the
  // controller; the one list that the report, the resources, the power and checkpoints are built
  // from.
  struct Entry {
    std::string name;
    modules::Accounted* unit;
  };
  std::vector<Entry> accounted_;
  // The host's side at the end of the previous iteration (or fence): each iteration's host side
  // is what happened since (the link's time and actions, the host's time).
  uint64_t pcie_at_mark_ = 0, host_ps_ = 0, host_at_mark_ = 0, time_at_mark_ = 0, end_ps_ = 0;
  bool last_trained_ = false;
  modules::Counts link_at_mark_{};
  IterationTime last_, all_total_;
  size_t link_index_ = 0;  // the PCIe link's place in accounted_: counted on the host's side
  // Iterations not yet committed, by step from the oldest; the commands in progress (a decision
  // may run inside a training iteration), each with the counters at its start and what the
  // commands inside it did.
  struct Pending {
    StepRecord record;
    std::vector<modules::Counts> counts;
    std::vector<modules::GemmTiming> gemms;
    bool host_done = false, trained = false, stored = false, train_done = false;
  };
  std::vector<Pending> pending_, spare_;  // in flight, oldest first; reusable
  Pending& pending(int64_t step);
  struct Open {
    modules::Command command;
    int64_t step;
    std::vector<modules::Counts> at, inner;
    std::array<uint64_t, td3::kStageCount> stages_at{}, inner_stages{};
  };
  std::vector<Open> open_;  // the first open_depth_ are open, innermost last
  size_t open_depth_ = 0;
  std::vector<const modules::Counts*> live_counts_;  // each part's counters (null: the link)
  int64_t next_step_ = 0, stored_step_ = -1;
  bool keep_records_ = false;
  std::vector<StepRecord> records_;
  int64_t all_iterations_ = 0;
  // Every training iteration (fences' time included); the steady state's complete periods; the
  // period in progress; whether the next training iteration refills a drained pipeline.
  Window training_, steady_, period_;
  bool refilling_ = true;

  // The training iterations' GEMMs, one row per distinct GEMM (stage, net, kind, shape, head) in
  // the order first seen, and the cycles each unit waited in them for the bounding unit.
  struct GemmRow {
    modules::GemmTiming first;  // its op and stage
    uint64_t count = 0, cycles = 0;
    int64_t bytes = 0;
    std::array<uint64_t, modules::kUnitCount> unit_cycles{}, bound{};
  };
  std::vector<GemmRow> gemm_rows_;
  std::map<std::array<int64_t, 7>, size_t> gemm_index_;
  std::array<std::array<uint64_t, modules::kUnitCount>, modules::kUnitCount> waits_{};
  void gemm_timed(const modules::GemmTiming& t) override;
  void add_gemm(const modules::GemmTiming& t, uint64_t count, uint64_t cycles, int64_t bytes,
                const std::array<uint64_t, modules::kUnitCount>& unit_cycles,
                const std::array<uint64_t, modules::kUnitCount>& bound);
  nlohmann::json gemm_report() const;
  nlohmann::json wait_report() const;
};

}  // namespace td3sim
