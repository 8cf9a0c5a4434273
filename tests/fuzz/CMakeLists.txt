# td3sim's inputs under the fuzzer (tools/fuzz_config.py): the corpus of reproducers replayed,
# and a short seeded mutation run of every family (config files, --set, sweep, DSE,
# calibration and paper files, damaged sweep and results directories), about 20 s here.
# Longer runs: tools/fuzz.sh.
add_test(NAME Fuzz.CorpusReplays
         COMMAND ${TD3SIM_PYTHON} ${PROJECT_SOURCE_DIR}/tools/fuzz_config.py replay
                 ${CMAKE_CURRENT_SOURCE_DIR}/corpus --binary $<TARGET_FILE:td3sim>)
add_test(NAME Fuzz.SeededMutationsOfTheShippedConfigs
         COMMAND ${TD3SIM_PYTHON} ${PROJECT_SOURCE_DIR}/tools/fuzz_config.py fuzz --runs 300
                 --seed 14 --binary $<TARGET_FILE:td3sim>)
