#include "modules/timeline.h"

#include "modules/units/hbm_replay_buffer.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace td3sim::modules {

using td3::Stage;

namespace {

constexpr int64_t kWord = sizeof(float);

bool is_bfp(const numerics::NumberFormat& f) {
  return f.kind != numerics::Kind::fp32;
}

Occupancy filling(int64_t bytes) {
  Occupancy o;
  o.fill = bytes;
  return o;
}

Occupancy draining() {
  Occupancy o;
  o.drain = true;
  return o;
}

}  // namespace

Timeline::Timeline(const Targets& units, Observer& observer, const td3::OptimizerConfig& optimizer,
                   bool parallel_heads, WeightUpdate weight_update)
    : units_(units),
      observer_(observer),
      optimizer_(optimizer),
      parallel_heads_(parallel_heads),
      weight_update_(weight_update) {}

Unit GemmTiming::bound() const {
  int most = 0;
  for (int u = 1; u < kUnitCount; ++u) {
    if (unit_cycles[u] > unit_cycles[most]) most = u;
  }
  return static_cast<Unit>(most);
}

void Timeline::advance(uint64_t cycles) {
  cycle_ += cycles;
  if (stage_ >= 0) stage_cycles_[stage_] += cycles;
  observer_.advanced(cycles, stage_);
}

// ---- the transactions ------------------------------------------------------------------------

uint64_t Timeline::send(Unit u) {
  uint64_t cycles = 0;
  if (units_[static_cast<size_t>(index(u))]->op(request_, cycles) != Status::ok) {
    throw std::runtime_error(std::string("timeline: ") + unit_name(u) + " refused an op");
  }
  return cycles;
}

uint64_t Timeline::convert(int64_t elements, uint64_t offset) {
  request_.kind = OpRequest::Kind::convert;
  request_.offset = offset;
  request_.elements = elements;
  return send(Unit::fp_bfp_converter);
}

uint64_t Timeline::fp(Unit unit, const td3::FpOp& f, uint64_t offset) {
  request_.kind = OpRequest::Kind::fp;
  request_.offset = offset;
  request_.fp = f;
  return send(unit);
}

uint64_t Timeline::memory(Unit buffer, bool write, int64_t bytes, uint64_t offset,
                          const Occupancy& occupancy) {
  if (bytes <= 0 && !occupancy.any()) return 0;
  Access a;
  a.command =
      bytes <= 0 ? Access::Command::none : (write ? Access::Command::write : Access::Command::read);
  a.offset = offset;
  a.bytes = std::max<int64_t>(bytes, 0);
  a.occupancy = occupancy;
  uint64_t cycles = 0;
  if (units_[static_cast<size_t>(index(buffer))]->access(a, cycles) != Status::ok) {
    throw std::runtime_error(std::string("timeline: ") + unit_name(buffer) + " refused an access");
  }
  return cycles;
}

uint64_t Timeline::store(const std::vector<float>& transition) {
  Access a;
  a.command = Access::Command::write;
  a.address = HbmReplayBuffer::kTransitionAddress;
  a.data = reinterpret_cast<const unsigned char*>(transition.data());
  a.bytes = static_cast<int64_t>(transition.size() * sizeof(float));
  uint64_t cycles = 0;
  if (units_[static_cast<size_t>(index(Unit::hbm_replay_buffer))]->access(a, cycles) !=
      Status::ok) {
    throw std::runtime_error("timeline: the HBM replay buffer refused a transition");
  }
  return cycles;
}

void Timeline::begin_stage(Stage s) {
  stage_ = static_cast<int>(s);
}

void Timeline::close_stage() {
  flush_updates();
  if (stage_ >= 0) {  // what td3's buffer plan says is dead now
    Occupancy dead;
    dead.release = dying_[stage_];
    dying_[stage_] = 0;
    memory(Unit::intermediate_buffer, false, 0, 0, dead);
  }
  stage_ = -1;
}

void Timeline::drain() {
  memory(Unit::intermediate_buffer, false, 0, 0, draining());
  dying_ = {};
}

void Timeline::join_heads() {
  issue_update(1);  // the heads' streams end here
  issue_update(2);
  const uint64_t slower = std::max(head_cycles_[0], head_cycles_[1]);
  head_cycles_ = {0, 0};
  if (slower > 0) advance(slower);
}

void Timeline::flush_updates() {
  join_heads();
  issue_update(0);
}

