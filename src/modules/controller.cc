#include "modules/controller.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>

#include "modules/hbm_replay_buffer.h"

namespace td3sim::modules {

using sc_core::sc_time;
using td3::Stage;

const char* unit_name(Unit u) {
  static const char* const names[kUnitCount] = {
      "systolic_array", "fp_bfp_converter",    "loss_unit",      "wuu", "lfsr_noise", "hbm",
      "weight_buffer",  "intermediate_buffer", "gradient_buffer"};
  return names[static_cast<int>(u)];
}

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

enum OpCode : uint64_t { kNone, kForward, kBackward, kGradient, kLoss, kUpdate, kNoise, kSample };

bool is_bfp(const numerics::NumberFormat& f) {
  return f.kind != numerics::Kind::fp32;
}

}  // namespace

Controller::Controller(sc_core::sc_module_name name, td3::Agent& agent, const ClockDomain& clock,
                       std::array<BramBuffer*, 3> buffers, Tracer* tracer, bool parallel_heads)
    : sc_module(name),
      agent_(agent),
      clock_(clock),
      buffers_(buffers),
      tracer_(tracer),
      parallel_heads_(parallel_heads) {
  host.register_b_transport(this, &Controller::b_transport);
  state_.resize(agent.replay().obs_dim());
}

tlm_utils::simple_initiator_socket<Controller>& Controller::socket(Unit u) {
  switch (u) {
    case Unit::systolic_array:
      return array;
    case Unit::fp_bfp_converter:
      return converter;
    case Unit::loss_unit:
      return loss_unit;
    case Unit::wuu:
      return wuu;
    case Unit::lfsr_noise:
      return noise_unit;
    case Unit::hbm:
      return hbm;
    case Unit::weight_buffer:
      return weight_buffer;
    case Unit::intermediate_buffer:
      return intermediate_buffer;
    case Unit::gradient_buffer:
      return gradient_buffer;
  }
  throw std::logic_error("controller: unknown unit");
}

sc_time Controller::now() const {
  return request_start_ + clock_.time(request_cycles_);
}

