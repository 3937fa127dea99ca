# damprig::analysis: filters, windows, FFT, spectra, metrics, trial statistics, profiles.
# The chung2023 profile file is compiled in, so the default never depends on the install tree.
set(_profile ${PROJECT_SOURCE_DIR}/configs/analysis/chung2023.toml)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_profile})
file(READ ${_profile} DAMPRIG_CHUNG2023_TEXT)
configure_file(src/builtin_profiles.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/builtin_profiles.cpp @ONLY)

damprig_library(analysis
  SOURCES src/butterworth.cpp src/sos_filter.cpp src/window.cpp src/statistics.cpp
          src/real_fft.cpp src/spectrum.cpp src/spectral_metrics.cpp src/mesh_speed.cpp src/order_tracking.cpp src/export.cpp src/data_quality.cpp src/frf.cpp
          src/trial_stats.cpp src/profile.cpp src/procedure.cpp src/report.cpp
          ${CMAKE_CURRENT_BINARY_DIR}/builtin_profiles.cpp
  DEPS damprig::common
  PRIVATE_DEPS PkgConfig::FFTW3 fmt::fmt nlohmann_json::nlohmann_json)
