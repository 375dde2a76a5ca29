# SPDX-License-Identifier: MIT
irtrack_add_test(NAME estimate/error_model_test SRCS error_model_test.cc DEPS irtrack_estimate)
irtrack_add_test(NAME estimate/observation_test SRCS observation_test.cc DEPS irtrack_estimate)
irtrack_add_test(NAME estimate/cost_functions_test SRCS cost_functions_test.cc DEPS irtrack_estimate irtrack_apps)
irtrack_add_test(NAME estimate/impact_test SRCS impact_test.cc DEPS irtrack_estimate irtrack_apps)
irtrack_add_test(NAME estimate/trajectory_export_test SRCS trajectory_export_test.cc DEPS irtrack_estimate irtrack_apps)
irtrack_add_test(NAME estimate/trajectory_estimator_test SRCS trajectory_estimator_test.cc
  DEPS irtrack_estimate irtrack_apps)
irtrack_add_test(NAME estimate/consider_test SRCS consider_test.cc DEPS irtrack_estimate irtrack_apps)
irtrack_add_test(NAME estimate/boost_estimator_test SRCS boost_estimator_test.cc DEPS irtrack_estimate irtrack_apps)
