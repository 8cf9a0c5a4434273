# The units' behaviour and the schedule, in plain C++ (no SystemC): each unit's model (its timing,
# counters, resources and energy: every file of units/, listed in units.h), the array's timing
# and sizing, the timeline and the sequencer.
file(GLOB unit_models CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/units/*.cc)
add_library(td3sim_core ${unit_models} sequencer.cc systolic_array_core.cc timeline.cc
                        timing_closure.cc unit.cc)
target_include_directories(td3sim_core PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(td3sim_core PUBLIC td3sim_numerics td3sim_td3
                                  PRIVATE spdlog::spdlog td3sim_options)

# The accelerator's modules: the SystemC/TLM-2.0 shell of each unit, the controller, the clock,
# the tracer.
add_library(td3sim_modules
  kernel_clock.cc
  controller.cc
  report.cc
  tracer.cc
  unit_module.cc
)
target_include_directories(td3sim_modules PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(td3sim_modules PUBLIC td3sim_core td3sim_numerics td3sim_td3 PkgConfig::SystemC
                                     PRIVATE spdlog::spdlog nlohmann_json::nlohmann_json
                                     td3sim_options)
