td3sim_add_test(config_test SOURCES config_test.cc LIBS td3sim_top SYSTEMC)
