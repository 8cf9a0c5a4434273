add_library(td3sim_td3
  agent.cc
  pair_runner.cc
  program.cc
  schedule.cc
  random_source.cc
  replay_buffer.cc
)
target_include_directories(td3sim_td3 PUBLIC ${PROJECT_SOURCE_DIR}/src)
find_package(Threads REQUIRED)
target_link_libraries(td3sim_td3 PUBLIC td3sim_numerics Threads::Threads PRIVATE td3sim_options)
