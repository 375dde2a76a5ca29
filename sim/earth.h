// SPDX-License-Identifier: MIT
// The WGS84 Earth: geodetic <-> ECEF through GeographicLib's exact
// Geocentric conversion (error bounded by a few nm), local ENU bases, and
// the Earth rotation rate.
//
// Frames: ECEF = WGS84 Earth-centred, Earth-fixed [m]. Geodetic latitude and
// longitude [rad], height above the ellipsoid [m].
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/wgs84.h"

namespace irtrack::sim {

// WGS84 defining constants (NIMA TR8350.2; core/wgs84.h).
using ::irtrack::kWgs84A;
using ::irtrack::kWgs84B;
using ::irtrack::kWgs84F;
inline constexpr double kWgs84Gm = 3.986004418e14;           // [m^3/s^2] incl. atmosphere
inline constexpr double kEarthRotationRate = 7.292115e-5;    // [rad/s]

struct Geodetic {
  double latitude_rad = 0.0;
  double longitude_rad = 0.0;
  double height_m = 0.0;  // above the WGS84 ellipsoid
};

// Builds a Geodetic from degrees (the unit of YAML files and reports).
Geodetic GeodeticFromDegrees(double latitude_deg, double longitude_deg, double height_m);

Eigen::Vector3d EcefFromGeodetic(const Geodetic& geodetic);
Geodetic GeodeticFromEcef(const Eigen::Vector3d& position_ecef);

// Rows are the local east, north and up unit vectors at (lat, lon), in ECEF,
// so enu = EnuFromEcef(...) * (p_ecef - origin_ecef).
Eigen::Matrix3d EnuFromEcef(double latitude_rad, double longitude_rad);

// Height of a point above the ellipsoid [m] (exact, via GeographicLib).
double EllipsoidHeight(const Eigen::Vector3d& position_ecef);

// Earth's angular velocity vector in ECEF (and in the ECI frame of frames.h).
inline Eigen::Vector3d EarthRotationVector() { return {0.0, 0.0, kEarthRotationRate}; }

// Great-circle (geodesic, on the ellipsoid) distance [m] and forward azimuth
// [rad, clockwise from north] from a to b, through GeographicLib::Geodesic.
struct GeodesicResult {
  double distance_m = 0.0;
  double azimuth1_rad = 0.0;
};
GeodesicResult GeodesicInverse(const Geodetic& a, const Geodetic& b);

}  // namespace irtrack::sim
