# One Catch2 executable per library, mirroring its headers. Tests share tests/support.
add_library(damprig_test_support STATIC support/catch_main.cpp support/test_support.cpp)
target_include_directories(damprig_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(damprig_test_support PUBLIC Catch2::Catch2 damprig::common
  PRIVATE damprig::warnings)
# Catch2's own implementation (catch_main.cpp) takes a minute at -O3.
target_compile_options(damprig_test_support PRIVATE $<$<NOT:$<CONFIG:Debug>>:-O1>)
target_compile_definitions(damprig_test_support PUBLIC
  DAMPRIG_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  DAMPRIG_BINARY_DIR="${PROJECT_BINARY_DIR}")

# damprig_test(<name> SOURCES ... DEPS ... [LABELS ...]): executable <name> registered with
# CTest; LABELS go on every test case it holds (e.g. slow: left out of the sanitizer run). A
# single test case tagged [slow] is left out of the sanitizer run too (it is not registered
# there); the release run has every test.
function(damprig_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;LABELS" ${ARGN})
  # The sanitizer run leaves slow-labelled suites out (scripts/test.sh), so that build does not
  # compile them either.
  if(DAMPRIG_SANITIZE AND "slow" IN_LIST ARG_LABELS)
    return()
  endif()
  # catch_discover_tests splits a test name at ';' (a CMake list separator): the case would be
  # registered under a truncated name that matches nothing, and pass without running. Each
  # registered test also runs with --warn NoTests, so a name that matches no case fails.
  foreach(_src ${ARG_SOURCES})
    file(READ ${_src} _text)
    string(REGEX MATCH "TEST_CASE\\([ \t\r\n]*\"[^\"]*;[^\"]*\"" _bad "${_text}")
    if(_bad)
      message(FATAL_ERROR "${_src}: a TEST_CASE name holds ';', which CTest cannot register: ${_bad}")
    endif()
  endforeach()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE damprig_test_support damprig::warnings ${ARG_DEPS})
  # GCC 12 reports -Wmaybe-uninitialized for vectors inside temporaries built in Catch2
  # expressions once several test files are inlined into one unit (false positives of its
  # inliner); the libraries keep the warning.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(${name} PRIVATE -Wno-maybe-uninitialized)
  endif()
  # Test code is not what the suite measures: -O1 compiles it in half the time of -O3 (the
  # libraries under test keep the build type's flags).
  target_compile_options(${name} PRIVATE $<$<NOT:$<CONFIG:Debug>>:-O1>)
  # Every case also carries its suite's folder name as a label (common, acquisition, ...), so
  # scripts/test.sh --sanitize can run chosen suites.
  get_filename_component(_suite ${CMAKE_CURRENT_SOURCE_DIR} NAME)
  list(APPEND ARG_LABELS ${_suite})
  set(_spec "")
  if(DAMPRIG_SANITIZE)
    set(_spec TEST_SPEC "~[slow]")
  endif()
  catch_discover_tests(${name} WORKING_DIRECTORY ${PROJECT_BINARY_DIR} ${_spec}
    EXTRA_ARGS --warn NoTests
    PROPERTIES ENVIRONMENT "DAMPRIG_CLI=$<TARGET_FILE:damprig>" LABELS "${ARG_LABELS}")
endfunction()

foreach(lib common acquisition analysis report gear damper scene calibration validation apps install)
  add_subdirectory(${lib})
endforeach()
