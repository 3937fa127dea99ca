damprig_test(damprig_report_tests
  SOURCES report_decimation_test.cpp report_spectrogram_test.cpp report_calibration_test.cpp
          report_speed_error_test.cpp report_builder_test.cpp
  DEPS damprig::report damprig::analysis nlohmann_json::nlohmann_json fmt::fmt)

# The report in a real browser: Debian's Chromium driven by playwright-core (web/test). It
# generates recordings with the CLI, writes reports, and checks them against `damprig analyze`.
find_program(DAMPRIG_NODE node)
if(DAMPRIG_NODE AND EXISTS /usr/bin/chromium)
  set(_browser_dir ${CMAKE_CURRENT_BINARY_DIR}/browser)
  add_test(NAME report_browser
    COMMAND ${DAMPRIG_NODE} ${PROJECT_SOURCE_DIR}/web/test/report_browser.mjs
            --cli $<TARGET_FILE:damprig> --work ${_browser_dir}
            --data ${CMAKE_CURRENT_SOURCE_DIR}/data)
  set_tests_properties(report_browser PROPERTIES LABELS browser TIMEOUT 600)
  add_test(NAME report_browser_hour
    COMMAND ${DAMPRIG_NODE} ${PROJECT_SOURCE_DIR}/web/test/report_browser.mjs
            --cli $<TARGET_FILE:damprig> --work ${_browser_dir}-hour --hour)
  set_tests_properties(report_browser_hour PROPERTIES LABELS "browser;slow" TIMEOUT 900)
else()
  message(WARNING "damprig report: node or /usr/bin/chromium missing; the browser tests are not "
                  "registered (run scripts/setup.sh)")
endif()
