# Runs: the trainer (the host loop around the golden agent or the SystemC top, evaluations,
# checkpoints, resume), estimates and rollouts.
add_library(td3sim_run estimate.cc rollout.cc trainer.cc trainer_checkpoint.cc)
target_include_directories(td3sim_run PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(td3sim_run PUBLIC td3sim_top td3sim_io
                                 PRIVATE spdlog::spdlog td3sim_options)