uint64_t Controller::transport(Unit u, tlm::tlm_generic_payload& p, uint64_t offset) {
  sc_time delay = sc_core::SC_ZERO_TIME;
  socket(u)->b_transport(p, delay);
  const uint64_t cycles = clock_.cycles(delay);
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

uint64_t Controller::memory(Unit buffer, tlm::tlm_command command, int64_t bytes, uint64_t offset) {
  if (bytes <= 0) return 0;
  memory_payload_.set_command(command);
  memory_payload_.set_address(0);
  memory_payload_.set_data_ptr(nullptr);  // the data are the agent's matrices
  memory_payload_.set_data_length(static_cast<unsigned int>(bytes));
  memory_payload_.set_response_status(tlm::TLM_INCOMPLETE_RESPONSE);
  return transport(buffer, memory_payload_, offset);
}

void Controller::advance(uint64_t cycles) {
  request_cycles_ += cycles;
  if (tracer_) {
    tracer_->value(kTraceOp, now(), kNone);
    tracer_->value(kTraceWeightBytes, now(), buffers_[0]->occupancy_bytes());
    tracer_->value(kTraceIntermediateBytes, now(), buffers_[1]->occupancy_bytes());
    tracer_->value(kTraceGradientBytes, now(), buffers_[2]->occupancy_bytes());
  }
}

bool Controller::transient_stage() const {
  // What BP needs stays until its BP has run: the batch and the actor step's activations until
  // the iteration ends, the critic step's FW activations until critic_bp ends (close_stage).
  // Target networks' activations and BP's deltas are gone once their stage ends.
  switch (static_cast<Stage>(current_stage_)) {
    case Stage::decision:
    case Stage::target_actor_fw:
    case Stage::target_critic_fw:
    case Stage::critic_bp:
    case Stage::actor_bp:
      return true;
    default:
      return false;
  }
}

void Controller::join_heads() {
  const uint64_t slower = std::max(head_cycles_[0], head_cycles_[1]);
  head_cycles_ = {0, 0};
  if (slower > 0) advance(slower);
}

void Controller::close_stage() {
  join_heads();
  buffers_[1]->release(transient_);
  transient_ = 0;
  if (current_stage_ == static_cast<int>(Stage::critic_bp)) {
    buffers_[1]->release(critic_fw_);
    critic_fw_ = 0;
  }
  if (current_stage_ >= 0) stage_cycles_[current_stage_] += request_cycles_ - stage_start_;
  current_stage_ = -1;
  stage_start_ = request_cycles_;
  if (tracer_) {
    tracer_->value(kTracePhase, now(), 0);
    tracer_->value(kTraceStage, now(), 0);
  }
}

void Controller::stage(Stage s) {
  close_stage();
  current_stage_ = static_cast<int>(s);
  if (tracer_) {
    tracer_->value(kTracePhase, now(), static_cast<uint64_t>(td3::phase_of(s)) + 1);
    tracer_->value(kTraceStage, now(), static_cast<uint64_t>(s) + 1);
  }
}

void Controller::gemm(const td3::GemmOp& g, td3::Compute compute) {
  const bool beside = parallel_heads_ && g.head >= 0;  // runs beside the other head
  if (!beside) join_heads();
  const uint64_t at = beside ? head_cycles_[g.head] : 0;  // the op's start within the request
  if (tracer_) {
    tracer_->value(kTraceOp, now() + clock_.time(at), kForward + static_cast<uint64_t>(g.kind));
  }
  OpExtension& op = op_.ext();
  op.kind = OpExtension::Kind::convert;
  const bool bfp_a = g.format && is_bfp(g.format->left);
  const bool bfp_b = g.format && is_bfp(g.format->right);
  op.elements = (bfp_a ? g.m * g.k : 0) + (bfp_b ? g.k * g.n : 0);
  const uint64_t convert = op.elements > 0 ? send(Unit::fp_bfp_converter, at) : 0;

  op.kind = OpExtension::Kind::gemm;
  op.gemm = g;
  op.compute = &compute;
  const uint64_t compute_cycles = send(Unit::systolic_array, at);
  op.compute = nullptr;

  // Operands: A streams from the intermediate buffer; B is the stationary weight matrix (FW,
  // BP) or, for a weight gradient, the deltas, also intermediate. C: intermediate or gradient.
  const bool grad = g.kind == td3::GemmKind::gradient;
  const int64_t a_bytes = g.m * g.k * kWord, b_bytes = g.k * g.n * kWord,
                c_bytes = g.m * g.n * kWord;
  uint64_t slowest = std::max(convert, compute_cycles);
  if (grad) {
    slowest = std::max(
        slowest, memory(Unit::intermediate_buffer, tlm::TLM_READ_COMMAND, a_bytes + b_bytes, at));
    slowest = std::max(slowest, memory(Unit::gradient_buffer, tlm::TLM_WRITE_COMMAND, c_bytes, at));
    buffers_[2]->fill(c_bytes);
  } else {
    const uint64_t read = memory(Unit::intermediate_buffer, tlm::TLM_READ_COMMAND, a_bytes, at);
    const uint64_t inter =
        read + memory(Unit::intermediate_buffer, tlm::TLM_WRITE_COMMAND, c_bytes, at + read);
    slowest =
        std::max({slowest, inter, memory(Unit::weight_buffer, tlm::TLM_READ_COMMAND, b_bytes, at)});
    buffers_[1]->fill(c_bytes);
    if (transient_stage()) transient_ += c_bytes;
    if (current_stage_ == static_cast<int>(Stage::critic_fw)) critic_fw_ += c_bytes;
  }
  if (beside) {
    head_cycles_[g.head] += slowest;
  } else {
    advance(slowest);
  }
}

void Controller::loss(const td3::FpOp& f, td3::Compute compute) {
  join_heads();
  if (tracer_) tracer_->value(kTraceOp, now(), kLoss);
  OpExtension& op = op_.ext();
  op.kind = OpExtension::Kind::fp;
  op.fp = f;
  op.compute = &compute;
  const uint64_t unit = send(Unit::loss_unit);
  op.compute = nullptr;
  const uint64_t read =
      memory(Unit::intermediate_buffer, tlm::TLM_READ_COMMAND, f.elements * f.words_read * kWord);
  const uint64_t mem = read + memory(Unit::intermediate_buffer, tlm::TLM_WRITE_COMMAND,
                                     f.elements * f.words_written * kWord, read);
  advance(std::max(unit, mem));
}

void Controller::update(const td3::FpOp& f, td3::Compute compute) {
  join_heads();
  if (tracer_) tracer_->value(kTraceOp, now(), kUpdate);
  OpExtension& op = op_.ext();
  op.kind = OpExtension::Kind::fp;
  op.fp = f;
  op.compute = &compute;
  const uint64_t unit = send(Unit::wuu);
  op.compute = nullptr;
  // An optimizer step reads one gradient per parameter from the gradient buffer; everything
  // else (θ, optimizer state, target weights) lives in the weight buffer.
  const bool optimizer = current_stage_ != static_cast<int>(Stage::target_sync);
  const int64_t weight_words = f.words_read - (optimizer ? 1 : 0);
  const uint64_t grads =
      optimizer ? memory(Unit::gradient_buffer, tlm::TLM_READ_COMMAND, f.elements * kWord) : 0;
  const uint64_t weight_reads =
      memory(Unit::weight_buffer, tlm::TLM_READ_COMMAND, f.elements * weight_words * kWord);
  const uint64_t weights =
      weight_reads + memory(Unit::weight_buffer, tlm::TLM_WRITE_COMMAND,
                            f.elements * f.words_written * kWord, weight_reads);
  if (optimizer) buffers_[2]->drain();
  advance(std::max({unit, grads, weights}));
}

void Controller::noise(const td3::NoiseOp& n) {
  join_heads();
  if (tracer_) tracer_->value(kTraceOp, now(), kNoise);
  OpExtension& op = op_.ext();
  op.kind = OpExtension::Kind::noise;
  op.noise = n;
  advance(send(Unit::lfsr_noise));
}

void Controller::sample(const td3::SampleOp& s) {
  join_heads();
  if (tracer_) {
    tracer_->value(kTraceOp, now(), kSample);
    tracer_->value(kTraceHbmBytes, now(), s.transitions * s.bytes_per_transition);
  }
  OpExtension& op = op_.ext();
  op.kind = OpExtension::Kind::sample;
  op.sample = s;
  const uint64_t hbm_cycles = send(Unit::hbm);
  const int64_t bytes = s.transitions * s.bytes_per_transition;
  const uint64_t write = memory(Unit::intermediate_buffer, tlm::TLM_WRITE_COMMAND, bytes);
  buffers_[1]->fill(bytes);
  if (tracer_) tracer_->value(kTraceHbmBytes, now() + clock_.time(hbm_cycles), 0);
  advance(std::max(hbm_cycles, write));
}

void Controller::b_transport(tlm::tlm_generic_payload& trans, sc_time& delay) {
  request_start_ = sc_core::sc_time_stamp() + delay;
  request_cycles_ = 0;
  stage_start_ = 0;
  const uint64_t address = trans.get_address();
  unsigned char* data = trans.get_data_ptr();
  const size_t length = trans.get_data_length();
  const size_t obs_bytes = state_.size() * sizeof(float);
  const size_t act_bytes = static_cast<size_t>(agent_.replay().act_dim()) * sizeof(float);
  trans.set_response_status(tlm::TLM_OK_RESPONSE);

  if (address == kState && trans.is_write() && length == obs_bytes) {
    std::memcpy(state_.data(), data, obs_bytes);
    stage(Stage::decision);
    advance(memory(Unit::intermediate_buffer, tlm::TLM_WRITE_COMMAND, obs_bytes));
    close_stage();
  } else if ((address == kAction || address == kRandom) && trans.is_read() && length == act_bytes) {
    agent_.set_executor(this);
    const std::vector<float> a =
        address == kAction ? agent_.explore(state_) : agent_.random_action();
    agent_.set_executor(nullptr);
    std::memcpy(data, a.data(), act_bytes);
    close_stage();
    buffers_[1]->drain();
    critic_fw_ = 0;
  } else if (address == kTransition && trans.is_write()) {
    stage(Stage::store);
    if (tracer_) tracer_->value(kTraceHbmBytes, now(), length);
    tlm::tlm_generic_payload& p = memory_payload_;
    p.set_command(tlm::TLM_WRITE_COMMAND);
    p.set_address(HbmReplayBuffer::kTransitionAddress);
    p.set_data_ptr(data);
    p.set_data_length(static_cast<unsigned int>(length));
    p.set_response_status(tlm::TLM_INCOMPLETE_RESPONSE);
    sc_time d = sc_core::SC_ZERO_TIME;
    hbm->b_transport(p, d);
    trans.set_response_status(p.get_response_status());
    const uint64_t cycles = clock_.cycles(d);
    if (tracer_) {
      tracer_->busy(static_cast<int>(Unit::hbm), now(), now() + d);
      tracer_->value(kTraceHbmBytes, now() + d, 0);
    }
    advance(cycles);
    close_stage();
  } else if (address == kTrain && trans.is_write()) {
    agent_.set_executor(this);
    agent_.train();
    agent_.set_executor(nullptr);
    close_stage();
    buffers_[1]->drain();
    critic_fw_ = 0;
    advance(0);
  } else {
    trans.set_response_status(tlm::TLM_ADDRESS_ERROR_RESPONSE);
  }
  delay += clock_.time(request_cycles_);
}

}  // namespace td3sim::modules
