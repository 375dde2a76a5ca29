// SPDX-License-Identifier: MIT
// Initialization without the truth.
//
// 1. Triangulation: every `sample_step_s` in the span that at least two
//    cameras observe, each camera's track is interpolated linearly to that
//    time (never across a gap longer than max_gap_s), its pixel back-projected
//    to an ECEF ray (first-order aberration removed), and the rays
//    intersected in the least-squares sense (N >= 2 cameras). The point is
//    tagged with the emission time (minus the light time). Its covariance is
//    (sum_i (I - d_i d_i^T) / (sigma_i^2 rho_i^2))^-1 with sigma_i the
//    angular sigma of the pixel: the 4 deg baseline shows as ~14x more
//    error along the line of sight than across it.
// 2. A quadratic in time fitted to the first `polynomial_span_s` of points
//    gives position and velocity at the epoch.
// 3. A Ceres fit of the ballistic propagator to all the points, whitened by
//    their covariances, refines it (the pixel fit then starts within a
//    fraction of a pixel's worth of state error).
#pragma once

#include <vector>

#include "estimate/cost_functions.h"
#include "estimate/observation.h"

namespace irtrack::estimate {

struct InitialGuessOptions {
  double sample_step_s = 1.0;        // [s] spacing of triangulated points
  double max_gap_s = 1.0;            // [s] no interpolation across a longer gap
  double polynomial_span_s = 60.0;   // [s] of points used by the quadratic
  double min_ray_angle_rad = 1e-3;   // [rad] rays closer to parallel do not triangulate
  int max_iterations = 30;
};

struct TriangulatedPoint {
  double t_s = 0.0;  // emission time [s]
  Eigen::Vector3d position_ecef = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity();  // [m^2]
};

std::vector<TriangulatedPoint> TriangulateTracks(const std::vector<Observation>& observations,
                                                 const std::vector<sim::SatelliteCamera>& cameras,
                                                 const InitialGuessOptions& options);

// The epoch state [m, m/s]. Throws RuntimeFailure (with the reason) if
// fewer than two cameras overlap in time or too few points triangulate.
sim::Vector6<double> InitialState(const std::vector<Observation>& observations,
                                  const ProblemModel& model, const InitialGuessOptions& options);

}  // namespace irtrack::estimate
