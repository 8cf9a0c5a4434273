td3sim_add_test(td3_test SOURCES gradient_test.cc random_source_test.cc agent_test.cc program_test.cc
                LIBS td3sim_td3)

# One full TD3 update against PyTorch (python3-torch, installed by tools/setup.sh --test).
add_executable(td3_torch_dump torch_dump.cc)
target_link_libraries(td3_torch_dump PRIVATE td3sim_td3 td3sim_io td3sim_options)
add_test(NAME Td3.MatchesPyTorchOnOneFullUpdate
         COMMAND ${TD3SIM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/torch_crosscheck.py
                 $<TARGET_FILE:td3_torch_dump>)
