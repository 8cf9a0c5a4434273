find_package(GTest REQUIRED)
include(GoogleTest)

# Debian's interpreter, which sees Debian's numpy, torch and matplotlib (a pyenv python on PATH
# does not).
set(TD3SIM_PYTHON /usr/bin/python3 CACHE FILEPATH "Python 3 with numpy, torch and matplotlib")

# The main of test binaries that link SystemC (warnings fail the test).
add_library(td3sim_systemc_test_main STATIC support/systemc_main.cc)
target_link_libraries(td3sim_systemc_test_main PUBLIC GTest::gtest PkgConfig::SystemC
                                               PRIVATE td3sim_options)

# td3sim_add_test(NAME SOURCES... LIBS... [SYSTEMC]): one gtest binary.
#  - Without SYSTEMC its tests run together, in one process: one ctest test named NAME (plain C++
#    suites: numerics, td3, the modules' cores, env, config).
#  - SYSTEMC: for binaries whose tests elaborate a SystemC model in their own process, or run the
#    td3sim binary end to end: each test is discovered by ctest and runs in a process of its own
#    (SystemC elaborates once per process; the long end-to-end tests run side by side).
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
  if(ARG_SYSTEMC)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 NO_PRETTY_VALUES)
  else()
    add_test(NAME ${name} COMMAND ${name})
  endif()
endfunction()

add_subdirectory(numerics)
add_subdirectory(td3)
add_subdirectory(modules)
add_subdirectory(accelerator)
add_subdirectory(env)
add_subdirectory(config)
add_subdirectory(cli)
add_subdirectory(learning)
add_subdirectory(fuzz)
