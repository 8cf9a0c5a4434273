find_package(GTest REQUIRED)
include(GoogleTest)

# Debian's interpreter, which sees Debian's numpy, torch and matplotlib (a pyenv python on PATH
# does not).
set(TD3SIM_PYTHON /usr/bin/python3 CACHE FILEPATH "Python 3 with numpy, torch and matplotlib")

# The main of test binaries that link SystemC (warnings fail the test).
add_library(td3sim_systemc_test_main STATIC support/systemc_main.cc)
target_link_libraries(td3sim_systemc_test_main PUBLIC GTest::gtest PkgConfig::SystemC
                                               PRIVATE td3sim_options)

# td3sim_add_test(NAME SOURCES... LIBS... [SYSTEMC]): one gtest binary, each test discovered by
# ctest (so each runs in its own process). SYSTEMC: for binaries that link the SystemC layers.
function(td3sim_add_test name)
  cmake_parse_arguments(ARG "SYSTEMC" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  if(ARG_SYSTEMC)
    set(main td3sim_systemc_test_main)
  else()
    set(main GTest::gtest_main)
  endif()
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} ${main} td3sim_options)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/tests)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 NO_PRETTY_VALUES)
endfunction()

add_subdirectory(numerics)
add_subdirectory(td3)
add_subdirectory(modules)
add_subdirectory(env)
add_subdirectory(config)
add_subdirectory(cli)
add_subdirectory(learning)
add_subdirectory(fuzz)
