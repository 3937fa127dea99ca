# `cmake --install` into a temporary prefix, and the installed CLI run from outside the trees
# (install_check.sh). Labelled slow: it runs in the release build only (the sanitizer build does
# not register it), where it takes a few seconds.
if(NOT DAMPRIG_SANITIZE)
  add_test(NAME install_prefix_runs
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_check.sh ${CMAKE_COMMAND} ${PROJECT_BINARY_DIR}
            ${PROJECT_SOURCE_DIR})
  set_tests_properties(install_prefix_runs PROPERTIES LABELS "slow;install" TIMEOUT 300)
endif()
