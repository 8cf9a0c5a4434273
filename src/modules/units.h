#pragma once
// The units the controller drives, listed once. Each entry is a role the controller gives work to
// (a value of Unit: the index of its initiator socket and of its busy trace signal) and the name
// of its module, of its entry in reports and checkpoints, and of its trace signal. The count and
// the names follow from the list; the top builds one module per entry (Td3liteTop::make_unit).
// Adding a unit: an entry here, its module (a modules::UnitModule), its case in make_unit, and
// the controller's use of it (docs/accelerator.md, "Extending: adding a unit").

#define TD3SIM_UNITS(X)  \
  X(systolic_array)      \
  X(fp_bfp_converter)    \
  X(loss_unit)           \
  X(wuu)                 \
  X(lfsr_noise)          \
  X(hbm_replay_buffer)   \
  X(weight_buffer)       \
  X(intermediate_buffer) \
  X(gradient_buffer)

namespace td3sim::modules {

enum class Unit {
#define TD3SIM_UNIT_VALUE(name) name,
  TD3SIM_UNITS(TD3SIM_UNIT_VALUE)
#undef TD3SIM_UNIT_VALUE
};

#define TD3SIM_UNIT_ONE(name) +1
inline constexpr int kUnitCount = 0 TD3SIM_UNITS(TD3SIM_UNIT_ONE);
#undef TD3SIM_UNIT_ONE

inline const char* unit_name(Unit u) {
#define TD3SIM_UNIT_NAME(name) #name,
  static const char* const names[kUnitCount] = {TD3SIM_UNITS(TD3SIM_UNIT_NAME)};
#undef TD3SIM_UNIT_NAME
  return names[static_cast<int>(u)];
}

inline int index(Unit u) {
  return static_cast<int>(u);
}

}  // namespace td3sim::modules
