#include "modules/hbm_replay_buffer.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "modules/ceil_div.h"

namespace td3sim::modules {

HbmReplayBuffer::HbmReplayBuffer(sc_core::sc_module_name name, const HbmConfig& config,
                                 const ClockDomain& clock, int64_t capacity, int obs_dim,
                                 int act_dim, td3::ReplayBuffer* storage)
    : UnitModule(name, clock),
      config_(config),
      capacity_(capacity),
      obs_dim_(obs_dim),
      act_dim_(act_dim),
      storage_(storage) {
  if (config.channels < 1 || config.bytes_per_cycle < 1 || config.latency < 0) {
    throw std::invalid_argument("hbm: channels and bytes_per_cycle >= 1, latency >= 0");
  }
  const double gib = config.capacity_gib * 1024.0 * 1024.0 * 1024.0;
  if (static_cast<double>(storage_bytes()) > gib) {
    throw std::invalid_argument("hbm: a replay buffer of " + std::to_string(capacity) +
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

void HbmReplayBuffer::transport(tlm::tlm_generic_payload& trans, sc_core::sc_time& delay) {
  OpExtension* op = nullptr;
  trans.get_extension(op);
  uint64_t cycles = 0;
  if (op && op->kind == OpExtension::Kind::sample) {
    const int64_t bytes = op->sample.transitions * op->sample.bytes_per_transition;
    cycles = sample_cycles(op->sample.transitions, op->sample.bytes_per_transition);
    stats_.count(Counter::bytes_read, static_cast<uint64_t>(bytes));
    op->cycles = cycles;
  } else if (trans.is_write() && trans.get_address() == kTransitionAddress &&
             trans.get_data_length() == transition_bytes()) {
    if (storage_) {
      std::vector<float>& t = transition_;  // the payload's bytes need not be aligned for floats
      t.resize(static_cast<size_t>(transition_bytes() / 4));
      std::memcpy(t.data(), trans.get_data_ptr(), trans.get_data_length());
      storage_->add_packed(t.data());
    }
    ++stored_;
    cycles = write_cycles(trans.get_data_length());
    stats_.count(Counter::bytes_written, trans.get_data_length());
  } else {
    trans.set_response_status(tlm::TLM_ADDRESS_ERROR_RESPONSE);
    return;
  }
  stats_.busy(cycles);
  delay += clock_.time(cycles);
  trans.set_response_status(tlm::TLM_OK_RESPONSE);
}

unsigned int HbmReplayBuffer::debug_transport(tlm::tlm_generic_payload& trans) {
  if (!storage_) {
    trans.set_response_status(tlm::TLM_ADDRESS_ERROR_RESPONSE);
    return 0;
  }
  td3::ReplayBuffer& replay = *storage_;
  std::vector<float>* regions[] = {&replay.s(), &replay.a(), &replay.r(), &replay.s2(),
                                   &replay.terminated()};
  uint64_t address = trans.get_address();
  unsigned char* data = trans.get_data_ptr();
  unsigned int left = trans.get_data_length(), done = 0;
  for (std::vector<float>* r : regions) {
    const uint64_t size = r->size() * sizeof(float);
    if (address < size && left > 0) {
      const unsigned int n = static_cast<unsigned int>(std::min<uint64_t>(left, size - address));
      auto* base = reinterpret_cast<unsigned char*>(r->data()) + address;
      if (trans.is_read()) {
        std::memcpy(data + done, base, n);
      } else {
        std::memcpy(base, data + done, n);
      }
      done += n, left -= n, address = 0;
    } else {
      address -= std::min(address, size);
    }
  }
  trans.set_response_status(done == trans.get_data_length() ? tlm::TLM_OK_RESPONSE
                                                            : tlm::TLM_ADDRESS_ERROR_RESPONSE);
  return done;
}

}  // namespace td3sim::modules
