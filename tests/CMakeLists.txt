# SPDX-License-Identifier: MIT
# Unit tests mirror the source tree (tests/sim/gravity_test.cc tests
# sim/gravity.h) and are registered as module/test. Slow end-to-end tests
# carry the CTest label "e2e"; CI runs every label.
add_library(irtrack_testutil STATIC testutil/testutil.cc)
target_include_directories(irtrack_testutil PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(irtrack_testutil PUBLIC irtrack_core Eigen3::Eigen GTest::gtest GTest::gmock)
target_compile_definitions(irtrack_testutil PUBLIC IRTRACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
irtrack_set_common(irtrack_testutil)

add_subdirectory(core)
add_subdirectory(sim)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/render/CMakeLists.txt)
  add_subdirectory(render)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/detect/CMakeLists.txt)
  add_subdirectory(detect)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/estimate/CMakeLists.txt)
  add_subdirectory(estimate)
endif()
add_subdirectory(cli)
# apps/: irtrack campaign (unit and e2e).
add_subdirectory(apps)
# report/: irtrack report (unit, cli, and e2e in headless Chromium).
add_subdirectory(report)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/e2e/CMakeLists.txt)
  add_subdirectory(e2e)
endif()
# python/: the Python package's pytest suite (label python), when it is built.
if(irtrack_build_python)
  add_subdirectory(python)
endif()
# package/: the installed C++ package builds a consumer project (not with
# the sanitizers: the consumer does not link their runtimes).
if(NOT IRTRACK_SANITIZE AND NOT IRTRACK_FUZZ)
  add_subdirectory(package)
endif()
