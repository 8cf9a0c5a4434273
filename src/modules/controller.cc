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

enum OpCode : uint64_t { kNone, kForward, kBackward, kGradient, kLoss, kUpdate, kNoise, kSample };

bool is_bfp(const numerics::NumberFormat& f) {
  return f.kind != numerics::Kind::fp32;
}

OccupancyExtension filling(int64_t bytes) {
  OccupancyExtension o;
  o.fill = bytes;
  return o;
}

OccupancyExtension draining() {
  OccupancyExtension o;
  o.drain = true;
  return o;
}

}  // namespace

Controller::Controller(sc_core::sc_module_name name, td3::Datapath& datapath,
                       const ClockDomain& clock, Tracer* tracer, bool parallel_heads, Flow flow,
                       WeightUpdate weight_update)
    : sc_module(name),
      datapath_(datapath),
      clock_(clock),
      tracer_(tracer),
      parallel_heads_(parallel_heads),
      flow_(flow),
      weight_update_(weight_update) {
  host.register_b_transport(this, &Controller::b_transport);
  state_.resize(static_cast<size_t>(datapath.obs_dim()));
  SC_HAS_PROCESS(Controller);
  SC_THREAD(serve);
}

sc_time Controller::now() const {
  return sc_core::sc_time_stamp() + clock_.time(local_);
}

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

uint64_t Controller::memory(Unit buffer, tlm::tlm_command command, int64_t bytes, uint64_t offset,
                            const OccupancyExtension& occupancy) {
  const bool occupies = occupancy.fill != 0 || occupancy.release != 0 || occupancy.drain;
  if (bytes <= 0 && !occupies) return 0;
  tlm::tlm_generic_payload& p = memory_payload_;
  p.set_command(bytes > 0 ? command : tlm::TLM_IGNORE_COMMAND);
  p.set_address(0);
  p.set_data_ptr(nullptr);  // the data are the agent's matrices (unit_protocol.h)
  p.set_data_length(static_cast<unsigned int>(std::max<int64_t>(bytes, 0)));
  p.set_response_status(tlm::TLM_INCOMPLETE_RESPONSE);
  *occupancy_ = occupancy;
  if (occupies) p.set_extension(occupancy_.get());
  const uint64_t cycles = transport(buffer, p, offset);
  if (occupies) p.clear_extension(occupancy_.get());
  if (p.get_response_status() != tlm::TLM_OK_RESPONSE) {
    throw std::runtime_error(std::string("controller: ") + unit_name(buffer) +
                             " refused an access");
  }
  return cycles;
}

void Controller::occupy(Unit buffer, const OccupancyExtension& change) {
  memory(buffer, tlm::TLM_IGNORE_COMMAND, 0, 0, change);
}

void Controller::advance(uint64_t cycles) {
  local_ += cycles;
  cycle_ += cycles;
  if (current_stage_ >= 0) {
    stage_cycles_[current_stage_] += cycles;
    stats_.busy(cycles);
  }
  if (tracer_) tracer_->value(kTraceOp, now(), kNone);
}

void Controller::join_heads() {
  issue_update(1);  // the heads' streams end here
  issue_update(2);
  const uint64_t slower = std::max(head_cycles_[0], head_cycles_[1]);
  head_cycles_ = {0, 0};
  if (slower > 0) advance(slower);
}

void Controller::flush_updates() {
  join_heads();
  issue_update(0);
}

