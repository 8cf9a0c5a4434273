#pragma once
// tracer: the VCD trace of a window of iterations (SystemC's own VCD writer, so the file opens
// in GTKWave). Loosely-timed units never wait, so they cannot drive signals at the right time
// themselves; instead the controller and the PCIe bridge post what happened when (a unit busy
// from t0 to t1, a value from t on), and this module's thread replays those changes onto
// sc_signals at their times. Posted times are never earlier than the kernel's time, so the
// replay is exact. Signals: one busy bit per unit, the current phase, stage and op codes, bytes
// in flight on HBM and PCIe, and the occupancy in bytes of each buffer.

#include <cstdint>
#include <memory>
#include <queue>
#include <string>
#include <systemc>
#include <vector>

#include "modules/params.h"

namespace td3sim::modules {

class Tracer : public sc_core::sc_module {
 public:
  // `units`: the busy bits; `values`: the other signals (64-bit values).
  Tracer(sc_core::sc_module_name name, const std::string& path,
         const std::vector<std::string>& units, const std::vector<std::string>& values);
  ~Tracer() override;

  bool active() const { return active_; }
  void set_active(bool on) { active_ = on; }
  // Both times absolute; ignored while inactive.
  void busy(int unit, const sc_core::sc_time& start, const sc_core::sc_time& end);
  void value(int signal, const sc_core::sc_time& at, uint64_t v);

 private:
  struct Change {
    sc_core::sc_time at;
    uint64_t seq;
    int signal;  // < units: a busy bit; else a value
    uint64_t value;
    bool operator>(const Change& o) const { return at != o.at ? at > o.at : seq > o.seq; }
  };
  void post(const Change& c);
  void replay();

  sc_core::sc_trace_file* file_ = nullptr;
  std::vector<std::unique_ptr<sc_core::sc_signal<bool>>> busy_;
  std::vector<std::unique_ptr<sc_core::sc_signal<uint64_t>>> values_;
  std::priority_queue<Change, std::vector<Change>, std::greater<Change>> pending_;
  sc_core::sc_event posted_;
  uint64_t seq_ = 0;
  bool active_ = false;
};

}  // namespace td3sim::modules
