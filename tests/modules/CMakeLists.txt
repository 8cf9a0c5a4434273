td3sim_add_test(modules_test
  SOURCES controller_test.cc systolic_array_test.cc systolic_array_module_test.cc units_test.cc
  LIBS td3sim_modules td3sim_pcie SYSTEMC)
