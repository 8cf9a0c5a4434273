# Durable files and run-directory locks; .npy files (numpy's format), for checkpoints and the
# PyTorch cross-check.
add_library(td3sim_npy files.cc npy.cc)
target_include_directories(td3sim_npy PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(td3sim_npy PRIVATE td3sim_options)

# The config layer: YAML read and checked into plain structs (no SystemC).
add_library(td3sim_config config.cc config_reader.cc)
target_include_directories(td3sim_config PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_compile_definitions(td3sim_config PRIVATE TD3SIM_CONFIG_DIR="${TD3SIM_CONFIG_DIR}")
target_link_libraries(td3sim_config PUBLIC td3sim_env td3sim_td3 td3sim_core
                                    PRIVATE yaml-cpp td3sim_options)

add_library(td3sim_top
  calibrate.cc
  checkpoint.cc
  dse.cc
  estimate_child.cc
  rollout.cc
  report.cc
  run_dir.cc
  slurm.cc
  statistics.cc
  sweep.cc
  td3lite_report.cc
  td3lite_top.cc
  train.cc
  trainer_checkpoint.cc
)
target_include_directories(td3sim_top PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(td3sim_top
  PUBLIC td3sim_config td3sim_env td3sim_pcie td3sim_td3 td3sim_modules td3sim_npy nlohmann_json::nlohmann_json
  PRIVATE yaml-cpp spdlog::spdlog td3sim_options)

add_executable(td3sim main.cc)
target_link_libraries(td3sim PRIVATE td3sim_top mujoco::mujoco spdlog::spdlog CLI11::CLI11 PkgConfig::SystemC
                                     td3sim_options)
