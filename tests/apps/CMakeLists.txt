# End-to-end tests of the CLI: each *_test.cpp runs the built `damprig` as a child process.
file(GLOB DAMPRIG_CLI_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
damprig_test(damprig_cli_tests SOURCES ${DAMPRIG_CLI_TESTS} DEPS damprig::common damprig::acquisition)
add_dependencies(damprig_cli_tests damprig)
