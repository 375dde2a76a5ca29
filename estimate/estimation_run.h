// SPDX-License-Identifier: MIT
// One estimation from tracks: choose the epoch (detected burn-out + margin)
// and the window, fit (subpixel or paper method), predict the impact.
//
// Window "ballistic": a pilot fit on the first `pilot_span_s` after the
// epoch predicts when the target descends through the scenario's terminal
// altitude; the final fit uses the observations up to then. The truth is
// never consulted.
#pragma once

#include <string>
#include <vector>

#include "core/detection.h"
#include "estimate/consider.h"
#include "estimate/estimation_config.h"
#include "estimate/impact.h"
#include "estimate/trajectory_estimator.h"
#include "sim/scenario.h"

namespace irtrack::estimate {

struct BurnoutEstimate {
  double t_s = 0.0;      // [s] detected burn-out time
  double sigma_s = 0.0;  // [s] its 1-sigma
};

struct EstimationResult {
  std::string method;  // subpixel | paper
  double window_begin_s = 0.0;
  double window_end_s = 0.0;
  std::string window;
  BurnoutEstimate burnout;
  ProblemModel model;
  double drag_log_sigma = 0.0;  // prior sigma of ln(drag factor); 0: drag taken as exact
  // Per camera of the model, the pose knowledge the covariance considers
  // (the scenario's satellites[].knowledge).
  std::vector<CameraKnowledge> knowledge;
  TrajectoryEstimate estimate;
  ImpactPrediction impact;
  double run_time_s = 0.0;  // tracks -> estimate + impact

  bool IsUsable() const { return estimate.summary.IsUsable() && impact.valid; }
  std::string Failure() const;
};

inline constexpr double kPilotSpanS = 120.0;

EstimationResult RunEstimation(const std::vector<Track>& tracks,
                               const std::vector<sim::SatelliteCamera>& cameras,
                               const BurnoutEstimate& burnout, const EstimationConfig& config,
                               const sim::Scenario& scenario, const std::string& method);

// Time at which a propagated state first descends through `altitude_m`
// after its apogee, or nullopt within max_flight_s.
std::optional<double> PredictDescentThrough(const sim::BallisticModel& model, double epoch_s,
                                            const sim::Vector6<double>& state, double altitude_m,
                                            double max_flight_s = 7200.0);

}  // namespace irtrack::estimate
