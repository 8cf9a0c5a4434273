#pragma once
// What every modelled unit reports: the cycles it was busy and how many of each action it did
// (MACs, words, bytes, fp32 operations: the inputs of the power model).

#include <cstdint>
#include <map>
#include <string>

namespace td3sim::modules {

class UnitStats {
 public:
  void busy(uint64_t cycles) { busy_cycles_ += cycles; }
  void count(const std::string& action, uint64_t n) { actions_[action] += n; }

  uint64_t busy_cycles() const { return busy_cycles_; }
  const std::map<std::string, uint64_t>& actions() const { return actions_; }
  uint64_t action(const std::string& name) const {
    const auto it = actions_.find(name);
    return it == actions_.end() ? 0 : it->second;
  }
  // Checkpoints carry the counters on.
  void restore(uint64_t busy_cycles, std::map<std::string, uint64_t> actions) {
    busy_cycles_ = busy_cycles;
    actions_ = std::move(actions);
  }

 private:
  uint64_t busy_cycles_ = 0;
  std::map<std::string, uint64_t> actions_;
};

}  // namespace td3sim::modules
