damprig_test(damprig_analysis_tests
  SOURCES butterworth_test.cpp sos_filter_test.cpp window_test.cpp spectrum_test.cpp frf_test.cpp
          statistics_test.cpp spectral_metrics_test.cpp mesh_speed_test.cpp order_tracking_test.cpp data_quality_test.cpp
          trial_stats_test.cpp profile_test.cpp procedure_test.cpp real_fft_test.cpp
  DEPS damprig::analysis nlohmann_json::nlohmann_json)
