#include "modules/units/hbm_replay_buffer.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "modules/ceil_div.h"

namespace td3sim::modules {

HbmReplayBuffer::HbmReplayBuffer(const std::string& name, const HbmConfig& config,
                                 const UnitContext& context)
    : UnitModel(name),
      config_(config),
      capacity_(context.replay_capacity),
      obs_dim_(context.obs_dim),
      act_dim_(context.act_dim),
      storage_(context.storage) {
  if (config.channels < 1 || config.bytes_per_cycle < 1 || config.latency < 0) {
    throw std::invalid_argument("hbm: channels and bytes_per_cycle >= 1, latency >= 0");
  }
  const double gib = config.capacity_gib * 1024.0 * 1024.0 * 1024.0;
  if (static_cast<double>(storage_bytes()) > gib) {
    throw std::invalid_argument("hbm: a replay buffer of " + std::to_string(capacity_) +
                                " transitions (" + std::to_string(storage_bytes()) +
                                " bytes) does not fit in capacity_gib");
  }
}

int64_t HbmReplayBuffer::transition_bytes() const {
  return static_cast<int64_t>(sizeof(float)) * td3::transition_words(obs_dim_, act_dim_);
}

int64_t HbmReplayBuffer::storage_bytes() const {
  return capacity_ * transition_bytes();
}

int64_t HbmReplayBuffer::occupancy_bytes() const {
  const int64_t held = storage_ ? int64_t{storage_->size()} : std::min(stored_, capacity_);
  return held * transition_bytes();
}

uint64_t HbmReplayBuffer::write_cycles(int64_t bytes) const {
  return static_cast<uint64_t>(config_.latency + ceil_div(bytes, config_.bytes_per_cycle));
}

uint64_t HbmReplayBuffer::sample_cycles(int64_t transitions, int64_t bytes_per_transition) const {
  if (transitions <= 0) return 0;
  return static_cast<uint64_t>(config_.latency +
                               ceil_div(transitions, config_.channels) *
                                   ceil_div(bytes_per_transition, config_.bytes_per_cycle));
}

Status HbmReplayBuffer::op(OpRequest& r, uint64_t& cycles) {
  if (r.kind != OpRequest::Kind::sample) return Status::address_error;
  const int64_t bytes = r.sample.transitions * r.sample.bytes_per_transition;
  cycles = sample_cycles(r.sample.transitions, r.sample.bytes_per_transition);
  stats_.count(Counter::bytes_read, static_cast<uint64_t>(bytes));
  stats_.busy(cycles);
  return Status::ok;
}

Status HbmReplayBuffer::access(const Access& a, uint64_t& cycles) {
  if (a.command != Access::Command::write || a.address != kTransitionAddress ||
      a.bytes != transition_bytes()) {
    return Status::address_error;
  }
  if (storage_) {
    std::vector<float>& t = transition_;  // the payload's bytes need not be aligned for floats
    t.resize(static_cast<size_t>(transition_bytes() / 4));
    std::memcpy(t.data(), a.data, static_cast<size_t>(a.bytes));
    storage_->add_packed(t.data());
  }
  ++stored_;
  cycles = write_cycles(a.bytes);
  stats_.count(Counter::bytes_written, static_cast<uint64_t>(a.bytes));
  stats_.busy(cycles);
  return Status::ok;
}

Status HbmReplayBuffer::debug(bool write, uint64_t address, unsigned char* data, size_t bytes,
                              size_t& done) {
  done = 0;
  if (!storage_) return Status::address_error;
  td3::ReplayBuffer& replay = *storage_;
  std::vector<float>* regions[] = {&replay.s(), &replay.a(), &replay.r(), &replay.s2(),
                                   &replay.terminated()};
  size_t left = bytes;
  for (std::vector<float>* r : regions) {
    const uint64_t size = r->size() * sizeof(float);
    if (address < size && left > 0) {
      const size_t n = static_cast<size_t>(std::min<uint64_t>(left, size - address));
      auto* base = reinterpret_cast<unsigned char*>(r->data()) + address;
      if (write) {
        std::memcpy(base, data + done, n);
      } else {
        std::memcpy(data + done, base, n);
      }
      done += n, left -= n, address = 0;
    } else {
      address -= std::min(address, size);
    }
  }
  return done == bytes ? Status::ok : Status::address_error;
}

}  // namespace td3sim::modules
