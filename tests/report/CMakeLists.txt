# SPDX-License-Identifier: MIT
foreach(t base64 html plot run_data campaign_report report)
  irtrack_add_test(NAME report/${t}_test SRCS ${t}_test.cc DEPS irtrack_report)
endforeach()

# The page in a real browser: headless Chromium (Debian chromium) opens
# report.html and the page's own script reports whether every embedded image
# decoded (report/html.h); the test also checks the number of images. Only
# registered where chromium is found.
find_program(IRTRACK_CHROMIUM NAMES chromium chromium-browser google-chrome)
if(IRTRACK_CHROMIUM)
  # A run of the smoke scenario (~20 s on 2 cores), then its report. Smoke
  # has 2 cameras and 2 methods: 3 trajectory + 2 x 2 camera + 2 x 2 error
  # plots + 1 impact plot + 2 boost-fit plots (map, launch point).
  add_test(NAME report/run_report_in_chromium
    COMMAND ${CMAKE_COMMAND} -DIRTRACK=$<TARGET_FILE:irtrack> -DCHROMIUM=${IRTRACK_CHROMIUM}
            -DSCENARIO=${PROJECT_SOURCE_DIR}/data/scenarios/smoke.yaml
            -DOUT=${CMAKE_CURRENT_BINARY_DIR}/run_report_in_chromium -DEXPECTED_IMAGES=14
            -P ${CMAKE_CURRENT_SOURCE_DIR}/report_in_chromium.cmake)
  set_tests_properties(report/run_report_in_chromium PROPERTIES LABELS e2e TIMEOUT 1200)
  # A fake campaign (CSV written by the script): one varied key, so 1 impact
  # error plot + NEES + coverage + ratio to the bound.
  add_test(NAME report/campaign_report_in_chromium
    COMMAND ${CMAKE_COMMAND} -DIRTRACK=$<TARGET_FILE:irtrack> -DCHROMIUM=${IRTRACK_CHROMIUM}
            -DCAMPAIGN=ON -DOUT=${CMAKE_CURRENT_BINARY_DIR}/campaign_report_in_chromium -DEXPECTED_IMAGES=4
            -P ${CMAKE_CURRENT_SOURCE_DIR}/report_in_chromium.cmake)
  set_tests_properties(report/campaign_report_in_chromium PROPERTIES LABELS e2e TIMEOUT 300)
else()
  message(STATUS "chromium not found: the report/*_in_chromium browser tests are not registered")
endif()

# Bad input from the command line: one line naming what was expected, exit 1.
add_test(NAME report/cli_rejects_a_plain_directory
  COMMAND $<TARGET_FILE:irtrack> report ${PROJECT_SOURCE_DIR}/docs)
set_tests_properties(report/cli_rejects_a_plain_directory PROPERTIES LABELS cli
  PASS_REGULAR_EXPRESSION "irtrack: error: .*docs: neither a run directory")
