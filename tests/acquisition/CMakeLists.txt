damprig_test(damprig_acquisition_tests
  SOURCES
    acquisition_test_support.cpp
    channel_summary_test.cpp
    recording_io_test.cpp
    recording_writer_test.cpp
    signal_generator_test.cpp
    sensor_frame_test.cpp
    sequence_tracker_test.cpp
    driver_conformance_test.cpp
    recorder_test.cpp
    block_table_test.cpp
    campaign_test.cpp
    uff_test.cpp
    recover_test.cpp
  DEPS damprig::acquisition nlohmann_json::nlohmann_json fmt::fmt ZLIB::ZLIB)
