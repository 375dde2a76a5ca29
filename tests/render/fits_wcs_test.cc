// SPDX-License-Identifier: MIT
#include "render/fits_wcs.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

#include "core/units.h"
#include "tests/estimate/estimate_fixture.h"

namespace irtrack::render {
namespace {

TEST(FitsWcs, GcrsFromItrsIsARotationThatTurnsWithTheEarth) {
  const UtcTime t0 = ParseUtc("2030-01-01T00:00:00Z", "t");
  const Eigen::Matrix3d r0 = GcrsFromItrs(t0);
  EXPECT_NEAR((r0 * r0.transpose() - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-12);
  EXPECT_NEAR(r0.determinant(), 1.0, 1e-12);
  // The pole moves by precession only (~0.4 deg from J2000 by 2030).
  EXPECT_LT(std::acos((r0 * Eigen::Vector3d::UnitZ()).z()), DegToRad(0.5));
  // One sidereal day later the Earth has turned once: Greenwich is back.
  const Eigen::Matrix3d r1 = GcrsFromItrs(t0.Plus(86164.0905));
  const double angle = std::acos(std::clamp((r0 * Eigen::Vector3d::UnitX()).dot(r1 * Eigen::Vector3d::UnitX()), -1.0, 1.0));
  EXPECT_LT(angle, 1e-6);  // general precession: 0.137 arcsec (6.6e-7 rad) a day
  const Eigen::Matrix3d r6 = GcrsFromItrs(t0.Plus(21600.0));  // a quarter of a day: ~90 deg
  EXPECT_NEAR(RadToDeg(std::acos((r0 * Eigen::Vector3d::UnitX()).dot(r6 * Eigen::Vector3d::UnitX()))), 90.25, 0.05);
}

TEST(FitsWcs, TheTanFitReproducesEveryPixelsDirection) {
  const testutil::ReferenceWorld& world = testutil::PaperWorld();
  const UtcTime t = ParseUtc("2030-01-01T00:01:40Z", "t");
  for (const sim::SatelliteCamera& camera : world.cameras) {
    const TanWcs wcs = FitTanWcs(camera, t);
    EXPECT_LT(wcs.max_residual_px, 1e-3) << camera.id;
    const Eigen::Matrix3d r = GcrsFromItrs(t);
    const double f = std::sqrt(camera.intrinsics[0] * camera.intrinsics[1]);
    // Off the fit's grid, corners included.
    for (const Eigen::Vector2d p : {Eigen::Vector2d(camera.intrinsics[2], camera.intrinsics[3]), Eigen::Vector2d(3.3, 7.7),
                                    Eigen::Vector2d(camera.width_px - 1.0, camera.height_px - 1.0),
                                    Eigen::Vector2d(400.25, 800.75)}) {
      const Eigen::Vector3d a = TanDirection(wcs, p.x() + 1.0, p.y() + 1.0);
      const Eigen::Vector3d b = CelestialDirection(camera, r, p);
      EXPECT_LT(std::atan2(a.cross(b).norm(), a.dot(b)) * f, 0.01) << camera.id << " at " << p.transpose();
    }
    // The satellite's aberration (3.07 km/s: 10 urad, ~0.37 px) is removed.
    const Eigen::Vector3d apparent = r * camera.DirectionFromPixel({640.0, 480.0});
    const double shift_px = std::acos(apparent.dot(CelestialDirection(camera, r, {640.0, 480.0}))) * f;
    EXPECT_NEAR(shift_px, 3074.6 / kSpeedOfLight * f, 0.05);
  }
}

}  // namespace
}  // namespace irtrack::render
