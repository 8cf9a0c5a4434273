#include "modules/tracer.h"

#include <filesystem>
#include <stdexcept>

namespace td3sim::modules {

using sc_core::sc_time;

Tracer::Tracer(sc_core::sc_module_name name, const std::string& path,
               const std::vector<std::string>& units, const std::vector<std::string>& values)
    : sc_module(name) {
  std::filesystem::path p(path);
  if (p.has_parent_path()) std::filesystem::create_directories(p.parent_path());
  // SystemC appends ".vcd" itself.
  const std::string stem = p.extension() == ".vcd" ? p.replace_extension().string() : path;
  file_ = sc_core::sc_create_vcd_trace_file(stem.c_str());
  if (!file_) throw std::runtime_error("trace: cannot create '" + path + "'");
  file_->set_time_unit(1, sc_core::SC_PS);
  for (const std::string& u : units) {
    busy_.push_back(std::make_unique<sc_core::sc_signal<bool>>((u + "_busy").c_str()));
    sc_core::sc_trace(file_, *busy_.back(), u + "_busy");
  }
  for (const std::string& v : values) {
    values_.push_back(std::make_unique<sc_core::sc_signal<uint64_t>>(v.c_str()));
    sc_core::sc_trace(file_, *values_.back(), v);
  }
  SC_HAS_PROCESS(Tracer);
  SC_THREAD(replay);
}

Tracer::~Tracer() {
  if (file_) sc_core::sc_close_vcd_trace_file(file_);
}

void Tracer::busy(int unit, const sc_time& start, const sc_time& end) {
  if (!active_) return;
  post({start, 0, unit, 1});
  post({end, 0, unit, 0});
}

void Tracer::value(int signal, const sc_time& at, uint64_t v) {
  if (!active_) return;
  post({at, 0, static_cast<int>(busy_.size()) + signal, v});
}

void Tracer::post(const Change& c) {
  Change numbered = c;
  numbered.seq = seq_++;
  pending_.push(numbered);
  posted_.notify(sc_core::SC_ZERO_TIME);
}

void Tracer::replay() {
  for (;;) {
    while (pending_.empty()) wait(posted_);
    const Change c = pending_.top();
    if (c.at > sc_core::sc_time_stamp()) {
      wait(c.at - sc_core::sc_time_stamp(), posted_);  // or until something new is posted
      continue;                                        // which may be earlier
    }
    pending_.pop();
    const int units = static_cast<int>(busy_.size());
    if (c.signal < units) {
      busy_[c.signal]->write(c.value != 0);
    } else {
      values_[c.signal - units]->write(c.value);
    }
  }
}

}  // namespace td3sim::modules
