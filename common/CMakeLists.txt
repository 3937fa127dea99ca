configure_file(version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/damprig/common/version.hpp @ONLY)
damprig_library(common
  SOURCES src/errors.cpp src/log.cpp src/signal_block.cpp src/recording.cpp src/config.cpp
    src/driver.cpp src/thread_pool.cpp
  DEPS tomlplusplus::tomlplusplus fmt::fmt)
target_include_directories(damprig_common PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/generated)
