# SPDX-License-Identifier: MIT
cmake_minimum_required(VERSION 3.22)
project(irtrack VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(IRTRACK_BUILD_TESTS "Build the GoogleTest suite" ON)
option(IRTRACK_BUILD_BENCH "Build the benchmarks in bench/" ON)
option(IRTRACK_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(IRTRACK_WERROR "Treat warnings as errors" OFF)
option(IRTRACK_FUZZ "Build the libFuzzer targets in fuzz/ (clang; instruments every library)" OFF)
# The Python package (python/): on by default when Python 3 with NumPy and
# pybind11 are found; never in sanitizer or fuzz builds (the interpreter is
# not instrumented).
set(IRTRACK_PYTHON AUTO CACHE STRING "Build the Python package irtrack (ON, OFF or AUTO: when found)")

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
# Every executable links the sanitizer runtimes (also those, such as test
# helpers, that do not take the project's compile options).
if(IRTRACK_SANITIZE OR IRTRACK_FUZZ)
  add_link_options(-fsanitize=address,undefined)
endif()
include(IrtrackHelpers)

find_package(PkgConfig REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(Threads REQUIRED)
find_package(Boost REQUIRED)  # header-only: Boost.Odeint
pkg_check_modules(GEOGRAPHICLIB REQUIRED IMPORTED_TARGET geographiclib)
pkg_check_modules(CFITSIO REQUIRED IMPORTED_TARGET cfitsio)
pkg_check_modules(HDF5 REQUIRED IMPORTED_TARGET hdf5)        # libhdf5-dev (serial)
pkg_check_modules(LIBDEFLATE REQUIRED IMPORTED_TARGET libdeflate)  # checksums of the PNG/zlib writers
pkg_check_modules(ZLIB REQUIRED IMPORTED_TARGET zlib)
pkg_check_modules(ERFA REQUIRED IMPORTED_TARGET erfa)        # liberfa-dev: Earth orientation of the FITS WCS
find_package(CLI11 CONFIG REQUIRED)

# Python: the interpreter that has NumPy (Debian's /usr/bin/python3 when the
# PATH's python3 is another one without it), and pybind11 for that one.
set(irtrack_build_python OFF)
if(NOT IRTRACK_PYTHON STREQUAL "OFF" AND NOT IRTRACK_SANITIZE AND NOT IRTRACK_FUZZ)
  include(IrtrackPython)
  irtrack_find_python(irtrack_build_python)
  if(IRTRACK_PYTHON STREQUAL "ON" AND NOT irtrack_build_python)
    message(FATAL_ERROR "IRTRACK_PYTHON=ON but no Python 3 with NumPy and pybind11 was found "
                        "(apt-get install python3-dev python3-numpy pybind11-dev)")
  endif()
endif()
if(irtrack_build_python)
  # The module is a shared object that links the static libraries.
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()

# Version string baked into datasets and reports.
configure_file(core/version.h.in ${PROJECT_BINARY_DIR}/generated/core/version.h @ONLY)

add_subdirectory(core)
add_subdirectory(sim)
# Later stages build only once their folder has a CMakeLists.txt.
foreach(module render detect estimate)
  if(EXISTS ${PROJECT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
add_subdirectory(apps)
add_subdirectory(report)  # irtrack report: reads what apps/ writes
if(irtrack_build_python)
  add_subdirectory(python)
endif()
include(IrtrackPackage)  # cmake --install --component dev: libraries, headers, irtrackConfig.cmake

if(IRTRACK_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(IRTRACK_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "IRTRACK_FUZZ needs clang: cmake -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang")
  endif()
  enable_testing()
  add_subdirectory(fuzz)
endif()
if(IRTRACK_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
