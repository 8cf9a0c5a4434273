td3sim_add_test(env_test SOURCES env_test.cc fingerprint_test.cc LIBS td3sim_env mujoco::mujoco)
