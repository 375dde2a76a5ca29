# SPDX-License-Identifier: MIT
irtrack_add_library(NAME irtrack_estimate
  SRCS consider.cc cost_functions.cc error_model.cc estimation_config.cc estimation_run.cc impact.cc initial_guess.cc
       observation.cc trajectory_estimator.cc estimate_io.cc evaluation/report.cc
       boost_estimator.cc boost_observations.cc boost_run.cc trajectory_export.cc
  DEPS irtrack_core irtrack_sim Ceres::ceres)
