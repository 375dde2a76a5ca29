# SPDX-License-Identifier: MIT
# Runs `irtrack simulate SCENARIO --out OUT` and checks what a user sees:
#   cmake -DIRTRACK=<exe> -DSCENARIO=<yaml> -DOUT=<dir> -DEXPECT_EXIT=<0|2|nonzero>
#         [-DSTDERR_REGEX=<re>] [-DSTDOUT_REGEX=<re>] [-DEXISTING_OUT=1]
#         [-DEXPECT_FILES=a|b|c] -P run_cli.cmake
# A failing run must print exactly one line, "irtrack: error: ...", that
# matches STDERR_REGEX, and leave nothing behind: no OUT, no OUT.partial-*
# (or, with EXISTING_OUT, the existing OUT exactly as it was).
foreach(var IRTRACK SCENARIO OUT EXPECT_EXIT)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "run_cli.cmake: ${var} is not set")
  endif()
endforeach()

file(REMOVE_RECURSE "${OUT}")
file(GLOB leftovers "${OUT}.partial-*")
if(leftovers)
  file(REMOVE_RECURSE ${leftovers})
endif()
get_filename_component(parent "${OUT}" DIRECTORY)
file(MAKE_DIRECTORY "${parent}")
if(EXISTING_OUT)
  file(MAKE_DIRECTORY "${OUT}")
  file(WRITE "${OUT}/precious.txt" "an earlier run\n")
endif()

execute_process(COMMAND "${IRTRACK}" simulate "${SCENARIO}" --out "${OUT}"
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message(STATUS "exit code: ${rc}\n--- stdout ---\n${out}--- stderr ---\n${err}--------------")

set(failures "")
if(EXPECT_EXIT STREQUAL "nonzero")
  if(rc EQUAL 0 OR NOT rc MATCHES "^[0-9]+$")
    string(APPEND failures "expected a non-zero exit code, got '${rc}'\n")
  endif()
elseif(NOT rc STREQUAL EXPECT_EXIT)
  string(APPEND failures "expected exit code ${EXPECT_EXIT}, got '${rc}'\n")
endif()

if(DEFINED STDERR_REGEX)
  if(NOT err MATCHES "${STDERR_REGEX}")
    string(APPEND failures "stderr does not match '${STDERR_REGEX}'\n")
  endif()
  # One line: the message and its newline, nothing else.
  string(REGEX REPLACE "\n$" "" err_body "${err}")
  if(err_body MATCHES "\n" OR NOT err_body MATCHES "^irtrack: error: ")
    string(APPEND failures "stderr is not a single 'irtrack: error: ...' line\n")
  endif()
endif()
if(DEFINED STDOUT_REGEX AND NOT out MATCHES "${STDOUT_REGEX}")
  string(APPEND failures "stdout does not match '${STDOUT_REGEX}'\n")
endif()

file(GLOB partial "${OUT}.partial-*")
if(partial)
  string(APPEND failures "a staging directory was left behind: ${partial}\n")
endif()
if(EXISTING_OUT)
  file(GLOB_RECURSE content RELATIVE "${OUT}" "${OUT}/*")
  if(NOT content STREQUAL "precious.txt")
    string(APPEND failures "the existing output directory was changed: ${content}\n")
  endif()
elseif(NOT EXPECT_EXIT STREQUAL "0" AND EXISTS "${OUT}")
  string(APPEND failures "a failed run wrote ${OUT}\n")
endif()
if(DEFINED EXPECT_FILES)
  string(REPLACE "|" ";" files "${EXPECT_FILES}")
  foreach(f IN LISTS files)
    if(NOT EXISTS "${OUT}/${f}")
      string(APPEND failures "missing output file ${OUT}/${f}\n")
    endif()
  endforeach()
endif()
file(REMOVE_RECURSE "${OUT}")

if(failures)
  message(FATAL_ERROR "${failures}")
endif()
