# SPDX-License-Identifier: MIT
irtrack_add_test(NAME e2e/pipeline_test SRCS pipeline_test.cc DEPS irtrack_apps LABELS e2e TIMEOUT 1200)

# irtrack run from the command line, on the smoke scenario: the Table III
# comparison is printed and the run directory is complete.
add_test(NAME e2e/cli_run_smoke
  COMMAND ${CMAKE_COMMAND} -DIRTRACK=$<TARGET_FILE:irtrack>
          -DSCENARIO=${PROJECT_SOURCE_DIR}/data/scenarios/smoke.yaml
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/cli_run_smoke
          -P ${CMAKE_CURRENT_SOURCE_DIR}/run_smoke.cmake)
set_tests_properties(e2e/cli_run_smoke PROPERTIES LABELS e2e TIMEOUT 1200)

irtrack_add_test(NAME e2e/burnout_combination_test SRCS burnout_combination_test.cc DEPS irtrack_apps)
