#include "modules/report.h"

#include <spdlog/spdlog.h>

#include <systemc>

namespace td3sim::modules {

namespace {

void handler(const sc_core::sc_report& r, const sc_core::sc_actions& actions) {
  if (actions & (sc_core::SC_DISPLAY | sc_core::SC_LOG)) {
    const std::string text = fmt::format("[{}] {}: {}", sc_core::sc_time_stamp().to_string(),
                                         r.get_msg_type(), r.get_msg());
    switch (r.get_severity()) {
      case sc_core::SC_INFO:
        spdlog::debug("{}", text);
        break;
      case sc_core::SC_WARNING:
        spdlog::warn("{}", text);
        break;
      default:
        spdlog::error("{}", text);
        break;
    }
  }
  sc_core::sc_report_handler::default_handler(
      r, actions & ~static_cast<sc_core::sc_actions>(sc_core::SC_DISPLAY | sc_core::SC_LOG));
}

}  // namespace

void route_systemc_reports_to_spdlog() {
  sc_core::sc_report_handler::set_handler(handler);
}

}  // namespace td3sim::modules
