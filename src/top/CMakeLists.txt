# The SystemC top: the accelerator's models (td3sim_accelerator) elaborated in their modules and
# bound, with the host's side.
add_library(td3sim_top td3lite_top.cc)
target_include_directories(td3sim_top PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(td3sim_top
  PUBLIC td3sim_accelerator td3sim_config td3sim_env td3sim_pcie td3sim_td3 td3sim_modules
         nlohmann_json::nlohmann_json
  PRIVATE spdlog::spdlog td3sim_options)
