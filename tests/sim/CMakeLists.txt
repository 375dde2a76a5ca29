# SPDX-License-Identifier: MIT
# Unit tests of sim/: one binary per header. Tests that differentiate with
# ceres::Jet include only <ceres/jet.h> (fast to compile) and do their own
# numeric differences (tests/testutil/numeric_diff.h).
add_library(irtrack_sim_testing STATIC sim_fixtures.cc)
target_link_libraries(irtrack_sim_testing PUBLIC irtrack_sim irtrack_testutil)
irtrack_set_common(irtrack_sim_testing)

irtrack_add_test(NAME sim/earth_test SRCS earth_test.cc DEPS irtrack_sim)
irtrack_add_test(NAME sim/frames_test SRCS frames_test.cc DEPS irtrack_sim)
irtrack_add_test(NAME sim/gravity_test SRCS gravity_test.cc DEPS irtrack_sim Ceres::ceres)
irtrack_add_test(NAME sim/atmosphere_test SRCS atmosphere_test.cc DEPS irtrack_sim Ceres::ceres)
irtrack_add_test(NAME sim/flight_test SRCS flight_test.cc DEPS irtrack_sim irtrack_sim_testing)
irtrack_add_test(NAME sim/ballistic_propagator_test SRCS ballistic_propagator_test.cc
  DEPS irtrack_sim irtrack_sim_testing Ceres::ceres)
irtrack_add_test(NAME sim/camera_model_test SRCS camera_model_test.cc DEPS irtrack_sim Ceres::ceres)
irtrack_add_test(NAME sim/satellite_camera_test SRCS satellite_camera_test.cc DEPS irtrack_sim)
irtrack_add_test(NAME sim/line_of_sight_test SRCS line_of_sight_test.cc
  DEPS irtrack_sim irtrack_sim_testing Ceres::ceres)
irtrack_add_test(NAME sim/truth_io_test SRCS truth_io_test.cc DEPS irtrack_sim irtrack_sim_testing)
# Loads every data/scenarios/*.yaml through the whole-file loader of apps/.
irtrack_add_test(NAME sim/scenario_test SRCS scenario_test.cc DEPS irtrack_sim irtrack_sim_testing irtrack_apps)
