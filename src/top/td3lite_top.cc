#include "top/td3lite_top.h"

#include <stdexcept>

namespace td3sim {

using json = nlohmann::json;
using modules::Unit;
using sc_core::sc_time;

namespace {

// The trace value that shows a unit's level (a buffer's occupancy), or -1.
int trace_value(Unit u) {
  switch (u) {
    case Unit::weight_buffer:
      return modules::kTraceWeightBytes;
    case Unit::intermediate_buffer:
      return modules::kTraceIntermediateBytes;
    case Unit::gradient_buffer:
      return modules::kTraceGradientBytes;
    default:
      return -1;
  }
}

std::unique_ptr<modules::Tracer> make_tracer(const Config& c, const std::string& path) {
  if (!c.trace.enabled) return nullptr;
  return std::make_unique<modules::Tracer>("tracer", path, modules::trace_units(),
                                           modules::trace_values(), modules::trace_order());
}

}  // namespace

Td3liteTop::Td3liteTop(sc_core::sc_module_name name, const Config& config, td3::Datapath& datapath,
                       const std::string& trace_path)
    : sc_module(name),
      config_(config),
      datapath_(datapath),
      accelerator_(config, datapath),
      clock_(accelerator_.clock()),
      tracer_(make_tracer(config, trace_path)),
      controller_("controller", datapath, clock_, tracer_.get(),
                  config.hw.array.split == modules::Split::heads, config.hw.flow,
                  config.hw.weight_update),
      pcie_("pcie_bridge", accelerator_.pcie(), tracer_.get(), modules::kTracePcieUnit,
            modules::kTracePcieBytes) {
  modules::check_picosecond_resolution();
  for (int u = 0; u < modules::kUnitCount; ++u) {
    const Unit unit = static_cast<Unit>(u);
    modules_[u] =
        std::make_unique<modules::UnitModule>(modules::unit_name(unit), accelerator_.unit(unit),
                                              clock_, tracer_.get(), trace_value(unit));
    controller_.units[u].bind(modules_[u]->socket);
    bindings_.emplace_back(controller_.units[u].name(), modules_[u]->socket.name());
  }
  pcie_.socket.bind(controller_.host);
  bindings_.emplace_back(pcie_.socket.name(), controller_.host.name());
  accelerator_.attach(controller_.sequencer());

  SC_HAS_PROCESS(Td3liteTop);
  SC_THREAD(host_thread);
}

namespace {

nlohmann::json object_tree(const sc_core::sc_object& o, const nlohmann::json& parameters) {
  nlohmann::json j = {{"name", o.basename()}, {"path", o.name()}, {"kind", o.kind()}};
  if (parameters.contains(o.basename())) j["parameters"] = parameters[o.basename()];
  nlohmann::json children = nlohmann::json::array();
  for (const sc_core::sc_object* c : o.get_child_objects()) {
    children.push_back(object_tree(*c, parameters));
  }
  if (!children.empty()) j["children"] = children;
  return j;
}

}  // namespace

nlohmann::json Td3liteTop::hierarchy() const {
  const nlohmann::json hw = to_json(config_)["hw"];
  // Each module's effective parameters: its config section (units.h), and the top's own.
  nlohmann::json parameters;
#define TD3SIM_UNIT_SECTION(name, model, section) parameters[#name] = hw[#section];
  TD3SIM_UNITS(TD3SIM_UNIT_SECTION)
#undef TD3SIM_UNIT_SECTION
  parameters["controller"] = {{"flow", hw["flow"]},
                              {"weight_update", hw["weight_update"]},
                              {"split", hw["array"]["split"]},
                              {"resources",
                               {{"controller_ff", hw["resources"]["controller_ff"]},
                                {"controller_lut", hw["resources"]["controller_lut"]}}}};
  parameters["pcie_bridge"] = hw["pcie"];
  parameters[basename()] = {{"clock_mhz", accelerator_.clock().mhz()},
                            {"requested_clock_mhz", hw["clock_mhz"]},
                            {"device", hw["device"]},
                            {"host", hw["host"]}};
  nlohmann::json bindings = nlohmann::json::array();
  for (const auto& [initiator, target] : bindings_) {
    bindings.push_back({{"initiator", initiator}, {"target", target}});
  }
  return {{"kernel", sc_core::sc_version()},
          {"time_resolution", sc_core::sc_get_time_resolution().to_string()},
          {"top", object_tree(*this, parameters)},
          {"bindings", bindings}};
}

void Td3liteTop::run(const std::function<void()>& body) {
  body_ = body;
  sc_core::sc_start();
  if (error_) std::rethrow_exception(error_);
  if (tracer_) trace_files_ = tracer_->close();
}

void Td3liteTop::host_thread() {
  try {
    body_();
  } catch (...) {
    error_ = std::current_exception();
  }
  wait(local_);  // the host's last offset
  local_ = sc_core::SC_ZERO_TIME;
  accelerator_.finish(sc_core::sc_time_stamp().value());
  wait(clock_.period());  // lets the tracer write what is due now
  sc_core::sc_stop();
}

void Td3liteTop::sync() {
  // The host runs ahead of the kernel by local_ (loosely timed) and annotates it on its next
  // transaction, whose target waits it out: in the sequential flow every request blocks, so that
  // is all the synchronisation there is. In the overlapped flow the host and the controller run
  // side by side, so the host yields at every command: the stage boundary a decision is served
  // at then depends on the two processes' times only.
  if (overlapped()) {
    wait(local_);
    local_ = sc_core::SC_ZERO_TIME;
  }
}

sc_time Td3liteTop::host_now() const {
  return sc_core::sc_time_stamp() + local_;
}

void Td3liteTop::begin_iteration(int64_t step) {
  if (tracer_) {
    const modules::TraceConfig& t = config_.trace;
    tracer_->set_active(step >= t.first_iteration && step < t.first_iteration + t.iterations);
  }
  trained_ = false;
}

std::vector<float> Td3liteTop::decide(const std::vector<float>& obs, bool random) {
  sc_time local = local_;
  pcie_.write(modules::Controller::kState, obs.data(), obs.size() * sizeof(float), local);
  std::vector<float> a(static_cast<size_t>(datapath_.act_dim()));
  pcie_.read(random ? modules::Controller::kRandom : modules::Controller::kAction, a.data(),
             a.size() * sizeof(float), local);
  local_ = local;
  sync();
  return a;
}

void Td3liteTop::host_step(double measured_seconds) {
  const uint64_t ps = accelerator_.host_step(measured_seconds);
  const sc_time start = host_now();
  local_ += sc_time::from_value(ps);
  if (tracer_) {
    tracer_->busy(modules::kTraceHostUnit, start, start + sc_time::from_value(ps));
    tracer_->value(modules::kTracePhase, start, td3::kPhaseCount + 1);
    tracer_->value(modules::kTracePhase, start + sc_time::from_value(ps), 0);
  }
  sync();
}

void Td3liteTop::store(const std::vector<float>& s, const std::vector<float>& a, float r,
                       const std::vector<float>& s2, bool terminated) {
  const std::vector<float> t = td3::pack_transition(s, a, r, s2, terminated);
  sc_time local = local_;
  pcie_.write(modules::Controller::kTransition, t.data(), t.size() * sizeof(float), local);
  local_ = local;
  posted_ = true;
  sync();
}

void Td3liteTop::train() {
  const uint32_t go = 1;
  sc_time local = local_;
  pcie_.write(modules::Controller::kTrain, &go, sizeof go, local);
  local_ = local;
  trained_ = true;
  posted_ = true;
  sync();
}

void Td3liteTop::end_iteration() {
  accelerator_.end_iteration(trained_, host_now().value());
}

void Td3liteTop::fence() {
  // Only posted commands (store, train) can still be running; a fence after another, with
  // nothing posted between, costs no round trip, so that a run stopped and resumed at a
  // checkpoint (which fences more often there) keeps the timeline of the run that went on.
  if (overlapped() && posted_) {
    posted_ = false;
    uint32_t status = 0;
    sc_time local = local_;
    pcie_.read(modules::Controller::kFence, &status, sizeof status, local);
    local_ = local;
    sync();
  }
  accelerator_.fence(host_now().value());
}

}  // namespace td3sim
