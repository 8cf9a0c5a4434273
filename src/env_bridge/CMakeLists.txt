# The host's side: MuJoCo and the host loop (no SystemC), the PCIe link's model (plain C++), and
# the PCIe bridge (a SystemC module, no MuJoCo).
add_library(td3sim_env
  environment.cc
  host_loop.cc
  robots.cc
)
target_include_directories(td3sim_env PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_compile_definitions(td3sim_env PRIVATE TD3SIM_MODEL_DIR="${TD3SIM_MODEL_DIR}"
                                          TD3SIM_INSTALLED_DATA_DIR="${TD3SIM_INSTALLED_DATA_DIR}")
target_link_libraries(td3sim_env PUBLIC td3sim_numerics td3sim_td3
                                 PRIVATE mujoco::mujoco td3sim_options)

# The link's model, plain C++ (the plain engine's too), and the SystemC bridge over it.
add_library(td3sim_link pcie_link.cc)
target_include_directories(td3sim_link PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(td3sim_link PUBLIC td3sim_core PRIVATE td3sim_options)

add_library(td3sim_pcie pcie_bridge.cc)
target_include_directories(td3sim_pcie PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(td3sim_pcie PUBLIC td3sim_link td3sim_modules PRIVATE td3sim_options)