void Timeline::gemm(const td3::GemmOp& g) {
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
  const uint64_t at = beside ? head_cycles_[g.head] : 0;  // the op's start within the present
  observer_.op_begins(static_cast<OpCode>(kForward + static_cast<uint64_t>(g.kind)), at);
  const int64_t converted =
      (is_bfp(g.format.left) ? g.m * g.k : 0) + (is_bfp(g.format.right) ? g.k * g.n : 0);
  const uint64_t converting = converted > 0 ? convert(converted, at) : 0;
  request_.kind = OpRequest::Kind::gemm;
  request_.offset = at;
  request_.gemm = g;
  const uint64_t compute = send(Unit::systolic_array);
  const GemmTraffic traffic = request_.traffic;

  // Operands: A streams from the intermediate buffer, once per weight tile (the array's
  // traffic); B is the stationary weight matrix (FW, BP) or, for a weight gradient, the deltas,
  // also intermediate. C: intermediate or gradient, with the partial blocks that the tiles split
  // leaves written there and read back to be added.
  const bool grad = g.kind == td3::GemmKind::gradient;
  const int64_t a_bytes = traffic.a_words * kWord, b_bytes = g.k * g.n * kWord,
                c_bytes = g.m * g.n * kWord, partial_bytes = traffic.partial_words * kWord;
  const Unit result = grad ? Unit::gradient_buffer : Unit::intermediate_buffer;
  GemmTiming timing;
  timing.op = g;
  timing.stage = stage_;
  timing.unit_cycles[index(Unit::fp_bfp_converter)] = converting;
  timing.unit_cycles[index(Unit::systolic_array)] = compute;
  uint64_t slowest = std::max(converting, compute);
  if (grad) {
    const uint64_t read = memory(Unit::intermediate_buffer, false, a_bytes + b_bytes, at);
    const uint64_t written = memory(result, true, c_bytes + partial_bytes, at, filling(c_bytes));
    const uint64_t gradient = written + memory(result, false, partial_bytes, at + written);
    slowest = std::max({slowest, read, gradient});
    timing.unit_cycles[index(Unit::intermediate_buffer)] = read;
    timing.unit_cycles[index(Unit::gradient_buffer)] = gradient;
  } else {
    const uint64_t read = memory(Unit::intermediate_buffer, false, a_bytes, at);
    const uint64_t written = memory(Unit::intermediate_buffer, true, c_bytes + partial_bytes,
                                    at + read, filling(c_bytes));
    const uint64_t added =
        memory(Unit::intermediate_buffer, false, partial_bytes, at + read + written);
    const uint64_t weights = memory(Unit::weight_buffer, false, b_bytes, at);
    slowest = std::max({slowest, read + written + added, weights});
    timing.unit_cycles[index(Unit::intermediate_buffer)] = read + written + added;
    timing.unit_cycles[index(Unit::weight_buffer)] = weights;
    if (stage_ >= 0) {
      if (const auto dies = td3::results_die_after(static_cast<Stage>(stage_))) {
        dying_[static_cast<int>(*dies)] += c_bytes;
      }
    }
  }
  timing.cycles = slowest;
  timing.bytes = a_bytes + b_bytes + c_bytes + 2 * partial_bytes;  // the partials: out and back
  observer_.gemm_timed(timing);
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

void Timeline::issue_update(int stream) {
  OpenUpdate& u = open_updates_[stream];
  if (!u.open) return;
  u.open = false;
  const int64_t params = u.rows * u.cols + u.cols;  // the layer's weights and biases it trains
  const uint64_t start = std::max(u.ready, wuu_free_);
  if (start < cycle_) throw std::logic_error("timeline: a layer reached the WUU late");
  const uint64_t offset = start - cycle_;
  const td3::FpOp op = td3::optimizer_op(optimizer_, u.net, params);
  const uint64_t unit = fp(Unit::wuu, op, offset);
  wuu_free_ = start + std::max(unit, update_traffic(op, offset));
  issued_[static_cast<int>(u.net)] += params;
}

uint64_t Timeline::update_traffic(const td3::FpOp& f, uint64_t offset) {
  // The gradients come from the gradient buffer (and are dead after the step); everything else
  // (θ, optimizer state, target weights) lives in the weight buffer.
  const int64_t weight_words = f.words_read - f.gradient_words;
  const uint64_t grads =
      memory(Unit::gradient_buffer, false, f.elements * f.gradient_words * kWord, offset);
  const uint64_t weight_reads =
      memory(Unit::weight_buffer, false, f.elements * weight_words * kWord, offset);
  const uint64_t weights =
      weight_reads + memory(Unit::weight_buffer, true, f.elements * f.words_written * kWord,
                            offset + weight_reads);
  return std::max(grads, weights);
}

void Timeline::loss(const td3::FpOp& f) {
  flush_updates();
  observer_.op_begins(kLoss, 0);
  const uint64_t unit = fp(Unit::loss_unit, f, 0);
  const uint64_t read =
      memory(Unit::intermediate_buffer, false, f.elements * f.words_read * kWord, 0);
  const uint64_t mem =
      read + memory(Unit::intermediate_buffer, true, f.elements * f.words_written * kWord, read);
  advance(std::max(unit, mem));
}

void Timeline::update(const td3::FpOp& f) {
  flush_updates();  // the last open layer goes to the WUU
  observer_.op_begins(kUpdate, 0);
  const bool optimizer = f.gradient_words > 0;
  int64_t& issued = issued_[static_cast<int>(f.net)];
  if (optimizer && issued > 0) {  // layerwise: the WUU has had this net's layers during BP
    if (issued != f.elements) {
      throw std::logic_error("timeline: the layers given to the WUU during BP hold " +
                             std::to_string(issued) + " parameters, the update " +
                             std::to_string(f.elements));
    }
    issued = 0;
    memory(Unit::gradient_buffer, false, 0, 0, draining());
    advance(wuu_free_ > cycle_ ? wuu_free_ - cycle_ : 0);  // what is left of the WUU's work
    return;
  }
  const uint64_t unit = fp(Unit::wuu, f, 0);
  const uint64_t traffic = update_traffic(f, 0);
  if (optimizer) memory(Unit::gradient_buffer, false, 0, 0, draining());
  advance(std::max(unit, traffic));
}

void Timeline::noise(const td3::NoiseOp& n) {
  flush_updates();
  observer_.op_begins(kNoise, 0);
  request_.kind = OpRequest::Kind::noise;
  request_.offset = 0;
  request_.noise = n;
  advance(send(Unit::lfsr_noise));
}

void Timeline::sample(const td3::SampleOp& s) {
  flush_updates();
  observer_.op_begins(kSample, 0);
  request_.kind = OpRequest::Kind::sample;
  request_.offset = 0;
  request_.sample = s;
  const uint64_t hbm = send(Unit::hbm_replay_buffer);
  const int64_t bytes = s.transitions * s.bytes_per_transition;
  const uint64_t write = memory(Unit::intermediate_buffer, true, bytes, 0, filling(bytes));
  advance(std::max(hbm, write));
}

}  // namespace td3sim::modules
