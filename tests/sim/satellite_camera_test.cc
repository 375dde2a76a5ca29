// SPDX-License-Identifier: MIT
// Satellite camera geometry: look_at (target at the image centre, north
// up, east right), pan/tilt signs as documented, pixel <-> direction round
// trips at GEO, the FOV test, the satellite's inertial velocity, and the
// Earth-occlusion test (in view, behind the Earth, grazing the limb).
#include "sim/satellite_camera.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/units.h"
#include "tests/testutil/numeric_diff.h"
#include "tests/testutil/testutil.h"

namespace irtrack::sim {
namespace {

using testutil::EigenNear;
using testutil::PrintFigure;

// Table II, satellite 1, staring at the middle of the paper flight.
SatelliteCamera PaperCamera() {
  SatelliteCamera c;
  c.id = "sat1";
  c.position_ecef = EcefFromGeodetic(GeodeticFromDegrees(0.0, 4.0, 36000e3));
  c.cam_from_ecef = CamFromEcefLookAtGeodetic(c.position_ecef, GeodeticFromDegrees(39.0, 6.0, 190e3));
  c.intrinsics = PinholeModel::FromFov(1280, 960, DegToRad(2.0), DegToRad(1.6));
  c.width_px = 1280;
  c.height_px = 960;
  c.frame_rate_hz = 10.0;
  c.first_frame_s = 0.043;
  return c;
}

Eigen::Vector2d PixelOf(const SatelliteCamera& c, const Geodetic& g) {
  const auto pixel = c.PixelFromDirection(EcefFromGeodetic(g) - c.position_ecef);
  EXPECT_TRUE(pixel.has_value());
  return pixel.value_or(Eigen::Vector2d::Constant(NAN));
}

void ExpectRotation(const Eigen::Matrix3d& m) {
  EXPECT_THAT(Eigen::MatrixXd(m * m.transpose()), EigenNear(Eigen::MatrixXd(Eigen::Matrix3d::Identity()), 1e-15));
  EXPECT_NEAR(m.determinant(), 1.0, 1e-15);  // right-handed: x = y cross z
}

TEST(CamFromEcefLookAt, TargetAtTheImageCentreNorthUpEastRight) {
  const SatelliteCamera c = PaperCamera();
  ExpectRotation(c.cam_from_ecef);
  const Eigen::Vector2d centre = PixelOf(c, GeodeticFromDegrees(39.0, 6.0, 190e3));
  EXPECT_THAT(centre, EigenNear(Eigen::Vector2d(639.5, 479.5), 1e-9));
  // North of the target is up in the image (smaller v), and on the same
  // column: "up" is north projected on the image plane.
  const Eigen::Vector2d north = PixelOf(c, GeodeticFromDegrees(39.1, 6.0, 190e3));
  EXPECT_LT(north.y(), centre.y() - 5.0);
  // Seen from outside the Earth with north up, east is to the right.
  const Eigen::Vector2d east = PixelOf(c, GeodeticFromDegrees(39.0, 6.1, 190e3));
  EXPECT_GT(east.x(), centre.x() + 5.0);
  // The projected local north at the target is exactly along -v.
  const Geodetic target = GeodeticFromDegrees(39.0, 6.0, 190e3);
  const Eigen::Vector3d north_ecef = EnuFromEcef(target.latitude_rad, target.longitude_rad).row(1);
  const Eigen::Vector3d north_cam = c.cam_from_ecef * north_ecef;
  EXPECT_NEAR(north_cam.x(), 0.0, 1e-15);
  EXPECT_LT(north_cam.y(), 0.0);
  PrintFigure("look_at: 0.1 deg of latitude north moves the image by", centre.y() - north.y(), "px");
}

TEST(CamFromEcefLookAt, ParallelUpHintIsAProgrammingError) {
  EXPECT_THROW(CamFromEcefLookAt(Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitZ()), std::logic_error);
}

TEST(CamFromEcefPanTilt, ZeroLooksAtTheEarthCentreWithNorthUp) {
  const Eigen::Vector3d sat = EcefFromGeodetic(GeodeticFromDegrees(0.0, 4.0, 36000e3));
  const Eigen::Matrix3d m = CamFromEcefPanTilt(sat, 0.0, 0.0);
  ExpectRotation(m);
  EXPECT_THAT(Eigen::Vector3d(m.row(2)), EigenNear(Eigen::Vector3d(-sat.normalized()), 1e-15));
  EXPECT_LT((m * Eigen::Vector3d::UnitZ()).y(), 0.0);  // ECEF +z (north) is image up
}

TEST(CamFromEcefPanTilt, PositiveTiltLooksNorthAndPositivePanLooksEast) {
  const Geodetic sub = GeodeticFromDegrees(0.0, 4.0, 0.0);
  const Eigen::Vector3d sat = EcefFromGeodetic(GeodeticFromDegrees(0.0, 4.0, 36000e3));
  const Eigen::Matrix3d enu = EnuFromEcef(sub.latitude_rad, sub.longitude_rad);
  const Eigen::Vector3d east = enu.row(0), north = enu.row(1);
  const double angle = DegToRad(5.0);
  for (const double tilt : {-angle, angle}) {
    const Eigen::Vector3d boresight = CamFromEcefPanTilt(sat, 0.0, tilt).row(2);
    // Rotated by exactly |tilt| from nadir, in the meridian plane.
    EXPECT_NEAR(std::acos(boresight.dot(-sat.normalized())), angle, 1e-12);
    EXPECT_NEAR(boresight.dot(east), 0.0, 1e-15);
    EXPECT_EQ(boresight.dot(north) > 0.0, tilt > 0.0) << "tilt " << tilt;
  }
  for (const double pan : {-angle, angle}) {
    const Eigen::Vector3d boresight = CamFromEcefPanTilt(sat, pan, 0.0).row(2);
    EXPECT_NEAR(std::acos(boresight.dot(-sat.normalized())), angle, 1e-12);
    EXPECT_NEAR(boresight.dot(north), 0.0, 1e-15);
    EXPECT_EQ(boresight.dot(east) > 0.0, pan > 0.0) << "pan " << pan;
  }
  // Both: tilt first, then pan about the new camera y axis; the boresight
  // moves north-east and stays a rotation.
  const Eigen::Matrix3d both = CamFromEcefPanTilt(sat, angle, angle);
  ExpectRotation(both);
  const Eigen::Vector3d b = both.row(2);
  EXPECT_GT(b.dot(east), 0.0);
  EXPECT_GT(b.dot(north), 0.0);
  // A pan/tilt towards the paper's stare point lands close to it: pointing
  // at (39N, 6E) from (0, 4E) needs ~6.4 deg of tilt and ~0.3 deg of pan.
  const Eigen::Vector3d target = EcefFromGeodetic(GeodeticFromDegrees(39.0, 6.0, 190e3));
  const Eigen::Vector3d nadir_cam = CamFromEcefPanTilt(sat, 0.0, 0.0) * (target - sat).normalized();
  const double tilt = std::atan2(-nadir_cam.y(), nadir_cam.z());
  const double pan = std::asin(nadir_cam.x());
  const Eigen::Vector3d pointed = CamFromEcefPanTilt(sat, pan, tilt).row(2);
  EXPECT_NEAR(pointed.dot((target - sat).normalized()), 1.0, 1e-12);
  PrintFigure("pan to the paper stare point", RadToDeg(pan), "deg");
  PrintFigure("tilt to the paper stare point", RadToDeg(tilt), "deg");
}

TEST(SatelliteCamera, PixelDirectionPixelRoundTripAtGeo) {
  const SatelliteCamera c = PaperCamera();
  double max_error = 0.0;
  for (double u = -0.5; u < 1280.0; u += 91.5) {
    for (double v = -0.5; v < 960.0; v += 68.5) {
      const Eigen::Vector3d d = c.DirectionFromPixel({u, v});
      EXPECT_NEAR(d.norm(), 1.0, 1e-15);
      for (const double range : {3.5e7, 3.75e7, 4.2e7}) {
        const auto back = c.PixelFromDirection(range * d);
        ASSERT_TRUE(back.has_value());
        EXPECT_THAT(*back, EigenNear(Eigen::Vector2d(u, v), 1e-9));
        max_error = std::max(max_error, (*back - Eigen::Vector2d(u, v)).cwiseAbs().maxCoeff());
      }
    }
  }
  PrintFigure("camera pixel -> ECEF direction -> pixel max error", max_error, "px");
  EXPECT_FALSE(c.PixelFromDirection(-c.DirectionFromPixel({10, 10})).has_value());
}

TEST(SatelliteCamera, InFovCoversExactlyTheSensor) {
  const SatelliteCamera c = PaperCamera();
  EXPECT_TRUE(c.InFov({-0.5, -0.5}));
  EXPECT_TRUE(c.InFov({1279.49, 959.49}));
  EXPECT_FALSE(c.InFov({1279.5, 100.0}));
  EXPECT_FALSE(c.InFov({100.0, 959.5}));
  EXPECT_FALSE(c.InFov({-0.51, 100.0}));
  EXPECT_FALSE(c.InFov({NAN, 100.0}));
}

TEST(SatelliteCamera, FrameTimesAreComputedNotAccumulated) {
  const SatelliteCamera c = PaperCamera();
  EXPECT_EQ(c.FrameTime(0), 0.043);
  EXPECT_EQ(c.FrameTime(6000), 0.043 + 6000.0 / 10.0);
}

TEST(SatelliteCamera, InertialVelocityIsOmegaCrossR) {
  const SatelliteCamera c = PaperCamera();
  const Eigen::Vector3d v = c.InertialVelocityEcef();
  // w (a + 36000 km) = 3090 m/s, due east (the GEO orbital velocity).
  EXPECT_NEAR(v.norm(), kEarthRotationRate * c.position_ecef.norm(), 1e-9);
  EXPECT_NEAR(v.norm(), 3090.3, 0.1);
  const Geodetic g = GeodeticFromEcef(c.position_ecef);
  const Eigen::Vector3d east = EnuFromEcef(g.latitude_rad, g.longitude_rad).row(0);
  EXPECT_NEAR(v.normalized().dot(east), 1.0, 1e-15);
}

// A target beyond the limb whose line of sight from `observer` touches a
// sphere of radius a + tangent_height_m in the equatorial plane.
Eigen::Vector3d TargetBehindLimb(const Eigen::Vector3d& observer, double tangent_height_m) {
  const double rt = kWgs84A + tangent_height_m;
  const double theta = std::acos(rt / observer.norm());
  const Eigen::Vector3d tangent = rt * Eigen::Vector3d(std::cos(theta), std::sin(theta), 0.0);
  return observer + 1.5 * (tangent - observer);
}

TEST(LineOfSightClearsEarth, InViewBehindTheEarthAndGrazing) {
  const Eigen::Vector3d sat(kWgs84A + 36000e3, 0, 0);
  const double margin = 100e3;
  // In view: the paper's target region from its satellite, and a target
  // low inside the atmosphere shell seen from above.
  const SatelliteCamera c = PaperCamera();
  EXPECT_TRUE(LineOfSightClearsEarth(c.position_ecef, EcefFromGeodetic(GeodeticFromDegrees(39, 6, 190e3)), margin));
  EXPECT_TRUE(LineOfSightClearsEarth(c.position_ecef, EcefFromGeodetic(GeodeticFromDegrees(42.3, 11.2, 10.0)), margin));
  EXPECT_TRUE(LineOfSightClearsEarth(sat, Eigen::Vector3d(kWgs84A + 5e3, 0, 0), margin));
  // Behind the Earth: the antipode, and a point just under the far surface.
  EXPECT_FALSE(LineOfSightClearsEarth(sat, Eigen::Vector3d(-kWgs84A - 300e3, 0, 0), margin));
  EXPECT_FALSE(LineOfSightClearsEarth(sat, EcefFromGeodetic(GeodeticFromDegrees(0, 120, 1000e3)), margin));
  // Grazing the limb: a ray through the atmosphere shell and out again is
  // hidden; one above the shell is clear; one through the ground is hidden.
  EXPECT_FALSE(LineOfSightClearsEarth(sat, TargetBehindLimb(sat, -10e3), margin));
  EXPECT_FALSE(LineOfSightClearsEarth(sat, TargetBehindLimb(sat, 50e3), margin));
  EXPECT_FALSE(LineOfSightClearsEarth(sat, TargetBehindLimb(sat, 99e3), margin));
  EXPECT_TRUE(LineOfSightClearsEarth(sat, TargetBehindLimb(sat, 101e3), margin));
  EXPECT_TRUE(LineOfSightClearsEarth(sat, TargetBehindLimb(sat, 150e3), margin));
  EXPECT_TRUE(LineOfSightClearsEarth(sat, TargetBehindLimb(sat, 50e3), 0.0));  // no margin: the ray clears the solid Earth
  // Over the pole the ellipsoid's smaller polar radius counts.
  const Eigen::Vector3d over_pole_observer(0, 0, kWgs84B + 36000e3);
  EXPECT_TRUE(LineOfSightClearsEarth(over_pole_observer, Eigen::Vector3d(0, 0, kWgs84B + 1.0), margin));
  EXPECT_FALSE(LineOfSightClearsEarth(over_pole_observer, Eigen::Vector3d(0, 0, kWgs84B - 1.0), margin));
}

}  // namespace
}  // namespace irtrack::sim
