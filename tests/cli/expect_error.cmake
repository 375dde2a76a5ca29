# SPDX-License-Identifier: MIT
# cmake -DIRTRACK=<exe> "-DARGS=a;b;c" -DEXPECT_EXIT=2 -DREGEX=<re> -P expect_error.cmake
# Runs irtrack with ARGS and checks the exit code and that the output
# (stdout + stderr) matches REGEX: a bad option refused with a message.
execute_process(COMMAND "${IRTRACK}" ${ARGS} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message(STATUS "exit code: ${rc}\n--- output ---\n${out}${err}--------------")
if(NOT rc EQUAL EXPECT_EXIT)
  message(FATAL_ERROR "expected exit code ${EXPECT_EXIT}, got ${rc}")
endif()
if(NOT "${out}${err}" MATCHES "${REGEX}")
  message(FATAL_ERROR "the output does not match '${REGEX}'")
endif()
