td3sim_add_test(config_test SOURCES config_test.cc LIBS td3sim_config)
target_compile_definitions(config_test PRIVATE TD3SIM_CONFIG_DIR="${TD3SIM_CONFIG_DIR}")
