// SPDX-License-Identifier: MIT
// The WGS84 ellipsoid's defining constants (NIMA TR8350.2) and the one
// geometric test on it that both the renderer (which pixels see the Earth)
// and the detector (where the limb is) need. sim/earth.h re-exports the
// constants; everything else about the Earth lives there.
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace irtrack {

inline constexpr double kWgs84A = 6378137.0;                 // [m] equatorial radius
inline constexpr double kWgs84F = 1.0 / 298.257223563;      // flattening
inline constexpr double kWgs84B = kWgs84A * (1.0 - kWgs84F);  // [m] polar radius

// Whether the ray origin + t dir (t > 0) hits the WGS84 ellipsoid, for an
// origin outside it: in coordinates scaled to the unit sphere, the
// quadratic's near root is positive.
inline bool RayHitsWgs84Ellipsoid(const Eigen::Vector3d& origin_ecef, const Eigen::Vector3d& direction_ecef) {
  const Eigen::Vector3d scale(1.0 / kWgs84A, 1.0 / kWgs84A, 1.0 / kWgs84B);
  const Eigen::Vector3d o = origin_ecef.cwiseProduct(scale);
  const Eigen::Vector3d d = direction_ecef.cwiseProduct(scale);
  const double a = d.squaredNorm();
  const double b = 2.0 * o.dot(d);
  const double c = o.squaredNorm() - 1.0;
  const double discriminant = b * b - 4.0 * a * c;
  if (discriminant < 0.0) return false;
  return -b - std::sqrt(discriminant) > 0.0;
}

}  // namespace irtrack
