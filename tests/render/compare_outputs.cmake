# SPDX-License-Identifier: MIT
# cmake -DA=exe1 -DB=exe2 -DARG=... -P compare_outputs.cmake: runs both
# programs with ARG and fails unless they print the same.
execute_process(COMMAND ${A} ${ARG} OUTPUT_VARIABLE out_a RESULT_VARIABLE rc_a)
execute_process(COMMAND ${B} ${ARG} OUTPUT_VARIABLE out_b RESULT_VARIABLE rc_b)
if(NOT rc_a EQUAL 0 OR NOT rc_b EQUAL 0)
  message(FATAL_ERROR "a program failed: ${rc_a} ${rc_b}")
endif()
if(NOT out_a STREQUAL out_b)
  message(FATAL_ERROR "outputs differ:\n${A}: ${out_a}${B}: ${out_b}")
endif()
message(STATUS "same output: ${out_a}")
