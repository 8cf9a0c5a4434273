#pragma once
// What the learning and the hardware reports share (internal to learning_report.cc and
// hardware_report.cc): how a number is written in a table, and the one-line error of a paper file
// of another form.

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "config/input.h"
#include "experiments/report.h"

namespace td3sim::report_detail {

inline std::string number(double v, const char* format = "%.1f") {
  if (!std::isfinite(v)) return "–";
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

// A paper file of another form than configs/paper/tables.yaml's (a scalar where a table goes,
// text where a number goes) fails where it is used: one line naming the file and the line.
template <class Fn>
ReportResult reading_paper(const std::string& paper_file, Fn&& fn) {
  try {
    return fn();
  } catch (const YAML::Exception& e) {
    throw ConfigError(paper_file + (e.mark.is_null() ? "" : ":" + std::to_string(e.mark.line + 1)) +
                      ": not paper tables of the form of configs/paper/tables.yaml (" + e.msg +
                      ")");
  }
}

}  // namespace td3sim::report_detail
