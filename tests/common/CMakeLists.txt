damprig_test(damprig_common_tests
  SOURCES config_test.cpp signal_block_test.cpp recording_test.cpp driver_test.cpp
    thread_pool_test.cpp
  DEPS damprig::common)
