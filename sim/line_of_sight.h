// SPDX-License-Identifier: MIT
// The apparent line of sight from a satellite camera to the target: the one
// function that the renderer's truth and the estimator's model both use.
//
// For a frame received at t_r (mid-exposure) by a satellite fixed in ECEF:
// 1. Light time, solved in the inertial frame: the light that arrives at the
//    satellite's inertial position S(t_r) left the target at t_e with
//        c (t_r - t_e) = | X(t_e) - S(t_r) |,
//    X, S inertial. Fixed-point iteration contracts by |v|/c ~ 1e-5 per step;
//    three iterations reach 1e-15 s for a ballistic target.
//    In ECEF axes at t_r this is d = Rz(-w (t_r - t_e)) x_ecef(t_e) - s_ecef.
// 2. Aberration (first order in beta = v/c, the O(beta^2) ~ 1e-10 rad rest is
//    4e-6 px): the apparent direction is (u + v_sat/c) normalised, v_sat the
//    satellite's inertial velocity w x s (3.07 km/s at GEO, ~0.37 px here).
// Light time moves the target image by ~0.12 s of its motion (~0.4 px in the
// reference scenario); both corrections are switched off with
// LosOptions{false, false} for studies of their size.
//
// Templated on the scalar (double or ceres::Jet) and on the target motion:
// `position_at(t)` returns the ECEF target position at emission time t (a
// scalar of type T).
#pragma once

#include <Eigen/Core>
#include <cmath>

#include "core/units.h"
#include "sim/earth.h"
#include "sim/frames.h"

namespace irtrack::sim {

struct LosOptions {
  bool light_time = true;
  bool aberration = true;
  int light_time_iterations = 3;
};

template <typename T>
struct ApparentLos {
  Vector3<T> direction_ecef;  // unit, apparent, in ECEF axes at t_r
  T range_m;                  // inertial light path length c (t_r - t_e) [m]
  T emit_time_s;              // t_e [s]
};

template <typename T, typename PositionAt>
ApparentLos<T> ApparentLineOfSight(const Eigen::Vector3d& satellite_ecef, double receive_time_s,
                                   const PositionAt& position_at, const LosOptions& options) {
  using std::sqrt;
  const Vector3<T> s = satellite_ecef.cast<T>();
  const T t_r(receive_time_s);
  T t_e = t_r;
  Vector3<T> d = position_at(t_e) - s;
  if (options.light_time) {
    for (int i = 0; i < options.light_time_iterations; ++i) {
      t_e = t_r - d.norm() / T(kSpeedOfLight);
      const Vector3<T> x_e = position_at(t_e);
      d = RotateZ(T(-kEarthRotationRate) * (t_r - t_e), x_e) - s;
    }
  }
  ApparentLos<T> los;
  los.range_m = d.norm();
  los.emit_time_s = t_e;
  Vector3<T> u = d / los.range_m;
  if (options.aberration) {
    const Eigen::Vector3d v_sat = EarthRotationVector().cross(satellite_ecef);
    u += (v_sat / kSpeedOfLight).cast<T>();
    u /= u.norm();
  }
  los.direction_ecef = u;
  return los;
}

}  // namespace irtrack::sim
