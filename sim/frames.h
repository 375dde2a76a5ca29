// SPDX-License-Identifier: MIT
// ECI <-> ECEF.
//
// irtrack's inertial frame (ECI) is the non-rotating frame that coincides
// with ECEF at the scenario epoch (t = 0, launch). ECEF turns about +z at
// kEarthRotationRate, so a vector fixed in ECEF appears in ECI rotated by
// +w t:  x_eci = Rz(w t) x_ecef,  v_eci = Rz(w t) (v_ecef + w x r_ecef).
// Precession, nutation and polar motion are left out: over a 10-minute
// flight they move the pole by well under 1e-7 rad, far below a pixel
// (2.7e-5 rad), and they are common to both cameras and the target.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

#include "sim/earth.h"

namespace irtrack::sim {

template <typename T>
using Vector3 = Eigen::Matrix<T, 3, 1>;

// Rotates v about +z by `angle` [rad] (active rotation), for any scalar type.
template <typename T, typename A>
Vector3<T> RotateZ(const A& angle, const Vector3<T>& v) {
  using std::cos;
  using std::sin;
  const A c = cos(angle), s = sin(angle);
  return Vector3<T>(c * v.x() - s * v.y(), s * v.x() + c * v.y(), v.z());
}

template <typename T>
Vector3<T> EciFromEcefPosition(const T& t_s, const Vector3<T>& r_ecef) {
  return RotateZ(T(kEarthRotationRate) * t_s, r_ecef);
}

template <typename T>
Vector3<T> EcefFromEciPosition(const T& t_s, const Vector3<T>& r_eci) {
  return RotateZ(T(-kEarthRotationRate) * t_s, r_eci);
}

template <typename T>
Vector3<T> EciFromEcefVelocity(const T& t_s, const Vector3<T>& r_ecef, const Vector3<T>& v_ecef) {
  const Vector3<T> omega(T(0), T(0), T(kEarthRotationRate));
  return RotateZ(T(kEarthRotationRate) * t_s, Vector3<T>(v_ecef + omega.cross(r_ecef)));
}

template <typename T>
Vector3<T> EcefFromEciVelocity(const T& t_s, const Vector3<T>& r_eci, const Vector3<T>& v_eci) {
  const Vector3<T> omega(T(0), T(0), T(kEarthRotationRate));
  const Vector3<T> r_ecef = EcefFromEciPosition(t_s, r_eci);
  return Vector3<T>(EcefFromEciPosition(t_s, v_eci) - omega.cross(r_ecef));
}

}  // namespace irtrack::sim
