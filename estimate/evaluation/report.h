// SPDX-License-Identifier: MIT
// Errors of an estimate against the truth, as the paper's Table III, plus
// what the paper could not say: whether the covariance is honest (NEES,
// impact inside the 90 % ellipse) and how close the result is to the
// Cramer-Rao bound of the same observations.
//
// The only place in estimate/ that reads the truth.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "estimate/boost_run.h"
#include "estimate/estimation_run.h"
#include "sim/flight.h"

namespace irtrack::estimate {

struct Report {
  std::string method;
  bool usable = false;
  std::string failure;
  std::string window;
  double epoch_s = 0.0;
  double burnout_error_s = 0.0;          // detected - light time - true burn-out (emission times)
  int num_observations = 0;
  double rms_residual_px = 0.0;
  double rms_normalized = 0.0;
  Eigen::Vector3d position_error_m = Eigen::Vector3d::Zero();   // ECEF, estimate - truth
  Eigen::Vector3d velocity_error_mps = Eigen::Vector3d::Zero();
  double nees = 0.0;                     // 6-dof state NEES
  double nees_white = 0.0;               // with the white-noise covariance (= nees for a white model)
  std::string error_model;               // the fit's centroid error model, described
  double impact_error_km = 0.0;          // geodesic distance predicted - true impact
  double impact_time_error_s = 0.0;
  double impact_mahalanobis2 = 0.0;      // of the true impact in the predicted ground covariance
  bool inside_90 = false;                // mahalanobis2 <= chi2_2(0.9)
  GroundEllipse ellipse;                 // predicted (1-sigma axes, CEPs)
  double true_lat_deg = 0.0, true_lon_deg = 0.0;
  double predicted_lat_deg = 0.0, predicted_lon_deg = 0.0;
  // The Cramer-Rao bound of the same observations (their own covariances)
  // at the true state, mapped to the impact point like the estimate.
  double crlb_cep50_km = 0.0;
  double crlb_cep90_km = 0.0;
  // The bound of the fit's own correlated error model, when it has one
  // (0 otherwise): what a perfect estimator could do if the errors were as
  // the model says; the white bound above ignores the correlation.
  double crlb_correlated_cep50_km = 0.0;
  // The white bound plus what the cameras' pose knowledge adds to an
  // estimator that fits with the pose it is told (the consider covariance,
  // estimate/consider.h, taken at the estimate, so only for a usable one);
  // 0 when the pose is exact. The figure to hold the impact error against
  // when satellites[].knowledge is set.
  double crlb_with_pose_cep50_km = 0.0;
  double crlb_position_sigma_m = 0.0;    // sqrt(trace) of the position block
  double crlb_velocity_sigma_mps = 0.0;
  double estimate_time_s = 0.0;
  // The truth's C_D factor of this seed (vehicle.cd_dispersion_log_sigma;
  // 1 without a dispersion): TruthTrajectory::cd_scale.
  double truth_cd_scale = 1.0;
  // The boost fit (method "boost") only: its epoch is the fitted burn-out,
  // position/velocity errors are those of the burn-out state against the
  // truth's at its own cut-off, and nees is that state's.
  bool has_launch = false;
  double launch_point_error_m = 0.0;     // pad, geodesic distance
  double launch_time_error_s = 0.0;      // fitted - true lift-off
  double launch_mahalanobis2 = 0.0;      // of the true pad in the launch ellipse
  double launch_cep50_m = 0.0;
};

// `crlb_observations`: the observations whose Fisher information bounds the
// problem (for the paper method, the subpixel observations of the same run).
Report MakeReport(const sim::TruthTrajectory& truth, const EstimationResult& result,
                  const std::vector<Observation>& crlb_observations);

// The boost fit against the truth (see Report's boost fields).
Report MakeBoostReport(const sim::TruthTrajectory& truth, const BoostRunResult& result);

// A Table III-like text table of one or more reports side by side,
// optionally with the paper's published figures as the last column.
std::string ReportTable(const std::vector<Report>& reports, bool with_paper_column);

// The paper's Table III, as published.
struct PaperTable3 {
  static constexpr double kCostPx = 1.051;
  static constexpr double kImpactErrorKm = 34.001;
  static constexpr double kXErrorM = 1103.129;
  static constexpr double kYErrorM = 2439.670;
  static constexpr double kVxErrorMps = 2.695;
  static constexpr double kVyErrorMps = 82.851;
  static constexpr double kThirdVelocityMps = 84.579;  // unlabelled in the paper
};

}  // namespace irtrack::estimate
