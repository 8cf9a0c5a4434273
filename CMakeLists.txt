cmake_minimum_required(VERSION 3.25)
project(td3sim VERSION 0.1.0 DESCRIPTION "SystemC/TLM-2.0 simulator of the TD3lite FPGA accelerator"
        LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(TD3SIM_BUILD_TESTS "Build the test suite" ON)
option(TD3SIM_SANITIZE "Build with address and undefined-behaviour sanitizers" OFF)
# The host's vector units (AVX-512 here): Eigen's fp32 GEMM kernels are ~3x faster. Results stay
# bit-identical run to run on one build; fp32 GEMMs may round differently on another CPU.
option(TD3SIM_NATIVE "Compile for the building machine's CPU (-march=native)" ON)
# The Python module (python/, docs/python.md). Not with the sanitizers: an ASan-built extension
# loads only into an interpreter started with libasan preloaded.
option(TD3SIM_BUILD_PYTHON "Build the Python module td3sim (pybind11)" ON)
if(TD3SIM_SANITIZE)
  set(TD3SIM_BUILD_PYTHON OFF)
endif()
if(TD3SIM_BUILD_PYTHON)
  # The layers' static libraries link into the extension module too.
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()
include(GNUInstallDirs)

# Dependencies: all from Debian 12 (tools/setup.sh installs them).
find_package(mujoco REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Pagmo REQUIRED)  # NSGA-II and hypervolumes for td3sim dse
# Debian's SystemC 2.3.4 (with TLM-2.0) ships pkg-config files, not a CMake package.
find_package(PkgConfig REQUIRED)
pkg_check_modules(SystemC REQUIRED IMPORTED_TARGET systemc>=2.3.3)

# Warnings and sanitizers for td3sim's own targets only.
add_library(td3sim_options INTERFACE)
target_compile_options(td3sim_options INTERFACE -Wall -Wextra -Wpedantic -ffp-contract=off)
# Position-independent code as fast as an executable's: no calls through the PLT within a library.
target_compile_options(td3sim_options INTERFACE -fno-semantic-interposition)
if(TD3SIM_NATIVE)
  # GCC 12 reports false -Wmaybe-uninitialized in its own AVX-512 intrinsics headers.
  target_compile_options(td3sim_options INTERFACE -march=native -Wno-maybe-uninitialized)
endif()
if(TD3SIM_SANITIZE)
  target_compile_options(td3sim_options INTERFACE -fsanitize=address,undefined
                                                 -fno-sanitize-recover=all -fno-omit-frame-pointer)
  target_link_options(td3sim_options INTERFACE -fsanitize=address,undefined)
endif()

set(TD3SIM_MODEL_DIR "${CMAKE_CURRENT_SOURCE_DIR}/src/env_bridge/models")
set(TD3SIM_CONFIG_DIR "${CMAKE_CURRENT_SOURCE_DIR}/configs")
# Where `cmake --install` puts them; the build finds the source tree's first, as long as it exists.
set(TD3SIM_INSTALLED_DATA_DIR "${CMAKE_INSTALL_FULL_DATADIR}/td3sim")

# One library per layer (DESIGN.md); each uses only the layers above it.
add_subdirectory(src/numerics)
add_subdirectory(src/td3)
add_subdirectory(src/modules)
add_subdirectory(src/env_bridge)
add_subdirectory(src/config)
add_subdirectory(src/io)
add_subdirectory(src/accelerator)
add_subdirectory(src/top)
add_subdirectory(src/run)
add_subdirectory(src/experiments)
add_subdirectory(src/cli)

# cmake --install: the command line, the shipped configs and robot models, and the Python module.
install(TARGETS td3sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY configs/ DESTINATION ${CMAKE_INSTALL_DATADIR}/td3sim/configs)
install(DIRECTORY src/env_bridge/models/ DESTINATION ${CMAKE_INSTALL_DATADIR}/td3sim/models)

if(TD3SIM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(TD3SIM_BUILD_PYTHON)
  add_subdirectory(python)
endif()

option(TD3SIM_BUILD_BENCH "Build the benchmarks (bench/)" ON)
if(TD3SIM_BUILD_BENCH)
  add_subdirectory(bench)
endif()
