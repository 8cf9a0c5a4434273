#pragma once
// stats: the accelerator's report (Accelerator::report(), summary.json's "accelerator") as a
// researcher used to gem5 reads it. Every number of the report gets one dotted name, its value
// and a description: stats.txt (one line each, `name value # description`) and stats.json
// (`{name: {"value", "description"}}`). The report's strings (the clock's limit and summary, the
// device, the flow) open stats.txt as comments; its GEMM table goes to gemms.csv, one row per
// distinct GEMM of a training iteration (SCALE-Sim's COMPUTE_REPORT). Everything is taken from
// the report, so the three files and summary.json cannot disagree.

#include <nlohmann/json.hpp>
#include <string>

namespace td3sim {

// {name: {"value": number, "description": text}} for every number and boolean of `report`
// except its GEMM table; names in the report's order. Throws std::logic_error for a number
// without a description (a new report field must say what it is).
nlohmann::json stats(const nlohmann::json& report);
std::string stats_text(const nlohmann::json& report);
std::string gemms_csv(const nlohmann::json& report);

}  // namespace td3sim
