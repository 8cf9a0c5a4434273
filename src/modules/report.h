#pragma once
// SystemC's reports go through spdlog, as "[level] [sim time] message type: message"; infos at
// debug level. Errors and fatals keep SystemC's own actions (they throw).

namespace td3sim::modules {

void route_systemc_reports_to_spdlog();

}  // namespace td3sim::modules
