#pragma once
// tracer: the trace of a window of iterations. The VCD is written by SystemC's own VCD writer, so
// it opens in GTKWave. Loosely-timed units never wait, so they cannot drive signals at the right
// time themselves. Instead the controller, the PCIe bridge and the top post what happened when
// (a unit busy from t0 to t1, a value from t on), and this module's thread replays those changes
// onto sc_signals at their times. Posted times are never earlier than the kernel's time, so the
// replay is exact.
//
// Each signal sits in the scope of its module (`SystemC.systolic_array.busy`,
// `SystemC.controller.phase`). On close() the tracer writes, beside the VCD `<stem>.vcd`:
//   <stem>.gtkw         a GTKWave save file: the signals grouped by module, in pipeline order,
//                       values in decimal, coded values by name, the view on the window
//   <stem>.<signal>.txt a translate filter per coded signal (phase, stage, op): "code name" lines
//   <stem>.json         the same window as Chrome/Perfetto trace events: one track per unit, one
//                       slice per busy interval, named by its op, with its stage, phase, shape
//                       and unit as arguments (ui.perfetto.dev, chrome://tracing)

#include <cstdint>
#include <memory>
#include <queue>
#include <string>
#include <systemc>
#include <vector>

#include "modules/params.h"

namespace td3sim::modules {

// A traced signal: its module (the VCD scope), its name there and, for a code, the name of each
// value (code 0, 1, ...), which the GTKWave filter and the trace events show.
struct TraceSignal {
  std::string scope;
  std::string name;
  std::vector<std::string> codes;
};

class Tracer : public sc_core::sc_module {
 public:
  // `units`: a busy bit each, `<unit>.busy`, in the order busy() numbers them; `values`: the
  // other signals (64-bit values), in the order value() numbers them. `order`: the scopes in the
  // order the save file shows them (scopes not in it follow).
  Tracer(sc_core::sc_module_name name, const std::string& path,
         const std::vector<std::string>& units, const std::vector<TraceSignal>& values,
         const std::vector<std::string>& order = {});
  ~Tracer() override;

  bool active() const { return active_; }
  void set_active(bool on) { active_ = on; }
  // Both times absolute; ignored while inactive. `shape`: what the unit works on, for the trace
  // events ("critic forward 256x17 * 17x256").
  void busy(int unit, const sc_core::sc_time& start, const sc_core::sc_time& end,
            const std::string& shape = "");
  void value(int signal, const sc_core::sc_time& at, uint64_t v);

  // Closes the VCD and writes the save file, the filters and the trace events; returns the paths
  // written, the VCD first. Once; the destructor closes an open VCD without the others.
  std::vector<std::string> close();
  // The window's first and last posted times, in ps (0, 0: nothing was traced).
  uint64_t window_start_ps() const { return window_start_; }
  uint64_t window_end_ps() const { return window_end_; }

 private:
  struct Change {
    sc_core::sc_time at;
    uint64_t seq;
    int signal;  // < units: a busy bit; else a value
    uint64_t value;
    bool operator>(const Change& o) const { return at != o.at ? at > o.at : seq > o.seq; }
  };
  struct Slice {
    int unit;
    uint64_t start_ps, end_ps, seq;
    std::string shape;
  };
  void post(const Change& c);
  void replay();
  void extend_window(const sc_core::sc_time& t);
  std::string write_save_file(const std::vector<std::string>& filters) const;
  std::string write_events() const;

  std::string stem_;  // the VCD's path without ".vcd"
  std::vector<std::string> units_;
  std::vector<TraceSignal> values_;
  std::vector<std::string> order_;
  sc_core::sc_trace_file* file_ = nullptr;
  std::vector<std::unique_ptr<sc_core::sc_signal<bool>>> busy_;
  std::vector<int> open_;  // per busy bit: its posted intervals under way (they may overlap)
  std::vector<std::unique_ptr<sc_core::sc_signal<uint64_t>>> signals_;
  std::priority_queue<Change, std::vector<Change>, std::greater<Change>> pending_;
  std::vector<Change> changes_;  // the window's value changes, as posted
  std::vector<Slice> slices_;    // the window's busy intervals, as posted
  sc_core::sc_event posted_;
  uint64_t seq_ = 0, window_start_ = 0, window_end_ = 0;
  bool active_ = false, traced_ = false;
};

}  // namespace td3sim::modules
