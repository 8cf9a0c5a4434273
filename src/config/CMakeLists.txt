# The config layer: YAML read strictly and checked into plain structs (no SystemC).
add_library(td3sim_config config.cc config_reader.cc dse_spec.cc input.cc key_file.cc)
target_include_directories(td3sim_config PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_compile_definitions(td3sim_config PRIVATE TD3SIM_CONFIG_DIR="${TD3SIM_CONFIG_DIR}"
                                             TD3SIM_INSTALLED_DATA_DIR="${TD3SIM_INSTALLED_DATA_DIR}")
target_link_libraries(td3sim_config PUBLIC td3sim_env td3sim_td3 td3sim_core nlohmann_json::nlohmann_json
                                    PRIVATE yaml-cpp td3sim_options)
