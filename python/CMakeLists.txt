# The Python module td3sim (docs/python.md): the extension td3sim._native (pybind11) and the
# package's Python files, laid out as a package in <build>/python/td3sim/ so that
# PYTHONPATH=<build>/python imports it; `cmake --install` puts the same package in
# TD3SIM_PYTHON_INSTALL_DIR.
# Debian's interpreter and headers, not a python3 earlier on PATH (a virtual environment's).
set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "the Python the module is built for")
find_package(Python3 COMPONENTS Interpreter Development REQUIRED)
find_package(pybind11 CONFIG REQUIRED)

set(package_dir ${CMAKE_CURRENT_BINARY_DIR}/td3sim)
pybind11_add_module(td3sim_python MODULE src/module.cc)
set_target_properties(td3sim_python PROPERTIES OUTPUT_NAME _native
                                               LIBRARY_OUTPUT_DIRECTORY ${package_dir})
target_include_directories(td3sim_python PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_compile_definitions(td3sim_python PRIVATE
  TD3SIM_BUILD_BINARY="$<TARGET_FILE:td3sim>"
  TD3SIM_INSTALLED_BINARY="${CMAKE_INSTALL_FULL_BINDIR}/td3sim")
target_link_libraries(td3sim_python PRIVATE td3sim_run td3sim_experiments spdlog::spdlog
                                            CLI11::CLI11 yaml-cpp td3sim_options)
add_dependencies(td3sim_python td3sim)  # estimate(engine="systemc") and the DSE's re-check

# The package's Python files, copied beside the extension at every build.
file(GLOB package_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/td3sim/*.py)
set(copied)
foreach(source ${package_sources})
  get_filename_component(name ${source} NAME)
  add_custom_command(OUTPUT ${package_dir}/${name}
                     COMMAND ${CMAKE_COMMAND} -E copy_if_different ${source} ${package_dir}/${name}
                     DEPENDS ${source})
  list(APPEND copied ${package_dir}/${name})
endforeach()
add_custom_target(td3sim_python_package ALL DEPENDS ${copied})
add_dependencies(td3sim_python td3sim_python_package)

# Debian's interpreter looks in <prefix>/lib/python3.X/dist-packages for /usr and /usr/local.
set(TD3SIM_PYTHON_INSTALL_DIR
    "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages" CACHE PATH
    "where cmake --install puts the package td3sim (relative: under the prefix)")
install(TARGETS td3sim_python LIBRARY DESTINATION ${TD3SIM_PYTHON_INSTALL_DIR}/td3sim)
install(FILES ${package_sources} DESTINATION ${TD3SIM_PYTHON_INSTALL_DIR}/td3sim)

if(TD3SIM_BUILD_TESTS)
  # The library's BFP arithmetic without the module, for the module's tests to compare with.
  add_executable(bfp_npy tests/bfp_npy.cc)
  target_link_libraries(bfp_npy PRIVATE td3sim_numerics td3sim_io td3sim_options)
  add_dependencies(td3sim_python bfp_npy)
  # The module's tests (python3-pytest), and the docs' notebook script.
  add_test(NAME Python.Module
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  add_test(NAME Python.NotebookExample
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/examples/notebook.py
                   --out ${CMAKE_CURRENT_BINARY_DIR}/notebook)
  set_tests_properties(Python.Module Python.NotebookExample PROPERTIES
                       ENVIRONMENT "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};TD3SIM_BUILD_DIR=${PROJECT_BINARY_DIR};TD3SIM_BFP_NPY=$<TARGET_FILE:bfp_npy>"
                       WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
endif()
