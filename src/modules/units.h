#pragma once
// The units of the accelerator, listed once. Each entry is a role the timeline gives work to (a
// value of Unit: the index of its target, of the controller's initiator socket and of its busy
// trace signal; its name is that of its module, of its entry in reports and checkpoints, and of
// its trace signal), the model that plays it (a UnitModel in src/modules/units/) and the
// HwConfig section of its parameters (hw.<section>). The count, the names and the construction
// follow from the list: the Accelerator builds each model as Model(name, hw.section, context),
// the SystemC top a shell around each. Adding a unit: its model in src/modules/units/ (built by
// its folder's glob), its include and entry here, its parameters' section (config.h, schema.h)
// and its use in the timeline (docs/accelerator.md, "Extending: adding a unit").

#include "modules/units/bram_buffer.h"
#include "modules/units/fp_bfp_converter.h"
#include "modules/units/fp_unit.h"
#include "modules/units/hbm_replay_buffer.h"
#include "modules/units/lfsr_noise.h"
#include "modules/units/systolic_array.h"

// X(role, model, parameters' section)
#define TD3SIM_UNITS(X)                                   \
  X(systolic_array, SystolicArray, array)                 \
  X(fp_bfp_converter, FpBfpConverter, converter)          \
  X(loss_unit, FpUnit, loss_unit)                         \
  X(wuu, FpUnit, wuu)                                     \
  X(lfsr_noise, LfsrNoise, noise)                         \
  X(hbm_replay_buffer, HbmReplayBuffer, hbm)              \
  X(weight_buffer, BramBuffer, weight_buffer)             \
  X(intermediate_buffer, BramBuffer, intermediate_buffer) \
  X(gradient_buffer, BramBuffer, gradient_buffer)

namespace td3sim::modules {

enum class Unit {
#define TD3SIM_UNIT_VALUE(name, model, section) name,
  TD3SIM_UNITS(TD3SIM_UNIT_VALUE)
#undef TD3SIM_UNIT_VALUE
};

#define TD3SIM_UNIT_ONE(name, model, section) +1
inline constexpr int kUnitCount = 0 TD3SIM_UNITS(TD3SIM_UNIT_ONE);
#undef TD3SIM_UNIT_ONE

inline const char* unit_name(Unit u) {
#define TD3SIM_UNIT_NAME(name, model, section) #name,
  static const char* const names[kUnitCount] = {TD3SIM_UNITS(TD3SIM_UNIT_NAME)};
#undef TD3SIM_UNIT_NAME
  return names[static_cast<int>(u)];
}

inline int index(Unit u) {
  return static_cast<int>(u);
}

}  // namespace td3sim::modules
