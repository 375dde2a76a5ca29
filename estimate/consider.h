// SPDX-License-Identifier: MIT
// Consider covariance of errors in the cameras' pose.
//
// The estimator fits with the pose it is told (sim::KnownCameras): attitude
// from a star tracker, position from the satellite's orbit determination.
// What it does not know of them is a constant bias per camera over the
// whole arc. It is not estimated (with two cameras a tilt trades against
// the target's cross-range position almost one for one), but it is taken
// into account: for the fit's parameters x (state, q) with whitened
// Jacobian A, and the pose errors c ~ N(0, C) with whitened Jacobian A_c,
// a linearized fit moves by S c with S = (A' A)^-1 A' A_c, so its error
// covariance is P + S C S' (Schmidt's consider covariance, as orbit
// determination treats station-position and measurement-bias errors).
// A and A_c are whitened like the fit's residuals: per observation by
// ResidualWhitening (the observations need their motion axes), then by
// the correlated error model
// (estimate/error_model.h) when there is one.
//
// Approximations: A_c is not Huber-weighted (with a systematic error the
// fit widens its threshold, so few observations are down-weighted), and a
// correlated error model fitted to residuals that carry the pose error has
// absorbed part of it already, so the sum leans conservative (mean NEES
// ~4 over the pose-knowledge trade, 6 expected).
//
// The pose parameters per camera: a rotation of the camera frame about its
// x, y and z axes [rad] (two tilts: 1 urad moves the image by ~0.04 px on
// the 2 deg camera; and the roll about the boresight) and an ECEF offset of
// the satellite [m]. Their pixel derivatives are central differences of
// the measurement model (the pixel is linear in them to 1e-9 at these
// sizes).
#pragma once

#include <vector>

#include "estimate/error_model.h"
#include "estimate/trajectory_estimator.h"

namespace irtrack::estimate {

struct CameraKnowledge {
  double pointing_sigma_rad = 0.0;  // [rad] per camera axis
  double position_sigma_m = 0.0;    // [m] per ECEF axis
  bool IsExact() const { return pointing_sigma_rad == 0.0 && position_sigma_m == 0.0; }
};

// d pixel / d (rotation x, y, z [rad], position x, y, z [m]) of one
// observation of `camera` with the target at `state` (ECEF, at t_s).
Eigen::Matrix<double, 2, 6> PoseJacobian(const sim::SatelliteCamera& camera, double t_s,
                                         const sim::Vector6<double>& state,
                                         const sim::BallisticModel& dynamics,
                                         const sim::LosOptions& los, double drag_factor);

// S C S' in [m, m/s] and q (7 x 7, q's row and column zero unless
// drag_log_sigma > 0 with drag on), for the fit at (state, q) of
// `observations` (their covariances are the weights) under `model`
// (model.cameras: the pose the fit used) and `error_model`; `knowledge` has
// one entry per camera of the model. Zero when every camera's pose is exact.
Matrix7d ConsiderCovariance(const std::vector<Observation>& observations, const ProblemModel& model,
                            const sim::Vector6<double>& state, double log_drag_factor,
                            double drag_log_sigma, const ErrorModel& error_model,
                            const std::vector<CameraKnowledge>& knowledge);

}  // namespace irtrack::estimate
