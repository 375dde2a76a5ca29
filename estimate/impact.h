// SPDX-License-Identifier: MIT
// Impact prediction: the epoch state propagated (with drag in the
// atmosphere, sim/ballistic_propagator.h) to ellipsoid height 0, and its
// uncertainty on the ground.
//
// The impact time is found by bisection on the RK4 step that crosses h = 0
// (to 1e-6 s). The linearisation: with J = d r(t_i) / d x0 (autodiff
// through the propagator), up normal n and velocity v at impact, a state
// change moves the surface crossing by
//   d r_s = (I - v n^T / (n^T v)) J d x0,   d t_i = -n^T J d x0 / (n^T v),
// and its east/north components (local ENU at the predicted impact) give the
// 2x2 ground covariance, its 1-sigma ellipse (semi-axes, azimuth of the major
// axis clockwise from north) and the CEP50/CEP90 (radius of the circle
// about the predicted point holding 50/90 % of the Gaussian, by numerical
// integration over angle and bisection).
#pragma once

#include <Eigen/Core>
#include <string>

#include "sim/ballistic_propagator.h"
#include "sim/earth.h"

namespace irtrack::estimate {

struct GroundEllipse {
  double a_m = 0.0;          // 1-sigma semi-major axis [m]
  double b_m = 0.0;          // 1-sigma semi-minor axis [m]
  double azimuth_rad = 0.0;  // of the major axis, clockwise from north, [0, pi)
  double cep50_m = 0.0;
  double cep90_m = 0.0;
};

struct ImpactPrediction {
  bool valid = false;
  std::string failure;
  double t_s = 0.0;
  Eigen::Vector3d position_ecef = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_ecef = Eigen::Vector3d::Zero();
  sim::Geodetic geodetic;
  // d(east, north) / d(x0, q) and d t_impact / d(x0, q).
  Eigen::Matrix<double, 2, 7> ground_jacobian = Eigen::Matrix<double, 2, 7>::Zero();
  Eigen::Matrix<double, 1, 7> time_jacobian = Eigen::Matrix<double, 1, 7>::Zero();
  Eigen::Matrix2d covariance_en = Eigen::Matrix2d::Zero();  // [m^2] east, north
  double sigma_t_s = 0.0;
  GroundEllipse ellipse;
};

// `model` should carry the terminal-phase drag, scaled by exp(q)
// (`log_drag_factor`); `covariance` is that of (state, q), 7x7 (q's row and
// column zero if q is known). Fails (valid = false) if the target does not
// come down within max_flight_s of the epoch.
ImpactPrediction PredictImpact(double epoch_s, const sim::Vector6<double>& state, double log_drag_factor,
                               const Eigen::Matrix<double, 7, 7>& covariance,
                               const sim::BallisticModel& model, double max_flight_s = 7200.0);

GroundEllipse EllipseFromCovariance(const Eigen::Matrix2d& covariance_en);

// Probability that a zero-mean Gaussian with this 2x2 covariance lies within radius r.
double ProbabilityWithinRadius(const Eigen::Matrix2d& covariance, double radius_m);

// East/north offset [m] of `point` from `origin` in origin's local ENU plane.
Eigen::Vector2d EastNorthOffset(const sim::Geodetic& origin, const Eigen::Vector3d& point_ecef);

// chi-square quantile (Boost.Math).
double ChiSquareQuantile(double dof, double probability);

}  // namespace irtrack::estimate
