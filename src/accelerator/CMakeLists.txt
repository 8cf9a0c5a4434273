# The accelerator as plain C++ (no SystemC): the units' models built from a config, the PCIe
# link, the accounting and report both drivers share, the plain engine, and the report as
# stats.txt / stats.json / gemms.csv.
add_library(td3sim_accelerator accelerator.cc accelerator_report.cc engine.cc stats.cc)
target_include_directories(td3sim_accelerator PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(td3sim_accelerator
  PUBLIC td3sim_config td3sim_core td3sim_env td3sim_link td3sim_td3 nlohmann_json::nlohmann_json
  PRIVATE td3sim_options)
