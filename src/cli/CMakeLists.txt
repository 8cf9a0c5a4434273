# The td3sim command line.
add_executable(td3sim commands.cc main.cc)
target_link_libraries(td3sim PRIVATE td3sim_run td3sim_experiments mujoco::mujoco spdlog::spdlog
                                     CLI11::CLI11 PkgConfig::SystemC td3sim_options)
