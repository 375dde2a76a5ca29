# SPDX-License-Identifier: MIT
# cmake -DFUZZER=exe -DCORPUS=dir "-DSEEDS=dir;dir" -DRUNS=n
#       -DMAKE_SEEDS=exe -DFRAME_SEEDS=dir -DLSAN_SUPPRESSIONS=file -P run_fuzzer.cmake
# A fresh working corpus from the seeds (the frame seeds written first),
# then RUNS executions; a crash, an escaping exception, a leak or a
# sanitizer report fails the test (libFuzzer exits non-zero).
file(REMOVE_RECURSE ${CORPUS})
file(MAKE_DIRECTORY ${CORPUS})
execute_process(COMMAND ${MAKE_SEEDS} ${FRAME_SEEDS} RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "make_frame_seeds failed (${rc})")
endif()
foreach(dir ${SEEDS})
  file(GLOB_RECURSE seeds ${dir}/*)
  foreach(seed ${seeds})
    file(SIZE ${seed} bytes)
    if(bytes LESS 65536)
      file(COPY ${seed} DESTINATION ${CORPUS})
    endif()
  endforeach()
endforeach()
get_filename_component(artifacts ${CORPUS} DIRECTORY)
set(ENV{LSAN_OPTIONS} "suppressions=${LSAN_SUPPRESSIONS}")
# A failed allocation returns null as in a normal build (cfitsio then reports
# an error); a unit slower than 10 s is a finding; the seed makes runs repeat.
set(ENV{ASAN_OPTIONS} "allocator_may_return_null=1")
execute_process(COMMAND ${FUZZER} -runs=${RUNS} -seed=1 -timeout=10 -max_len=65536 -rss_limit_mb=2048
                        -print_final_stats=1
                        -artifact_prefix=${artifacts}/ ${CORPUS}
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message(STATUS "${err}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${FUZZER}: exit code ${rc}")
endif()
