// SPDX-License-Identifier: MIT
// WGS84: geodetic <-> ECEF round trips (poles and negative heights
// included), the closed-form ellipsoid formula, ENU bases and geodesics.
#include "sim/earth.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/units.h"
#include "tests/testutil/numeric_diff.h"
#include "tests/testutil/testutil.h"

namespace irtrack::sim {
namespace {

using testutil::EigenNear;
using testutil::PrintFigure;

// Latitudes include both poles and the equator, heights go below the
// ellipsoid (-10 km: deep ocean trenches, h < 0 round trips) and up to GEO.
const double kLatitudesDeg[] = {-90.0, -89.999, -60.0, -36.0, -1e-7, 0.0,
                                1e-7,  28.5,    36.0,  45.0,  89.9999, 90.0};
const double kLongitudesDeg[] = {-180.0, -100.0, -0.5, 0.0, 2.0, 4.0, 90.0, 179.999};
const double kHeightsM[] = {-10e3, -100.0, -1e-3, 0.0, 3.0, 1e3, 100e3, 1000e3, 35786e3};

// Spacing of doubles at x (one unit in the last place).
double Ulp(double x) { return std::nextafter(std::abs(x), 2.0 * std::abs(x) + 1.0) - std::abs(x); }

// A longitude difference wrapped to (-pi, pi].
double WrapAngle(double a) { return std::remainder(a, 2.0 * kPi); }

TEST(Earth, GeodeticEcefGeodeticRoundTrip) {
  double max_angle = 0.0, max_height = 0.0, max_position = 0.0;
  for (const double lat : kLatitudesDeg) {
    for (const double lon : kLongitudesDeg) {
      for (const double h : kHeightsM) {
        const Geodetic g = GeodeticFromDegrees(lat, lon, h);
        const Eigen::Vector3d p = EcefFromGeodetic(g);
        const Geodetic back = GeodeticFromEcef(p);
        const double dlat = std::abs(back.latitude_rad - g.latitude_rad);
        // At a pole the longitude is not defined; compare it elsewhere only.
        const double dlon = std::abs(lat) == 90.0
                                ? 0.0
                                : std::abs(WrapAngle(back.longitude_rad - g.longitude_rad));
        const double dh = std::abs(back.height_m - g.height_m);
        // GeographicLib's Geocentric is exact to a few nm; 1e-12 rad is 6 um
        // at the surface and 1e-9 m a few ulp of 4e7 m (ulp(4.2e7) = 7.5e-9,
        // so at GEO heights the bound is a few ulp instead).
        const double height_tol = std::max(1e-9, 4.0 * Ulp(std::abs(h) + 7e6));
        EXPECT_LT(dlat, 1e-12) << lat << " " << lon << " " << h;
        EXPECT_LT(dlon * std::cos(g.latitude_rad), 1e-12) << lat << " " << lon << " " << h;
        EXPECT_LT(dh, height_tol) << lat << " " << lon << " " << h;
        // And ECEF -> geodetic -> ECEF.
        const double dp = (EcefFromGeodetic(back) - p).norm();
        EXPECT_LT(dp, std::max(1e-9, 4.0 * Ulp(p.norm()))) << lat << " " << lon << " " << h;
        max_angle = std::max({max_angle, dlat, dlon * std::cos(g.latitude_rad)});
        if (std::abs(h) < 2e6) max_height = std::max(max_height, dh);
        max_position = std::max(max_position, dp / std::max(1.0, p.norm()));
      }
    }
  }
  PrintFigure("geodetic round trip max angle error", max_angle, "rad");
  PrintFigure("geodetic round trip max height error (|h| < 2000 km)", max_height, "m");
  PrintFigure("ecef round trip max relative position error", max_position);
}

TEST(Earth, MatchesTheClosedFormEllipsoidFormula) {
  // X = (N + h) cos(lat) cos(lon), Y = (N + h) cos(lat) sin(lon),
  // Z = (N (1 - e^2) + h) sin(lat), N = a / sqrt(1 - e^2 sin^2 lat)
  // (NIMA TR8350.2, eq. 4-14), written here independently of GeographicLib.
  const double e2 = kWgs84F * (2.0 - kWgs84F);
  double max_error = 0.0;
  for (const double lat : kLatitudesDeg) {
    for (const double lon : kLongitudesDeg) {
      for (const double h : kHeightsM) {
        const double phi = DegToRad(lat), lambda = DegToRad(lon);
        const double n = kWgs84A / std::sqrt(1.0 - e2 * std::sin(phi) * std::sin(phi));
        const Eigen::Vector3d expected((n + h) * std::cos(phi) * std::cos(lambda),
                                       (n + h) * std::cos(phi) * std::sin(lambda),
                                       (n * (1.0 - e2) + h) * std::sin(phi));
        const double error = (EcefFromGeodetic(GeodeticFromDegrees(lat, lon, h)) - expected).norm();
        EXPECT_LT(error, 2e-8) << lat << " " << lon << " " << h;  // a few ulp of 4e7 m
        max_error = std::max(max_error, error);
      }
    }
  }
  PrintFigure("ecef vs closed-form max error", max_error, "m");
  // Defining points: the equator at a, the pole at b.
  EXPECT_THAT(EcefFromGeodetic(GeodeticFromDegrees(0, 0, 0)),
              EigenNear(Eigen::Vector3d(kWgs84A, 0, 0), 1e-9));
  EXPECT_THAT(EcefFromGeodetic(GeodeticFromDegrees(90, 0, 0)),
              EigenNear(Eigen::Vector3d(0, 0, kWgs84B), 1e-9));
  EXPECT_NEAR(kWgs84B, 6356752.314245, 1e-6);  // TR8350.2 Table 3.1
}

TEST(Earth, EllipsoidHeightAgreesWithGeodetic) {
  const Eigen::Vector3d p = EcefFromGeodetic(GeodeticFromDegrees(36.0, 2.0, 59624.4));
  EXPECT_NEAR(EllipsoidHeight(p), 59624.4, 1e-8);
  EXPECT_NEAR(EllipsoidHeight(Eigen::Vector3d(0, 0, kWgs84B - 5.0)), -5.0, 1e-9);
}

TEST(Earth, EnuBasisIsOrthonormalRightHandedAndPointsTheRightWay) {
  for (const double lat : kLatitudesDeg) {
    for (const double lon : kLongitudesDeg) {
      const Geodetic g = GeodeticFromDegrees(lat, lon, 0.0);
      const Eigen::Matrix3d enu = EnuFromEcef(g.latitude_rad, g.longitude_rad);
      EXPECT_THAT(Eigen::MatrixXd(enu * enu.transpose()),
                  EigenNear(Eigen::MatrixXd(Eigen::Matrix3d::Identity()), 1e-15));
      EXPECT_NEAR(enu.determinant(), 1.0, 1e-15);  // east x north = up
      if (std::abs(lat) == 90.0) continue;  // east and north are conventions there
      // Each axis is the direction in which the ECEF position moves when
      // the matching geodetic coordinate grows (numeric derivative).
      auto ecef = [&](double dlat, double dlon, double dh) {
        return EcefFromGeodetic({g.latitude_rad + dlat, g.longitude_rad + dlon, g.height_m + dh});
      };
      const double d = 1e-7;  // [rad] 0.6 m on the ground
      const Eigen::Vector3d east = (ecef(0, d, 0) - ecef(0, -d, 0)).normalized();
      const Eigen::Vector3d north = (ecef(d, 0, 0) - ecef(-d, 0, 0)).normalized();
      const Eigen::Vector3d up = (ecef(0, 0, 1.0) - ecef(0, 0, -1.0)).normalized();
      EXPECT_GT(east.dot(enu.row(0)), 1.0 - 1e-12) << lat << " " << lon;
      EXPECT_GT(north.dot(enu.row(1)), 1.0 - 1e-12) << lat << " " << lon;
      EXPECT_GT(up.dot(enu.row(2)), 1.0 - 1e-12) << lat << " " << lon;
    }
  }
  // At the north pole, "up" is +z; at (0, 0), east is +y and north +z.
  EXPECT_THAT(Eigen::Vector3d(EnuFromEcef(kPi / 2, 0.0).row(2)), EigenNear(Eigen::Vector3d::UnitZ(), 1e-15));
  EXPECT_THAT(Eigen::Vector3d(EnuFromEcef(0.0, 0.0).row(0)), EigenNear(Eigen::Vector3d::UnitY(), 1e-15));
  EXPECT_THAT(Eigen::Vector3d(EnuFromEcef(0.0, 0.0).row(1)), EigenNear(Eigen::Vector3d::UnitZ(), 1e-15));
}

TEST(Earth, RotationRateIsTheWgs84Value) {
  // NIMA TR8350.2 Table 3.1: omega = 7292115e-11 rad/s.
  EXPECT_EQ(kEarthRotationRate, 7.292115e-5);
  EXPECT_EQ(EarthRotationVector(), Eigen::Vector3d(0, 0, 7.292115e-5));
  EXPECT_EQ(kWgs84A, 6378137.0);
  EXPECT_EQ(kWgs84F, 1.0 / 298.257223563);
  EXPECT_EQ(kWgs84Gm, 3.986004418e14);
}

TEST(Earth, GeodesicReferenceDistances) {
  // One degree along the equator is a * pi / 180 exactly (a geodesic).
  const GeodesicResult equator =
      GeodesicInverse(GeodeticFromDegrees(0, 0, 0), GeodeticFromDegrees(0, 1, 0));
  EXPECT_NEAR(equator.distance_m, kWgs84A * kPi / 180.0, 1e-6);
  EXPECT_NEAR(equator.azimuth1_rad, kPi / 2.0, 1e-12);  // due east
  // Equator to pole: the WGS84 quarter meridian, 10 001 965.729 m
  // (Karney, J. Geodesy 87 (2013), Table 1 / GeographicLib).
  const GeodesicResult meridian =
      GeodesicInverse(GeodeticFromDegrees(0, 10, 0), GeodeticFromDegrees(90, 10, 0));
  EXPECT_NEAR(meridian.distance_m, 10001965.729, 1e-3);
  EXPECT_NEAR(meridian.azimuth1_rad, 0.0, 1e-12);  // due north
}

}  // namespace
}  // namespace irtrack::sim
