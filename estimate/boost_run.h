// SPDX-License-Identifier: MIT
// One boost-phase estimation from tracks (estimate/boost_estimator.h): the
// observations up to the detected burn-out + tail, the fit, and its files:
//   estimate_boost.yaml              the fitted parameters with names and
//                                    covariance, the launch point and time
//                                    with the launch ellipse, the burn-out
//                                    state with its 7x7 covariance (state,
//                                    ln beta; names beside it), the impact
//                                    with its ellipse, the Cramer-Rao bound
//   estimate_boost_observations.csv  the observations as fitted, with their
//                                    plume share and residuals
// (docs/formats.md describes every key and column.)
#pragma once

#include <string>
#include <vector>

#include "core/detection.h"
#include "estimate/boost_estimator.h"
#include "estimate/estimation_config.h"
#include "estimate/estimation_run.h"
#include "sim/scenario.h"

namespace irtrack::estimate {

struct BoostRunResult {
  BurnoutEstimate burnout;  // the detector's (reception time)
  std::vector<sim::SatelliteCamera> cameras;
  BoostEstimate estimate;
  double run_time_s = 0.0;

  bool IsUsable() const { return estimate.summary.IsUsable() && estimate.impact.valid; }
  std::string Failure() const;
};

BoostRunResult RunBoostEstimation(const std::vector<Track>& tracks,
                                  const std::vector<sim::SatelliteCamera>& cameras,
                                  const BurnoutEstimate& burnout, const EstimationConfig& config,
                                  const sim::Scenario& scenario);

std::string BoostYaml(const BoostRunResult& result);
std::string BoostObservationsCsv(const BoostRunResult& result);
// A few lines for the console.
std::string BoostSummaryText(const BoostRunResult& result);

}  // namespace irtrack::estimate