void Controller::close_stage() {
  flush_updates();
  if (current_stage_ >= 0) {  // what td3's buffer plan says is dead now
    OccupancyExtension dead;
    dead.release = dying_[current_stage_];
    dying_[current_stage_] = 0;
    occupy(Unit::intermediate_buffer, dead);
  }
  current_stage_ = -1;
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

void Controller::stage(Stage s) {
  close_stage();
  if (training_ && !serving_decision_) serve_decision_before(s);
  begin_stage(s);
}

void Controller::begin_stage(Stage s) {
  current_stage_ = static_cast<int>(s);
  if (tracer_) {
    tracer_->value(kTracePhase, now(), static_cast<uint64_t>(td3::phase_of(s)) + 1);
    tracer_->value(kTraceStage, now(), static_cast<uint64_t>(s) + 1);
  }
}

void Controller::run(const td3::Program& program) {
  struct Issue {
    Controller& c;
    void operator()(Stage s) const { c.stage(s); }
    void operator()(const td3::GemmOp& g) const { c.gemm(g); }
    void operator()(const td3::LossOp& l) const { c.loss(l.fp); }
    void operator()(const td3::UpdateOp& u) const { c.update(u.fp); }
    void operator()(const td3::NoiseOp& n) const { c.noise(n); }
    void operator()(const td3::SampleOp& s) const { c.sample(s); }
  };
  for (const td3::Op& op : program) std::visit(Issue{*this}, op);
}

void Controller::gemm(const td3::GemmOp& g) {
  const bool beside = parallel_heads_ && g.head >= 0;  // runs beside the other head
  const int stream = beside ? g.head + 1 : 0;
  // The delta below the stream's open layer reads that layer's weights: the WUU waits for it.
  OpenUpdate& open = open_updates_[stream];
  const bool reads_open = open.open && g.kind == td3::GemmKind::backward && g.net == open.net &&
                          g.k == open.cols && g.n == open.rows;
  if (!reads_open) issue_update(stream);
  if (beside) {
    issue_update(0);  // the heads fork: the stream before them moves on
  } else {
    join_heads();
  }
  const uint64_t at = beside ? head_cycles_[g.head] : 0;  // the op's start within the request
  if (tracer_) {
    tracer_->value(kTraceOp, now() + clock_.time(at), kForward + static_cast<uint64_t>(g.kind));
  }
  OpExtension& op = op_.ext();
  op.kind = OpExtension::Kind::convert;
  const bool bfp_a = is_bfp(g.format.left);
  const bool bfp_b = is_bfp(g.format.right);
  op.elements = (bfp_a ? g.m * g.k : 0) + (bfp_b ? g.k * g.n : 0);
  const uint64_t convert = op.elements > 0 ? send(Unit::fp_bfp_converter, at) : 0;

  op.kind = OpExtension::Kind::gemm;
  op.gemm = g;
  const uint64_t compute_cycles = send(Unit::systolic_array, at);

  // Operands: A streams from the intermediate buffer, once per weight tile (the array's
  // traffic); B is the stationary weight matrix (FW, BP) or, for a weight gradient, the deltas,
  // also intermediate. C: intermediate or gradient, with the partial blocks that the tiles split
  // leaves written there and read back to be added.
  const bool grad = g.kind == td3::GemmKind::gradient;
  const int64_t a_bytes = op.traffic.a_words * kWord, b_bytes = g.k * g.n * kWord,
                c_bytes = g.m * g.n * kWord, partial_bytes = op.traffic.partial_words * kWord;
  const Unit result = grad ? Unit::gradient_buffer : Unit::intermediate_buffer;
  uint64_t slowest = std::max(convert, compute_cycles);
  if (grad) {
    const uint64_t read =
        memory(Unit::intermediate_buffer, tlm::TLM_READ_COMMAND, a_bytes + b_bytes, at);
    const uint64_t written =
        memory(result, tlm::TLM_WRITE_COMMAND, c_bytes + partial_bytes, at, filling(c_bytes));
    slowest =
        std::max({slowest, read,
                  written + memory(result, tlm::TLM_READ_COMMAND, partial_bytes, at + written)});
  } else {
    const uint64_t read = memory(Unit::intermediate_buffer, tlm::TLM_READ_COMMAND, a_bytes, at);
    const uint64_t written = memory(Unit::intermediate_buffer, tlm::TLM_WRITE_COMMAND,
                                    c_bytes + partial_bytes, at + read, filling(c_bytes));
    const uint64_t added = memory(Unit::intermediate_buffer, tlm::TLM_READ_COMMAND, partial_bytes,
                                  at + read + written);
    slowest = std::max({slowest, read + written + added,
                        memory(Unit::weight_buffer, tlm::TLM_READ_COMMAND, b_bytes, at)});
    if (const auto dies = td3::results_die_after(static_cast<Stage>(current_stage_))) {
      dying_[static_cast<int>(*dies)] += c_bytes;
    }
  }
  if (beside) {
    head_cycles_[g.head] += slowest;
  } else {
    advance(slowest);
  }
  const uint64_t end = cycle_ + (beside ? head_cycles_[g.head] : 0);
  if (reads_open) {
    open.ready = end;
    issue_update(stream);
  }
  if (grad && weight_update_ == WeightUpdate::layerwise) open = {true, g.net, g.m, g.n, end};
}

void Controller::issue_update(int stream) {
  OpenUpdate& u = open_updates_[stream];
  if (!u.open) return;
  u.open = false;
  const int64_t params = u.rows * u.cols + u.cols;  // the layer's weights and biases it trains
  const uint64_t start = std::max(u.ready, wuu_free_);
  if (start < cycle_) throw std::logic_error("controller: a layer reached the WUU late");
  const uint64_t offset = start - cycle_;
  OpExtension& op = op_.ext();
  op.kind = OpExtension::Kind::fp;
  op.fp = td3::optimizer_op(datapath_.config().optimizer, u.net, params);
  const uint64_t unit = send(Unit::wuu, offset);
  wuu_free_ = start + std::max(unit, update_traffic(op.fp, offset));
  issued_[static_cast<int>(u.net)] += params;
}

uint64_t Controller::update_traffic(const td3::FpOp& f, uint64_t offset) {
  // The gradients come from the gradient buffer (and are dead after the step); everything else
  // (θ, optimizer state, target weights) lives in the weight buffer.
  const int64_t weight_words = f.words_read - f.gradient_words;
  const uint64_t grads = memory(Unit::gradient_buffer, tlm::TLM_READ_COMMAND,
                                f.elements * f.gradient_words * kWord, offset);
  const uint64_t weight_reads =
      memory(Unit::weight_buffer, tlm::TLM_READ_COMMAND, f.elements * weight_words * kWord, offset);
  const uint64_t weights =
      weight_reads + memory(Unit::weight_buffer, tlm::TLM_WRITE_COMMAND,
                            f.elements * f.words_written * kWord, offset + weight_reads);
  return std::max(grads, weights);
}

void Controller::loss(const td3::FpOp& f) {
  flush_updates();
  if (tracer_) tracer_->value(kTraceOp, now(), kLoss);
  OpExtension& op = op_.ext();
  op.kind = OpExtension::Kind::fp;
  op.fp = f;
  const uint64_t unit = send(Unit::loss_unit);
  const uint64_t read =
      memory(Unit::intermediate_buffer, tlm::TLM_READ_COMMAND, f.elements * f.words_read * kWord);
  const uint64_t mem = read + memory(Unit::intermediate_buffer, tlm::TLM_WRITE_COMMAND,
                                     f.elements * f.words_written * kWord, read);
  advance(std::max(unit, mem));
}

void Controller::update(const td3::FpOp& f) {
  flush_updates();  // the last open layer goes to the WUU
  if (tracer_) tracer_->value(kTraceOp, now(), kUpdate);
  const bool optimizer = f.gradient_words > 0;
  int64_t& issued = issued_[static_cast<int>(f.net)];
  if (optimizer && issued > 0) {  // layerwise: the WUU has had this net's layers during BP
    if (issued != f.elements) {
      throw std::logic_error("controller: the layers given to the WUU during BP hold " +
                             std::to_string(issued) + " parameters, the update " +
                             std::to_string(f.elements));
    }
    issued = 0;
    occupy(Unit::gradient_buffer, draining());
    advance(wuu_free_ > cycle_ ? wuu_free_ - cycle_ : 0);  // what is left of the WUU's work
    return;
  }
  OpExtension& op = op_.ext();
  op.kind = OpExtension::Kind::fp;
  op.fp = f;
  const uint64_t unit = send(Unit::wuu);
  const uint64_t traffic = update_traffic(f, 0);
  if (optimizer) occupy(Unit::gradient_buffer, draining());
  advance(std::max(unit, traffic));
}

void Controller::noise(const td3::NoiseOp& n) {
  flush_updates();
  if (tracer_) tracer_->value(kTraceOp, now(), kNoise);
  OpExtension& op = op_.ext();
  op.kind = OpExtension::Kind::noise;
  op.noise = n;
  advance(send(Unit::lfsr_noise));
}

void Controller::sample(const td3::SampleOp& s) {
  flush_updates();
  if (tracer_) {
    tracer_->value(kTraceOp, now(), kSample);
    tracer_->value(kTraceHbmBytes, now(), s.transitions * s.bytes_per_transition);
  }
  OpExtension& op = op_.ext();
  op.kind = OpExtension::Kind::sample;
  op.sample = s;
  const uint64_t hbm_cycles = send(Unit::hbm_replay_buffer);
  const int64_t bytes = s.transitions * s.bytes_per_transition;
  const uint64_t write =
      memory(Unit::intermediate_buffer, tlm::TLM_WRITE_COMMAND, bytes, 0, filling(bytes));
  if (tracer_) tracer_->value(kTraceHbmBytes, now() + clock_.time(hbm_cycles), 0);
  advance(std::max(hbm_cycles, write));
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
  const bool posted = flow_ == Flow::overlapped;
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
      store(c);
      break;
    case Command::Kind::train:
      train();
      break;
    case Command::Kind::fence:
      break;
  }
  complete(c);
}

