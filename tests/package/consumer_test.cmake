# SPDX-License-Identifier: MIT
# cmake -DBUILD=... -DSOURCE=... -DWORK=... -DSCENARIO=... -P consumer_test.cmake:
# installs irtrack's dev component into WORK/prefix, then configures, builds
# and runs tests/package/consumer against it (find_package(irtrack)).
file(REMOVE_RECURSE ${WORK})
function(run what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rv OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rv EQUAL 0)
    message(FATAL_ERROR "${what} failed (${rv}):\n${out}\n${err}")
  endif()
  set(last_output "${out}" PARENT_SCOPE)
endfunction()
run("install" ${CMAKE_COMMAND} --install ${BUILD} --component dev --prefix ${WORK}/prefix)
if(EXISTS ${WORK}/prefix/include/irtrack/core/config_reader.h AND EXISTS ${WORK}/prefix/lib/cmake/irtrack/LICENSE)
  message(STATUS "installed headers, libraries and LICENSE")
else()
  message(FATAL_ERROR "the install tree lacks include/irtrack/core/config_reader.h or the LICENSE")
endif()
run("configure" ${CMAKE_COMMAND} -S ${SOURCE} -B ${WORK}/build -G Ninja -DCMAKE_BUILD_TYPE=Release
    -DCMAKE_PREFIX_PATH=${WORK}/prefix)
run("build" ${CMAKE_COMMAND} --build ${WORK}/build)
run("run" ${WORK}/build/consumer ${SCENARIO} 1000)
message(STATUS "consumer: ${last_output}")
