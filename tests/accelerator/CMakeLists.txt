# The plain accelerator and engine (no SystemC): the overlap with the host against closed forms.
td3sim_add_test(accelerator_test SOURCES engine_test.cc LIBS td3sim_accelerator)
