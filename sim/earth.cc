// SPDX-License-Identifier: MIT
#include "sim/earth.h"

#include <GeographicLib/Geocentric.hpp>
#include <GeographicLib/Geodesic.hpp>
#include <cmath>

#include "core/units.h"

namespace irtrack::sim {

Geodetic GeodeticFromDegrees(double latitude_deg, double longitude_deg, double height_m) {
  return {DegToRad(latitude_deg), DegToRad(longitude_deg), height_m};
}

Eigen::Vector3d EcefFromGeodetic(const Geodetic& g) {
  Eigen::Vector3d p;
  GeographicLib::Geocentric::WGS84().Forward(RadToDeg(g.latitude_rad), RadToDeg(g.longitude_rad),
                                             g.height_m, p.x(), p.y(), p.z());
  return p;
}

Geodetic GeodeticFromEcef(const Eigen::Vector3d& p) {
  double lat_deg = 0.0, lon_deg = 0.0, h = 0.0;
  GeographicLib::Geocentric::WGS84().Reverse(p.x(), p.y(), p.z(), lat_deg, lon_deg, h);
  return {DegToRad(lat_deg), DegToRad(lon_deg), h};
}

Eigen::Matrix3d EnuFromEcef(double lat, double lon) {
  const double sl = std::sin(lat), cl = std::cos(lat);
  const double so = std::sin(lon), co = std::cos(lon);
  Eigen::Matrix3d m;
  m << -so, co, 0.0,             // east
      -sl * co, -sl * so, cl,    // north
      cl * co, cl * so, sl;      // up
  return m;
}

double EllipsoidHeight(const Eigen::Vector3d& p) { return GeodeticFromEcef(p).height_m; }

GeodesicResult GeodesicInverse(const Geodetic& a, const Geodetic& b) {
  double s12 = 0.0, azi1 = 0.0, azi2 = 0.0;
  GeographicLib::Geodesic::WGS84().Inverse(RadToDeg(a.latitude_rad), RadToDeg(a.longitude_rad),
                                           RadToDeg(b.latitude_rad), RadToDeg(b.longitude_rad),
                                           s12, azi1, azi2);
  return {s12, DegToRad(azi1)};
}

}  // namespace irtrack::sim
