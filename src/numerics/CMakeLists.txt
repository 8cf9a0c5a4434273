add_library(td3sim_numerics
  random.cc
  format.cc
  bfp.cc
  gemm.cc
  fp32_gemm.cc
  matrix.cc
)
target_include_directories(td3sim_numerics PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(td3sim_numerics PUBLIC Eigen3::Eigen PRIVATE td3sim_options)