void Controller::decide(Command& c, bool within_training) {
  const size_t obs_bytes = c.data.size() * sizeof(float);
  begin_stage(Stage::decision);
  advance(
      memory(Unit::intermediate_buffer, tlm::TLM_WRITE_COMMAND, static_cast<int64_t>(obs_bytes)));
  close_stage();
  serving_decision_ = true;
  std::vector<float> a;
  run(datapath_.decide(c.data, c.kind == Command::Kind::random, a));
  close_stage();
  serving_decision_ = false;
  if (!within_training) {
    occupy(Unit::intermediate_buffer, draining());
    dying_ = {};
  }
  std::memcpy(c.reply, a.data(), a.size() * sizeof(float));
}

void Controller::store(const Command& c) {
  begin_stage(Stage::store);
  const int64_t bytes = static_cast<int64_t>(c.data.size() * sizeof(float));
  if (tracer_) tracer_->value(kTraceHbmBytes, now(), static_cast<uint64_t>(bytes));
  tlm::tlm_generic_payload& p = memory_payload_;
  p.set_command(tlm::TLM_WRITE_COMMAND);
  p.set_address(HbmReplayBuffer::kTransitionAddress);
  p.set_data_ptr(reinterpret_cast<unsigned char*>(const_cast<float*>(c.data.data())));
  p.set_data_length(static_cast<unsigned int>(bytes));
  p.set_response_status(tlm::TLM_INCOMPLETE_RESPONSE);
  const uint64_t cycles = transport(Unit::hbm_replay_buffer, p, 0);
  if (p.get_response_status() != tlm::TLM_OK_RESPONSE) {
    throw std::runtime_error("controller: the HBM replay buffer refused a transition");
  }
  if (tracer_) tracer_->value(kTraceHbmBytes, now() + clock_.time(cycles), 0);
  advance(cycles);
  close_stage();
}

void Controller::train() {
  training_ = true;
  updates_actor_ = datapath_.next_train_updates_actor();
  run(datapath_.train());
  close_stage();
  training_ = false;
  occupy(Unit::intermediate_buffer, draining());
  dying_ = {};
  advance(0);
}

void Controller::serve_decision_before(Stage next) {
  if (flow_ != Flow::overlapped || !td3::policy_settled(next, updates_actor_)) return;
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
