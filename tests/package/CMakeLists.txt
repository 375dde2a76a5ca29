# SPDX-License-Identifier: MIT
# The installed C++ package builds another project (label cli: a few tens
# of seconds, most of them compiling consumer/main.cc).
add_test(NAME package/consumer
  COMMAND ${CMAKE_COMMAND} -DBUILD=${PROJECT_BINARY_DIR} -DSOURCE=${CMAKE_CURRENT_SOURCE_DIR}/consumer
          -DWORK=${CMAKE_CURRENT_BINARY_DIR}/consumer -DSCENARIO=${PROJECT_SOURCE_DIR}/data/scenarios/paper.yaml
          -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer_test.cmake)
set_tests_properties(package/consumer PROPERTIES
  LABELS cli
  PASS_REGULAR_EXPRESSION "consumer: irtrack [0-9.]+: [1-9][0-9]* detections, nearest 0\\.")
