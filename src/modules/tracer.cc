#include "modules/tracer.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <stdexcept>

namespace td3sim::modules {

namespace fs = std::filesystem;
using sc_core::sc_time;

namespace {

void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  if (!out) throw std::runtime_error("trace: cannot write '" + path + "'");
}

// GTKWave's trace flags (its save files' "@" lines).
constexpr unsigned kDecimal = 0x4, kBinary = 0x8, kRightJustify = 0x20, kBlank = 0x200,
                   kFilterFile = 0x2000, kGroupBegin = 0x800000, kGroupEnd = 0x1000000;

// A save file's line of trace flags, in GTKWave's hexadecimal.
std::string flags_line(unsigned flags) {
  char line[32];
  std::snprintf(line, sizeof line, "@%x\n", flags);
  return line;
}

// GTKWave draws 2^-zoom time units per pixel: the zoom at which `ps` fill `pixels`.
double zoom_for(uint64_t ps, double pixels) {
  return -std::log2(std::max(1.0, static_cast<double>(ps) / pixels));
}

}  // namespace

Tracer::Tracer(sc_core::sc_module_name name, const std::string& path,
               const std::vector<std::string>& units, const std::vector<TraceSignal>& values,
               const std::vector<std::string>& order)
    : sc_module(name), units_(units), values_(values), order_(order) {
  fs::path p(path);
  if (p.has_parent_path()) fs::create_directories(p.parent_path());
  // SystemC appends ".vcd" itself.
  stem_ = p.extension() == ".vcd" ? p.replace_extension().string() : path;
  file_ = sc_core::sc_create_vcd_trace_file(stem_.c_str());
  if (!file_) throw std::runtime_error("trace: cannot create '" + path + "'");
  file_->set_time_unit(1, sc_core::SC_PS);
  // A dot in a traced name is a scope of the VCD: one per module.
  for (const std::string& u : units) {
    busy_.push_back(std::make_unique<sc_core::sc_signal<bool>>((u + "_busy").c_str()));
    open_.push_back(0);
    sc_core::sc_trace(file_, *busy_.back(), u + ".busy");
  }
  for (const TraceSignal& v : values) {
    signals_.push_back(
        std::make_unique<sc_core::sc_signal<uint64_t>>((v.scope + "_" + v.name).c_str()));
    sc_core::sc_trace(file_, *signals_.back(), v.scope + "." + v.name);
  }
  SC_HAS_PROCESS(Tracer);
  SC_THREAD(replay);
}

Tracer::~Tracer() {
  if (file_) sc_core::sc_close_vcd_trace_file(file_);
}

void Tracer::extend_window(const sc_time& t) {
  const uint64_t ps = t.value();
  if (!traced_ || ps < window_start_) window_start_ = ps;
  if (!traced_ || ps > window_end_) window_end_ = ps;
  traced_ = true;
}

void Tracer::busy(int unit, const sc_time& start, const sc_time& end, const std::string& shape) {
  if (!active_) return;
  slices_.push_back({unit, start.value(), end.value(), seq_, shape});
  extend_window(start);
  extend_window(end);
  post({start, 0, unit, 1});
  post({end, 0, unit, 0});
}

void Tracer::value(int signal, const sc_time& at, uint64_t v) {
  if (!active_) return;
  const Change c{at, seq_, static_cast<int>(busy_.size()) + signal, v};
  changes_.push_back(c);
  extend_window(at);
  post(c);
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
    if (c.signal < units) {  // busy while any of its posted intervals lasts
      int& open = open_[static_cast<size_t>(c.signal)];
      open += c.value != 0 ? 1 : -1;
      busy_[c.signal]->write(open > 0);
    } else {
      signals_[c.signal - units]->write(c.value);
    }
  }
}

std::vector<std::string> Tracer::close() {
  if (!file_) return {};
  sc_core::sc_close_vcd_trace_file(file_);
  file_ = nullptr;
  std::vector<std::string> written = {stem_ + ".vcd"};
  std::vector<std::string> filters(values_.size());
  for (size_t v = 0; v < values_.size(); ++v) {
    if (values_[v].codes.empty()) continue;
    std::string text;
    for (size_t code = 0; code < values_[v].codes.size(); ++code) {
      text += std::to_string(code) + " " + values_[v].codes[code] + "\n";
    }
    filters[v] = stem_ + "." + values_[v].name + ".txt";
    write_text(filters[v], text);
  }
  written.push_back(write_save_file(filters));
  for (const std::string& f : filters) {
    if (!f.empty()) written.push_back(f);
  }
  written.push_back(write_events());
  return written;
}

