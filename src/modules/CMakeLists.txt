# The plain C++ cores of the modules (no SystemC): the array's timing and sizing, the counters.
add_library(td3sim_core systolic_array_core.cc timeline.cc unit.cc)
target_include_directories(td3sim_core PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(td3sim_core PUBLIC td3sim_numerics td3sim_td3 PRIVATE td3sim_options)

# The accelerator's modules: a SystemC/TLM-2.0 shell per hardware unit over plain C++.
add_library(td3sim_modules
  bram_buffer.cc
  clock.cc
  controller.cc
  fp_bfp_converter.cc
  fp_unit.cc
  hbm_replay_buffer.cc
  lfsr_noise.cc
  report.cc
  systolic_array.cc
  tracer.cc
)
target_include_directories(td3sim_modules PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(td3sim_modules PUBLIC td3sim_core td3sim_numerics td3sim_td3 PkgConfig::SystemC
                                     PRIVATE spdlog::spdlog
                                     td3sim_options)
