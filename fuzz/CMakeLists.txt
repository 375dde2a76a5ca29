# SPDX-License-Identifier: MIT
# libFuzzer targets (issue 21): the scenario reader, the dataset readers and
# the frame readers. Built with clang and -DIRTRACK_FUZZ=ON (every library
# then gets -fsanitize=fuzzer-no-link,address,undefined); CTest runs each for
# a fixed number of executions from its seed corpus (label fuzz).
# Long runs: docs/robustness.md.
set(IRTRACK_FUZZ_RUNS 3000 CACHE STRING "executions per fuzz target under CTest")
foreach(target scenario_reader dataset_readers frame_readers)
  add_executable(${target}_fuzz ${target}_fuzz.cc)
  target_include_directories(${target}_fuzz PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_options(${target}_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
  target_compile_options(${target}_fuzz PRIVATE -fsanitize=fuzzer,address,undefined -DEIGEN_MALLOC_ALREADY_ALIGNED=1)
endforeach()
target_link_libraries(scenario_reader_fuzz PRIVATE irtrack_render irtrack_sim irtrack_core)
target_link_libraries(dataset_readers_fuzz PRIVATE irtrack_detect irtrack_core)
target_link_libraries(frame_readers_fuzz PRIVATE irtrack_detect irtrack_core)

# Seed corpora: the project's own inputs (scenarios and their defective
# copies; the tests' dataset files; small frames of every format that
# fuzz/make_frame_seeds writes at build time).
set(seeds_scenario_reader "${PROJECT_SOURCE_DIR}/data/scenarios;${PROJECT_SOURCE_DIR}/tests/data/sim")
set(seeds_dataset_readers "${CMAKE_CURRENT_SOURCE_DIR}/seeds/dataset_readers;${PROJECT_SOURCE_DIR}/tests/data/detect")
set(seeds_frame_readers "${CMAKE_CURRENT_BINARY_DIR}/frame_seeds")
add_executable(make_frame_seeds make_frame_seeds.cc)
target_link_libraries(make_frame_seeds PRIVATE irtrack_render)
target_link_options(make_frame_seeds PRIVATE -fsanitize=address,undefined)
foreach(target scenario_reader dataset_readers frame_readers)
  set(corpus ${CMAKE_CURRENT_BINARY_DIR}/corpus/${target})
  add_test(NAME fuzz/${target}
    COMMAND ${CMAKE_COMMAND} -DFUZZER=$<TARGET_FILE:${target}_fuzz> -DCORPUS=${corpus}
            "-DSEEDS=${seeds_${target}}" -DRUNS=${IRTRACK_FUZZ_RUNS}
            -DMAKE_SEEDS=$<TARGET_FILE:make_frame_seeds> -DFRAME_SEEDS=${seeds_frame_readers}
            -DLSAN_SUPPRESSIONS=${PROJECT_SOURCE_DIR}/tests/lsan.supp
            -P ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.cmake)
  set_tests_properties(fuzz/${target} PROPERTIES LABELS fuzz TIMEOUT 900)
endforeach()
