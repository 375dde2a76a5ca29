// SPDX-License-Identifier: MIT
// Gravity.
//
// ZonalGravity: the gravitation of an axisymmetric Earth as a zonal
// spherical-harmonic series,
//   U = mu/r [1 - sum_{n=2..N} J_n (a/r)^n P_n(z/r)],   g = grad U,
// templated on the scalar so that Ceres differentiates it (ceres::Jet). The
// Legendre polynomials and their derivatives come from the stable
// three-term recursions, so the poles are not singular. Frame: any frame
// whose z axis is the Earth's rotation axis (ECEF or irtrack's ECI).
//
// Wgs84Zonals(N) takes mu, a and the even zonals J2, J4, ... of the WGS84
// normal gravity field from GeographicLib::NormalGravity; with N = 8 the
// series reproduces GeographicLib's closed-form normal gravitation to about
// 1e-12 relative above the surface (see tests/sim/gravity_test.cc). The
// normal field has no odd zonals (J3 = 0); J3 can be set by hand for studies.
//
// NormalGravitation(): GeographicLib's closed-form normal gravitation
// (excluding the centrifugal term), the truth model of sim/flight.
#pragma once

#include <Eigen/Core>
#include <array>

#include "sim/frames.h"

namespace irtrack::sim {

struct ZonalGravityModel {
  double mu_m3ps2 = kWgs84Gm;  // [m^3/s^2]
  double radius_m = kWgs84A;   // [m] reference radius of the J_n
  int max_degree = 2;          // highest n used (0 or 1: point mass)
  std::array<double, 9> j{};   // j[n] = J_n (dimensionless), n = 2..8
};

// WGS84 normal-gravity zonals up to max_degree (2..8).
ZonalGravityModel Wgs84Zonals(int max_degree);

// Gravitational acceleration [m/s^2] at position r [m].
template <typename T>
Vector3<T> ZonalGravity(const ZonalGravityModel& model, const Vector3<T>& r) {
  using std::sqrt;
  const T r2 = r.squaredNorm();
  const T rn = sqrt(r2);
  const T inv_r = T(1.0) / rn;
  const T s = r.z() * inv_r;  // sin(geocentric latitude)
  const T mu_over_r = T(model.mu_m3ps2) * inv_r;
  // dU/dr and dU/ds with U = mu/r (1 + sum c_n (a/r)^n P_n(s)), c_n = -J_n.
  T du_dr = -mu_over_r * inv_r;
  T du_ds = T(0.0);
  if (model.max_degree >= 2) {
    T p_prev = T(1.0), p = s;            // P_0, P_1
    T dp_prev = T(0.0), dp = T(1.0);     // P_0', P_1'
    const T ratio = T(model.radius_m) * inv_r;
    T ratio_n = ratio;                   // (a/r)^1
    for (int n = 1; n < model.max_degree; ++n) {
      // Advance to degree n + 1.
      const T p_next = (T(2 * n + 1) * s * p - T(n) * p_prev) / T(n + 1);
      const T dp_next = dp_prev + T(2 * n + 1) * p;
      p_prev = p;
      p = p_next;
      dp_prev = dp;
      dp = dp_next;
      ratio_n *= ratio;
      const int degree = n + 1;
      const double jn = model.j[degree];
      if (jn == 0.0) continue;
      const T term = -T(jn) * ratio_n * mu_over_r;  // mu/r c_n (a/r)^n
      du_dr += -T(degree + 1) * term * p * inv_r;
      du_ds += term * dp;
    }
  }
  // grad r = r/|r|, grad s = e_z/|r| - z r/|r|^3.
  const Vector3<T> e_r = r * inv_r;
  Vector3<T> g = (du_dr - du_ds * s * inv_r) * e_r;
  g.z() += du_ds * inv_r;
  return g;
}

// Apparent acceleration in the rotating ECEF frame of a body under the given
// gravitation and specific force f: a = g(r) + f - 2 w x v - w x (w x r).
template <typename T>
Vector3<T> EcefAcceleration(const Vector3<T>& gravitation, const Vector3<T>& specific_force,
                            const Vector3<T>& r_ecef, const Vector3<T>& v_ecef) {
  const Vector3<T> omega(T(0), T(0), T(kEarthRotationRate));
  return gravitation + specific_force - T(2.0) * omega.cross(v_ecef) -
         omega.cross(omega.cross(r_ecef));
}

// GeographicLib's WGS84 normal gravitation [m/s^2] (no centrifugal term).
Eigen::Vector3d NormalGravitation(const Eigen::Vector3d& r_ecef);

}  // namespace irtrack::sim
