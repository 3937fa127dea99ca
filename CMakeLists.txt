cmake_minimum_required(VERSION 3.25)
project(damprig VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(DAMPRIG_WERROR "Treat warnings as errors" OFF)
option(DAMPRIG_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(DAMPRIG_BUILD_TESTS "Build the Catch2 test suites" ON)
option(DAMPRIG_BUILD_BENCH "Build the benchmarks" ON)
# Sources compile in batches of 8 (unity build): most of a source's compile time is parsing
# and instantiating the same standard, Eigen, fmt, json, toml and Catch2 headers, which a batch
# does once. A helper in a source's anonymous namespace must therefore have a name of its own;
# constants shared by several sources live in common/numbers.hpp. Developers editing one file
# at a time can turn it off.
option(DAMPRIG_UNITY_BUILD "Compile the sources of each target in batches" ON)
if(DAMPRIG_UNITY_BUILD)
  set(CMAKE_UNITY_BUILD ON)
  set(CMAKE_UNITY_BUILD_BATCH_SIZE 8)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(DamprigWarnings)
include(DamprigDependencies)
include(DamprigVersion)
include(GNUInstallDirs)

# Libraries in dependency order (the graph: README.md "Layout"):
#   common <- acquisition, analysis <- report
#   common <- gear, damper <- scene <- simulated_rig
#   scene, analysis <- calibration
#   all of them <- apps (the damprig CLI)
add_subdirectory(common)
add_subdirectory(acquisition)
add_subdirectory(analysis)
add_subdirectory(analysis/report)
add_subdirectory(model)
add_subdirectory(apps)
# `cmake --install` and `cpack -G DEB`: the CLI, configs/, docs and the report's renderer.
include(DamprigInstall)

if(DAMPRIG_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(DAMPRIG_BUILD_BENCH)
  add_subdirectory(bench)
endif()
