# SPDX-License-Identifier: MIT
# cmake -DDIR=... -DPATTERN=... -P expect_absent.cmake: fails if DIR holds an
# entry matching PATTERN (a half-written dataset or staging directory).
file(GLOB found LIST_DIRECTORIES true "${DIR}/${PATTERN}")
if(found)
  message(FATAL_ERROR "left behind: ${found}")
endif()
message(STATUS "nothing matching ${PATTERN} in ${DIR}")
