# SPDX-License-Identifier: MIT
# A project of someone else's that builds on the installed irtrack package.
cmake_minimum_required(VERSION 3.22)
project(irtrack_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(irtrack 0.1 REQUIRED)
add_executable(consumer main.cc)
target_link_libraries(consumer PRIVATE irtrack::render irtrack::detect irtrack::estimate)
