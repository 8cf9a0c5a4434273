#include "modules/controller.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>

#include "modules/units/hbm_replay_buffer.h"

namespace td3sim::modules {

using sc_core::sc_time;
using td3::Stage;

std::vector<std::string> trace_units() {
  std::vector<std::string> names;
  for (int u = 0; u < kUnitCount; ++u) names.push_back(unit_name(static_cast<Unit>(u)));
  names.push_back("pcie");
  names.push_back("host");
  return names;
}

std::vector<TraceSignal> trace_values() {
  std::vector<std::string> phases = {"idle"}, stages = {"none"};
  for (int p = 0; p < td3::kPhaseCount; ++p) phases.push_back(td3::phase_name(td3::Phase(p)));
  phases.push_back("host_step");
  for (int s = 0; s < td3::kStageCount; ++s) stages.push_back(td3::stage_name(td3::Stage(s)));
  return {{"controller", "phase", phases},
          {"controller", "stage", stages},
          {"controller",
           "op",
           {"none", "forward_gemm", "backward_gemm", "gradient_gemm", "loss", "weight_update",
            "random_numbers", "replay_sample"}},
          {"hbm_replay_buffer", "bytes_in_flight", {}},
          {"pcie", "bytes_in_flight", {}},
          {"weight_buffer", "bytes", {}},
          {"intermediate_buffer", "bytes", {}},
          {"gradient_buffer", "bytes", {}}};
}

std::vector<std::string> trace_order() {
  return {"host",
          "pcie",
          "controller",
          "lfsr_noise",
          "hbm_replay_buffer",
          "fp_bfp_converter",
          "systolic_array",
          "weight_buffer",
          "intermediate_buffer",
          "gradient_buffer",
          "loss_unit",
          "wuu"};
}

namespace {

constexpr int64_t kWord = sizeof(float);

// What an op works on, for the trace events: "critic forward 256x17*17x256".
std::string shape_of(const OpRequest& r) {
  char text[160];
  switch (r.kind) {
    case OpRequest::Kind::gemm: {
      const char* kind = r.gemm.kind == td3::GemmKind::forward    ? "forward"
                         : r.gemm.kind == td3::GemmKind::backward ? "backward"
                                                                  : "gradient";
      std::snprintf(text, sizeof text, "%s %s %lldx%lld*%lldx%lld", td3::net_name(r.gemm.net), kind,
                    static_cast<long long>(r.gemm.m), static_cast<long long>(r.gemm.k),
                    static_cast<long long>(r.gemm.k), static_cast<long long>(r.gemm.n));
      break;
    }
    case OpRequest::Kind::fp:
      std::snprintf(text, sizeof text, "%s %lld elements", td3::net_name(r.fp.net),
                    static_cast<long long>(r.fp.elements));
      break;
    case OpRequest::Kind::noise:
      std::snprintf(text, sizeof text, "%lld uniforms, %lld indices, %lld normals",
                    static_cast<long long>(r.noise.uniforms),
                    static_cast<long long>(r.noise.indices),
                    static_cast<long long>(r.noise.normals));
      break;
    case OpRequest::Kind::sample:
      std::snprintf(text, sizeof text, "%lld transitions of %lld bytes",
                    static_cast<long long>(r.sample.transitions),
                    static_cast<long long>(r.sample.bytes_per_transition));
      break;
    case OpRequest::Kind::convert:
      std::snprintf(text, sizeof text, "%lld values", static_cast<long long>(r.elements));
      break;
  }
  return text;
}

}  // namespace

Controller::Controller(sc_core::sc_module_name name, td3::Datapath& datapath,
                       const ClockDomain& clock, Tracer* tracer, bool parallel_heads, Flow flow,
                       WeightUpdate weight_update)
    : sc_module(name),
      datapath_(datapath),
      clock_(clock),
      tracer_(tracer),
      sequencer_(proxy_targets(), this, datapath, parallel_heads, flow, weight_update) {
  host.register_b_transport(this, &Controller::b_transport);
  state_.resize(static_cast<size_t>(datapath.obs_dim()));
  SC_HAS_PROCESS(Controller);
  SC_THREAD(serve);
}

sc_time Controller::now() const {
  return sc_core::sc_time_stamp() + clock_.time(local_);
}

// ---- the units, as the timeline's targets: one transaction each ---------------------------

namespace {

Status status_of(const tlm::tlm_generic_payload& p) {
  switch (p.get_response_status()) {
    case tlm::TLM_OK_RESPONSE:
      return Status::ok;
    case tlm::TLM_ADDRESS_ERROR_RESPONSE:
      return Status::address_error;
    default:
      return Status::command_error;
  }
}

}  // namespace

Targets Controller::proxy_targets() {
  Targets t{};
  for (int u = 0; u < kUnitCount; ++u) {
    proxies_[u] = Proxy(*this, static_cast<Unit>(u));
    t[u] = &proxies_[u];
  }
  return t;
}

uint64_t Controller::transport(Unit u, tlm::tlm_generic_payload& p, uint64_t offset,
                               const OpRequest* op) {
  const uint64_t start = local_ + offset;  // the unit sees the request's time as its delay
  sc_time delay = clock_.time(start);
  units[static_cast<size_t>(u)]->b_transport(p, delay);
  const uint64_t cycles = clock_.cycles(delay) - start;
  if (tracer_ && cycles > 0) {
    tracer_->busy(static_cast<int>(u), now() + clock_.time(offset),
                  now() + clock_.time(offset + cycles), op ? shape_of(*op) : "");
  }
  return cycles;
}

Status Controller::send(Unit u, OpRequest& r, uint64_t& cycles) {
  const bool sample = u == Unit::hbm_replay_buffer && r.kind == OpRequest::Kind::sample;
  const sc_time at = now() + clock_.time(r.offset);
  if (tracer_ && sample) {
    tracer_->value(kTraceHbmBytes, at, r.sample.transitions * r.sample.bytes_per_transition);
  }
  OpExtension& ext = op_.ext();
  static_cast<OpRequest&>(ext) = r;
  tlm::tlm_generic_payload& p = op_.payload();
  cycles = transport(u, p, r.offset, tracer_ ? &r : nullptr);
  r.traffic = ext.traffic;
  r.cycles = ext.cycles;
  if (tracer_ && sample) tracer_->value(kTraceHbmBytes, at + clock_.time(cycles), 0);
  return status_of(p);
}

Status Controller::send(Unit u, const Access& a, uint64_t& cycles) {
  // A transition carries its data; a buffer access none (unit_protocol.h).
  const bool transition = u == Unit::hbm_replay_buffer && a.command == Access::Command::write;
  const sc_time at = now() + clock_.time(a.offset);
  if (tracer_ && transition) tracer_->value(kTraceHbmBytes, at, static_cast<uint64_t>(a.bytes));
  tlm::tlm_generic_payload& p = memory_payload_;
  p.set_command(a.command == Access::Command::read    ? tlm::TLM_READ_COMMAND
                : a.command == Access::Command::write ? tlm::TLM_WRITE_COMMAND
                                                      : tlm::TLM_IGNORE_COMMAND);
  p.set_address(a.address);
  p.set_data_ptr(const_cast<unsigned char*>(a.data));
  p.set_data_length(static_cast<unsigned int>(a.bytes));
  p.set_response_status(tlm::TLM_INCOMPLETE_RESPONSE);
  const bool occupancy = a.occupancy.any();
  if (occupancy) {
    static_cast<Occupancy&>(*occupancy_) = a.occupancy;
    p.set_extension(occupancy_.get());
  }
  cycles = transport(u, p, a.offset);
  if (occupancy) p.clear_extension(occupancy_.get());
  if (tracer_ && transition) tracer_->value(kTraceHbmBytes, at + clock_.time(cycles), 0);
  return status_of(p);
}

void Controller::op_begins(OpCode code, uint64_t offset) {
  if (tracer_) tracer_->value(kTraceOp, now() + clock_.time(offset), code);
}

void Controller::advanced(uint64_t cycles, int /*stage*/) {
  local_ += cycles;
  if (tracer_) tracer_->value(kTraceOp, now(), kNone);
}

void Controller::stage_begins(Stage s) {
  if (tracer_) {
    tracer_->value(kTracePhase, now(), static_cast<uint64_t>(td3::phase_of(s)) + 1);
    tracer_->value(kTraceStage, now(), static_cast<uint64_t>(s) + 1);
  }
}

void Controller::stage_ends() {
  if (tracer_) {
    tracer_->value(kTracePhase, now(), 0);
    tracer_->value(kTraceStage, now(), 0);
  }
}

void Controller::sync() {
  if (local_ == 0) return;
  const sc_time ahead = clock_.time(local_);
  local_ = 0;
  wait(ahead);
}

// ---- the host's side ----------------------------------------------------------------------

void Controller::b_transport(tlm::tlm_generic_payload& trans, sc_time& delay) {
  if (error_) std::rethrow_exception(error_);
  wait(delay);  // the request reaches the controller at the host's time
  delay = sc_core::SC_ZERO_TIME;
  const uint64_t address = trans.get_address();
  unsigned char* data = trans.get_data_ptr();
  const size_t length = trans.get_data_length();
  const size_t obs_bytes = state_.size() * sizeof(float);
  const size_t act_bytes = static_cast<size_t>(datapath_.act_dim()) * sizeof(float);
  const size_t transition_bytes =
      static_cast<size_t>(kWord * td3::transition_words(datapath_.obs_dim(), datapath_.act_dim()));
  const bool posted = flow() == Flow::overlapped;
  trans.set_response_status(tlm::TLM_OK_RESPONSE);

  using Kind = Command::Kind;
  if (address == kState && trans.is_write() && length == obs_bytes) {
    std::memcpy(state_.data(), data, obs_bytes);
  } else if ((address == kAction || address == kRandom) && trans.is_read() && length == act_bytes) {
    Command c(address == kAction ? Kind::decide : Kind::random);
    c.data = state_;
    c.reply = data;
    await(post(std::move(c)));
  } else if (address == kTransition && trans.is_write() && length == transition_bytes) {
    Command c(Kind::store);
    c.data.resize(length / sizeof(float));
    std::memcpy(c.data.data(), data, length);
    const uint64_t id = post(std::move(c));
    if (!posted) await(id);
  } else if (address == kTrain && trans.is_write()) {
    const uint64_t id = post(Command(Kind::train));
    if (!posted) await(id);
  } else if (address == kFence && trans.is_read() && length == sizeof(uint32_t)) {
    await(post(Command(Kind::fence)));
    std::memset(data, 0, length);
  } else {
    trans.set_response_status(tlm::TLM_ADDRESS_ERROR_RESPONSE);
  }
}

uint64_t Controller::post(Command c) {
  c.id = next_id_++;
  queue_.push_back(std::move(c));
  arrived_.notify();
  return queue_.back().id;
}

void Controller::await(uint64_t id) {
  for (Command& c : queue_) c.awaited |= c.id == id;
  while (finished_.count(id) == 0 && !error_) wait(done_);
  finished_.erase(id);
  if (error_) std::rethrow_exception(error_);  // in the host's thread, where errors are handled
}

// ---- the controller's thread ---------------------------------------------------------------

void Controller::serve() {
  try {
    for (;;) {
      while (queue_.empty()) wait(arrived_);
      Command c = std::move(queue_.front());
      queue_.pop_front();
      ++running_;
      execute(c);
    }
  } catch (...) {  // the host's next wait rethrows it; the controller serves nothing more
    error_ = std::current_exception();
    done_.notify();
  }
}

void Controller::complete(const Command& c) {
  sync();
  --running_;
  if (c.awaited) {
    finished_.insert(c.id);
    done_.notify();
  }
}

void Controller::execute(Command& c) {
  switch (c.kind) {
    case Command::Kind::decide:
    case Command::Kind::random:
      decide(c, false);
      break;
    case Command::Kind::store:
      sequencer_.store(c.data);
      break;
    case Command::Kind::train:
      sequencer_.train([this](Stage next) { serve_decision_before(next); });
      break;
    case Command::Kind::fence:
      break;
  }
  complete(c);
}

void Controller::decide(Command& c, bool within_training) {
  std::vector<float> a;
  sequencer_.decide(c.data, c.kind == Command::Kind::random, a, within_training);
  std::memcpy(c.reply, a.data(), a.size() * sizeof(float));
}

void Controller::serve_decision_before(Stage /*next*/) {
  sync();  // the host's requests up to now have arrived
  // ... and those that arrive at this very instant too: the host's process may be woken at the
  // same time as this one, and a delta cycle lets it post first, whatever order the kernel
  // happened to run the two in (which depends on the history of the host's quantum syncs).
  wait(sc_core::SC_ZERO_TIME);
  for (auto it = queue_.begin(); it != queue_.end(); ++it) {
    if (it->kind == Command::Kind::train) return;  // it must see that iteration's actor
    if (!it->decision()) continue;
    Command c = std::move(*it);
    queue_.erase(it);
    ++running_;
    decide(c, true);
    complete(c);
    return;
  }
}

}  // namespace td3sim::modules
