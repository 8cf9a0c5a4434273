add_library(td3sim_env_bridge
  environment.cc
  pcie_bridge.cc
  robots.cc
)
target_include_directories(td3sim_env_bridge PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_compile_definitions(td3sim_env_bridge PRIVATE TD3SIM_MODEL_DIR="${TD3SIM_MODEL_DIR}")
target_link_libraries(td3sim_env_bridge PUBLIC td3sim_numerics td3sim_modules
                                        PRIVATE mujoco::mujoco td3sim_options)
