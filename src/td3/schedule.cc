#include "td3/schedule.h"

namespace td3sim::td3 {

Phase phase_of(Stage s) {
  switch (s) {
    case Stage::decision:
      return Phase::decision;
    case Stage::store:
    case Stage::sample:
      return Phase::sample;
    case Stage::target_actor_fw:
    case Stage::target_critic_fw:
    case Stage::critic_fw:
    case Stage::actor_fw:
      return Phase::forward;
    case Stage::critic_loss:
    case Stage::actor_loss:
      return Phase::loss;
    case Stage::critic_bp:
    case Stage::actor_bp:
      return Phase::backward;
    case Stage::critic_wu:
    case Stage::actor_wu:
      return Phase::weight_update;
    case Stage::target_sync:
      return Phase::target_sync;
  }
  return Phase::decision;
}

const char* stage_name(Stage s) {
  static const char* const names[kStageCount] = {
      "decision",   "store",       "sample",    "target_actor_fw", "target_critic_fw",
      "critic_fw",  "critic_loss", "critic_bp", "critic_wu",       "actor_fw",
      "actor_loss", "actor_bp",    "actor_wu",  "target_sync"};
  return names[static_cast<int>(s)];
}

const char* phase_name(Phase p) {
  static const char* const names[kPhaseCount] = {
      "decision", "sample", "forward", "backward", "loss", "weight_update", "target_sync"};
  return names[static_cast<int>(p)];
}

const char* net_name(Net n) {
  static const char* const names[kNetCount] = {"actor", "actor_target", "critic", "critic_target"};
  return names[static_cast<int>(n)];
}

}  // namespace td3sim::td3
