#pragma once
// hbm_replay_buffer: the replay buffer in the U50's HBM. The transitions live here: the storage
// is the agent's ReplayBuffer (td3/replay_buffer.h), so the golden agent and this module see one
// copy; in the timing-only mode there is none, and a stored transition is timed and counted
// only. Contract:
//  - write at kTransitionAddress: one packed transition (s, a, r, s', terminated as fp32) is
//    appended; latency + ceil(bytes / bytes_per_cycle) cycles on one channel;
//  - an OpExtension of kind sample: B random transitions read, spread over the channels:
//    latency + ceil(B / channels) · ceil(bytes_per_transition / bytes_per_cycle) cycles (the data
//    are gathered by the agent's own code from this same storage);
//  - debug: zero-time reads and writes of the raw storage, laid out as the regions
//    s | a | r | s' | terminated, each capacity × width fp32 values (checkpoints, tests).
// Not modelled: bank conflicts, refresh, the HBM controller's reordering.

#include <cstdint>
#include <string>
#include <vector>

#include "modules/params.h"
#include "modules/unit.h"
#include "modules/unit_model.h"
#include "td3/replay_buffer.h"

namespace td3sim::modules {

class HbmReplayBuffer : public UnitModel {
 public:
  static constexpr uint64_t kTransitionAddress = 0;

  // A ring of the context's replay_capacity transitions of its dimensions; its storage holds
  // them (null: none). Throws std::invalid_argument when the ring does not fit in capacity_gib.
  HbmReplayBuffer(const std::string& name, const HbmConfig& config, const UnitContext& context);

  uint64_t write_cycles(int64_t bytes) const;
  uint64_t sample_cycles(int64_t transitions, int64_t bytes_per_transition) const;
  int64_t transition_bytes() const;
  int64_t storage_bytes() const;  // the whole ring
  int64_t occupancy_bytes() const;
  Resources resources(const Costing&) const override { return {}; }  // in the shell
  double energy_pj(const Counts& n, const Costing& k) const override {
    return (of(n, Counter::bytes_read) + of(n, Counter::bytes_written)) * k.energy.hbm_pj_per_byte;
  }

  Status op(OpRequest& r, uint64_t& cycles) override;         // kind sample
  Status access(const Access& a, uint64_t& cycles) override;  // a transition's write
  Status debug(bool write, uint64_t address, unsigned char* data, size_t bytes,
               size_t& done) override;

 private:
  HbmConfig config_;
  int64_t capacity_;
  int obs_dim_, act_dim_;
  td3::ReplayBuffer* storage_;
  int64_t stored_ = 0;             // transitions written since the start (timing only: no storage)
  std::vector<float> transition_;  // the packed transition being stored
};

}  // namespace td3sim::modules
