# SPDX-License-Identifier: MIT
# irtrack_add_library(NAME name SRCS ... DEPS ...): one library per module,
# with the project's warnings and include root.
# irtrack_add_test(NAME module/test SRCS ... DEPS ... [LABELS ...]): a
# GoogleTest binary registered with CTest under the name module/test.
# irtrack_add_baseline_library(name target): target's sources built again
# for baseline x86-64 (IRTRACK_NO_CLONES: core/vector_clones.h), for tests.

set(IRTRACK_WARNINGS -Wall -Wextra -Wpedantic)

function(irtrack_set_common target)
  target_compile_options(${target} PRIVATE ${IRTRACK_WARNINGS})
  if(IRTRACK_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  if(IRTRACK_FUZZ)
    # Coverage for libFuzzer and the sanitizers in every library the targets link.
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                                              -DEIGEN_MALLOC_ALREADY_ALIGNED=1)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
  if(IRTRACK_SANITIZE)
    # EIGEN_MALLOC_ALREADY_ALIGNED: under ASan Eigen stops trusting malloc's
    # 16-byte alignment and frees with its own offset scheme, which breaks on
    # matrices allocated inside the prebuilt libceres (which trusts malloc).
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer
                                              -DEIGEN_MALLOC_ALREADY_ALIGNED=1)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
endfunction()

function(irtrack_add_library)
  cmake_parse_arguments(ARG "" "NAME" "SRCS;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(${ARG_NAME} STATIC ${ARG_SRCS})
  # Installed, the headers sit under include/irtrack/<module>/ (cmake/IrtrackPackage.cmake).
  target_include_directories(${ARG_NAME} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                                                $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated>
                                                $<INSTALL_INTERFACE:include/irtrack>)
  target_link_libraries(${ARG_NAME} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  irtrack_set_common(${ARG_NAME})
endfunction()

function(irtrack_add_test)
  cmake_parse_arguments(ARG "" "NAME;TIMEOUT" "SRCS;DEPS;LABELS" ${ARGN})
  string(REPLACE "/" "_" target ${ARG_NAME})
  add_executable(${target} ${ARG_SRCS})
  target_link_libraries(${target} PRIVATE ${ARG_DEPS} irtrack_testutil GTest::gtest GTest::gtest_main)
  irtrack_set_common(${target})
  add_test(NAME ${ARG_NAME} COMMAND ${target})
  set_tests_properties(${ARG_NAME} PROPERTIES
    ENVIRONMENT "IRTRACK_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  if(ARG_LABELS)
    set_tests_properties(${ARG_NAME} PROPERTIES LABELS "${ARG_LABELS}")
  else()
    set_tests_properties(${ARG_NAME} PROPERTIES LABELS "unit")
  endif()
  if(ARG_TIMEOUT)
    set_tests_properties(${ARG_NAME} PROPERTIES TIMEOUT ${ARG_TIMEOUT})
  endif()
endfunction()

# A copy of library `target` with the same sources, links and compile
# options, built with IRTRACK_NO_CLONES: no multi-versioned loops and no
# hand-written x86 kernels, what a CPU without AVX2 runs. The tests link it
# to check the portable code on machines that would never select it.
function(irtrack_add_baseline_library name target)
  get_target_property(sources ${target} SOURCES)
  get_target_property(dir ${target} SOURCE_DIR)
  list(TRANSFORM sources PREPEND ${dir}/)
  add_library(${name} STATIC ${sources})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/generated)
  get_target_property(libs ${target} LINK_LIBRARIES)
  target_link_libraries(${name} PUBLIC ${libs})
  get_target_property(options ${target} COMPILE_OPTIONS)
  if(options)
    target_compile_options(${name} PRIVATE ${options})
  endif()
  target_compile_definitions(${name} PRIVATE IRTRACK_NO_CLONES)
endfunction()
