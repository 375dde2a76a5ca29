# SPDX-License-Identifier: MIT
irtrack_add_library(NAME irtrack_sim
  SRCS atmosphere.cc earth.cc flight.cc gravity.cc satellite_camera.cc scenario.cc truth_io.cc
  DEPS irtrack_core Eigen3::Eigen PkgConfig::GEOGRAPHICLIB Boost::boost yaml-cpp)
