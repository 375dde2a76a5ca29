# SPDX-License-Identifier: MIT
# The C++ package: `cmake --install build --component dev` installs the
# libraries of the stages (lib/libirtrack_*.a), their headers
# (include/irtrack/<module>/*.h, so `#include "detect/centroid_detector.h"`
# reads as in the tree) and lib/cmake/irtrack/irtrackConfig.cmake with its
# version file, exporting irtrack::core, irtrack::sim, irtrack::render,
# irtrack::detect and irtrack::estimate. Another project then does
#   find_package(irtrack 0.1 REQUIRED)
#   target_link_libraries(app PRIVATE irtrack::detect)
# tests/package builds such a consumer against an installed tree.
include(CMakePackageConfigHelpers)
include(GNUInstallDirs)

set(irtrack_package_modules core sim render detect estimate)
foreach(module ${irtrack_package_modules})
  set_target_properties(irtrack_${module} PROPERTIES EXPORT_NAME ${module})
  install(TARGETS irtrack_${module} EXPORT irtrackTargets COMPONENT dev
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${module}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/irtrack/${module}
          COMPONENT dev FILES_MATCHING PATTERN "*.h")
endforeach()
install(FILES ${PROJECT_BINARY_DIR}/generated/core/version.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/irtrack/core COMPONENT dev)
install(EXPORT irtrackTargets NAMESPACE irtrack:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/irtrack
        COMPONENT dev)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/irtrackConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/irtrackConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/irtrack)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/irtrackConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)  # 0.x: a minor version may break
install(FILES ${PROJECT_BINARY_DIR}/irtrackConfig.cmake ${PROJECT_BINARY_DIR}/irtrackConfigVersion.cmake
              ${PROJECT_SOURCE_DIR}/LICENSE
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/irtrack COMPONENT dev)