std::string Tracer::write_save_file(const std::vector<std::string>& filters) const {
  // The scopes in the order asked, then the others as they come.
  std::vector<std::string> scopes = order_;
  auto add = [&](const std::string& s) {
    if (std::find(scopes.begin(), scopes.end(), s) == scopes.end()) scopes.push_back(s);
  };
  for (const std::string& u : units_) add(u);
  for (const TraceSignal& v : values_) add(v.scope);
  const std::string vcd = fs::absolute(stem_ + ".vcd").string();
  const std::string path = stem_ + ".gtkw";
  const uint64_t width = window_end_ - window_start_;
  char zoom[64];
  std::snprintf(zoom, sizeof zoom, "*%.6f -1", zoom_for(width, 1000.0));
  std::string s = "[*] td3sim: the traced window, " + std::to_string(window_start_) + " to " +
                  std::to_string(window_end_) + " ps; gtkwave " + path + "\n";
  s += "[dumpfile] \"" + vcd + "\"\n";
  s += "[savefile] \"" + fs::absolute(path).string() + "\"\n";
  s += "[timestart] " + std::to_string(window_start_) + "\n";
  s += "[size] 1400 900\n[pos] -1 -1\n";
  s += zoom;
  for (int m = 0; m < 26; ++m) s += " -1";  // the named markers a to z: none
  s += "\n[treeopen] SystemC.\n[signals_width] 300\n[sst_expanded] 1\n";
  int filter_number = 0;
  for (const std::string& scope : scopes) {
    s += flags_line(kGroupBegin + kBlank) + "-" + scope + "\n";
    for (size_t u = 0; u < units_.size(); ++u) {
      if (units_[u] != scope) continue;
      s += flags_line(kBinary + kRightJustify) + "SystemC." + scope + ".busy\n";
    }
    for (size_t v = 0; v < values_.size(); ++v) {
      if (values_[v].scope != scope) continue;
      const unsigned flags = kDecimal + kRightJustify + (filters[v].empty() ? 0 : kFilterFile);
      s += flags_line(flags);
      if (!filters[v].empty()) {
        s += "^" + std::to_string(++filter_number) + " " + fs::absolute(filters[v]).string() + "\n";
      }
      s += "SystemC." + scope + "." + values_[v].name + "[63:0]\n";
    }
    s += flags_line(kGroupEnd + kBlank) + "-" + scope + "\n";
  }
  write_text(path, s);
  return path;
}

std::string Tracer::write_events() const {
  using json = nlohmann::json;
  // A coded value's name at a time: its last change at or before it (in posted order).
  const int units = static_cast<int>(busy_.size());
  std::map<std::string, std::vector<std::pair<uint64_t, uint64_t>>> steps;  // name: (ps, code)
  std::vector<Change> changes = changes_;
  std::stable_sort(changes.begin(), changes.end(),
                   [](const Change& a, const Change& b) { return a.at < b.at; });
  for (const Change& c : changes) {
    const TraceSignal& v = values_[static_cast<size_t>(c.signal - units)];
    if (!v.codes.empty()) steps[v.name].push_back({c.at.value(), c.value});
  }
  auto code_at = [&](const std::string& name, uint64_t ps) -> std::string {
    const auto& at = steps[name];
    auto it = std::upper_bound(at.begin(), at.end(), std::make_pair(ps, UINT64_MAX));
    const uint64_t code = it == at.begin() ? 0 : std::prev(it)->second;
    for (const TraceSignal& v : values_) {
      if (v.name == name) return code < v.codes.size() ? v.codes[code] : std::to_string(code);
    }
    return "";
  };
  json events = json::array();
  events.push_back(
      {{"name", "process_name"}, {"ph", "M"}, {"pid", 1}, {"args", {{"name", "td3lite"}}}});
  for (size_t u = 0; u < units_.size(); ++u) {
    events.push_back({{"name", "thread_name"},
                      {"ph", "M"},
                      {"pid", 1},
                      {"tid", u},
                      {"args", {{"name", units_[u]}}}});
    events.push_back({{"name", "thread_sort_index"},
                      {"ph", "M"},
                      {"pid", 1},
                      {"tid", u},
                      {"args", {{"sort_index", u}}}});
  }
  for (const Slice& s : slices_) {
    std::string op = code_at("op", s.start_ps);
    const std::string& unit = units_[static_cast<size_t>(s.unit)];
    if (unit == "host") op = "host step";
    if (unit == "pcie") op = "transfer";
    events.push_back({{"name", op.empty() ? unit : op},
                      {"cat", unit},
                      {"ph", "X"},
                      {"pid", 1},
                      {"tid", s.unit},
                      {"ts", static_cast<double>(s.start_ps) * 1e-6},  // microseconds
                      {"dur", static_cast<double>(s.end_ps - s.start_ps) * 1e-6},
                      {"args",
                       {{"unit", unit},
                        {"stage", code_at("stage", s.start_ps)},
                        {"phase", code_at("phase", s.start_ps)},
                        {"shape", s.shape},
                        {"start_ps", s.start_ps},
                        {"end_ps", s.end_ps}}}});
  }
  const std::string path = stem_ + ".json";
  write_text(path, json({{"traceEvents", events}, {"displayTimeUnit", "ns"}}).dump() + "\n");
  return path;
}

}  // namespace td3sim::modules
