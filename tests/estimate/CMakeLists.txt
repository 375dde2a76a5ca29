# SPDX-License-Identifier: MIT
irtrack_add_test(NAME estimate/trajectory_estimator_test SRCS trajectory_estimator_test.cc
  DEPS irtrack_estimate irtrack_apps)
