#include "modules/controller.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>

#include "modules/hbm_replay_buffer.h"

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

std::vector<std::string> trace_values() {
  return {"phase",
          "stage",
          "op",
          "hbm_bytes_in_flight",
          "pcie_bytes_in_flight",
          "weight_buffer_bytes",
          "intermediate_buffer_bytes",
          "gradient_buffer_bytes"};
}

namespace {

constexpr int64_t kWord = sizeof(float);

}  // namespace

Controller::Controller(sc_core::sc_module_name name, td3::Datapath& datapath,
                       const ClockDomain& clock, Tracer* tracer, bool parallel_heads, Flow flow,
                       WeightUpdate weight_update)
    : sc_module(name),
      datapath_(datapath),
      clock_(clock),
      tracer_(tracer),
      sequencer_(*this, datapath, parallel_heads, flow, weight_update) {
  host.register_b_transport(this, &Controller::b_transport);
  state_.resize(static_cast<size_t>(datapath.obs_dim()));
  SC_HAS_PROCESS(Controller);
  SC_THREAD(serve);
}

sc_time Controller::now() const {
  return sc_core::sc_time_stamp() + clock_.time(local_);
}

// ---- the units, as the timeline's port: one transaction each --------------------------------

uint64_t Controller::transport(Unit u, tlm::tlm_generic_payload& p, uint64_t offset) {
  const uint64_t start = local_ + offset;  // the unit sees the request's time as its delay
  sc_time delay = clock_.time(start);
  units[static_cast<size_t>(u)]->b_transport(p, delay);
  const uint64_t cycles = clock_.cycles(delay) - start;
  if (tracer_ && cycles > 0) {
    tracer_->busy(static_cast<int>(u), now() + clock_.time(offset),
                  now() + clock_.time(offset + cycles));
  }
  return cycles;
}

uint64_t Controller::send(Unit u, uint64_t offset) {
  tlm::tlm_generic_payload& p = op_.payload();
  const uint64_t cycles = transport(u, p, offset);
  if (p.get_response_status() != tlm::TLM_OK_RESPONSE) {
    throw std::runtime_error(std::string("controller: ") + unit_name(u) + " refused an op");
  }
  return cycles;
}

uint64_t Controller::gemm(const td3::GemmOp& g, uint64_t offset, GemmTraffic& traffic) {
  OpExtension& op = op_.ext();
  op.kind = OpExtension::Kind::gemm;
  op.gemm = g;
  const uint64_t cycles = send(Unit::systolic_array, offset);
  traffic = op.traffic;
  return cycles;
}

uint64_t Controller::convert(int64_t elements, uint64_t offset) {
  OpExtension& op = op_.ext();
  op.kind = OpExtension::Kind::convert;
  op.elements = elements;
  return send(Unit::fp_bfp_converter, offset);
}

uint64_t Controller::fp(Unit unit, const td3::FpOp& f, uint64_t offset) {
  OpExtension& op = op_.ext();
  op.kind = OpExtension::Kind::fp;
  op.fp = f;
  return send(unit, offset);
}

uint64_t Controller::noise(const td3::NoiseOp& n) {
  OpExtension& op = op_.ext();
  op.kind = OpExtension::Kind::noise;
  op.noise = n;
  return send(Unit::lfsr_noise);
}

uint64_t Controller::sample(const td3::SampleOp& s) {
  if (tracer_) tracer_->value(kTraceHbmBytes, now(), s.transitions * s.bytes_per_transition);
  OpExtension& op = op_.ext();
  op.kind = OpExtension::Kind::sample;
  op.sample = s;
  const uint64_t cycles = send(Unit::hbm_replay_buffer);
  if (tracer_) tracer_->value(kTraceHbmBytes, now() + clock_.time(cycles), 0);
  return cycles;
}

uint64_t Controller::memory(Unit buffer, bool write, int64_t bytes, uint64_t offset,
                            const Occupancy& occupancy) {
  if (bytes <= 0 && !occupancy.any()) return 0;
  tlm::tlm_generic_payload& p = memory_payload_;
  p.set_command(bytes <= 0 ? tlm::TLM_IGNORE_COMMAND
                           : (write ? tlm::TLM_WRITE_COMMAND : tlm::TLM_READ_COMMAND));
  p.set_address(0);
  p.set_data_ptr(nullptr);  // the data are the agent's matrices (unit_protocol.h)
  p.set_data_length(static_cast<unsigned int>(std::max<int64_t>(bytes, 0)));
  p.set_response_status(tlm::TLM_INCOMPLETE_RESPONSE);
  static_cast<Occupancy&>(*occupancy_) = occupancy;
  if (occupancy.any()) p.set_extension(occupancy_.get());
  const uint64_t cycles = transport(buffer, p, offset);
  if (occupancy.any()) p.clear_extension(occupancy_.get());
  if (p.get_response_status() != tlm::TLM_OK_RESPONSE) {
    throw std::runtime_error(std::string("controller: ") + unit_name(buffer) +
                             " refused an access");
  }
  return cycles;
}

uint64_t Controller::store(const std::vector<float>& transition) {
  const int64_t bytes = static_cast<int64_t>(transition.size() * sizeof(float));
  if (tracer_) tracer_->value(kTraceHbmBytes, now(), static_cast<uint64_t>(bytes));
  tlm::tlm_generic_payload& p = memory_payload_;
  p.set_command(tlm::TLM_WRITE_COMMAND);
  p.set_address(HbmReplayBuffer::kTransitionAddress);
  p.set_data_ptr(reinterpret_cast<unsigned char*>(const_cast<float*>(transition.data())));
  p.set_data_length(static_cast<unsigned int>(bytes));
  p.set_response_status(tlm::TLM_INCOMPLETE_RESPONSE);
  const uint64_t cycles = transport(Unit::hbm_replay_buffer, p, 0);
  if (p.get_response_status() != tlm::TLM_OK_RESPONSE) {
    throw std::runtime_error("controller: the HBM replay buffer refused a transition");
  }
  if (tracer_) tracer_->value(kTraceHbmBytes, now() + clock_.time(cycles), 0);
  return cycles;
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
