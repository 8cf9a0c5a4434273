# The modules' plain C++ cores (the array's closed forms and PE-level model, the timeline): no
# SystemC.
td3sim_add_test(modules_core_test SOURCES systolic_array_test.cc timeline_test.cc
                timing_closure_test.cc LIBS td3sim_core)
# Testbenches: each elaborates its units.
td3sim_add_test(modules_test
  SOURCES controller_test.cc systolic_array_module_test.cc units_test.cc
  LIBS td3sim_modules td3sim_pcie nlohmann_json::nlohmann_json SYSTEMC)
