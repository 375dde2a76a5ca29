// SPDX-License-Identifier: MIT
// ECI <-> ECEF: round trips for position and velocity, the rotation sense,
// and the transport term w x r checked by differentiating a trajectory.
#include "sim/frames.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/units.h"
#include "tests/testutil/numeric_diff.h"
#include "tests/testutil/testutil.h"

namespace irtrack::sim {
namespace {

using testutil::EigenNear;

const double kTimes[] = {-3600.0, -0.125, 0.0, 0.043, 80.0, 618.6, 86164.0905, 1e6};

std::vector<Eigen::Vector3d> Points() {
  return {{kWgs84A, 0, 0},           {0, 0, kWgs84B},
          {5162851.79, 180290.76, 3728191.68}, {-4.2e7, 1.3e6, -2e5},
          {1.0, -2.0, 3.0}};
}

TEST(Frames, PositionRoundTrip) {
  for (const double t : kTimes) {
    for (const Eigen::Vector3d& r : Points()) {
      const Eigen::Vector3d eci = EciFromEcefPosition(t, r);
      EXPECT_NEAR(eci.norm(), r.norm(), 1e-15 * r.norm() + 1e-15);  // a rotation
      EXPECT_EQ(eci.z(), r.z());                                     // about z
      // Rounding of cos/sin: ~1e-16 relative per rotation.
      EXPECT_THAT(EcefFromEciPosition(t, eci), EigenNear(r, 4e-16 * r.norm() + 1e-15)) << t;
    }
  }
}

TEST(Frames, VelocityRoundTrip) {
  const std::vector<Eigen::Vector3d> velocities = {
      {0, 0, 0}, {820.9, 1458.4, 2410.4}, {-7500.0, 10.0, -3.0}};
  for (const double t : kTimes) {
    for (const Eigen::Vector3d& r : Points()) {
      for (const Eigen::Vector3d& v : velocities) {
        const Eigen::Vector3d r_eci = EciFromEcefPosition(t, r);
        const Eigen::Vector3d v_eci = EciFromEcefVelocity(t, r, v);
        // Rounding: a few ulp of the largest term, |v| or |w x r| (3 km/s at GEO).
        const double scale = v.norm() + kEarthRotationRate * r.norm();
        EXPECT_THAT(EcefFromEciVelocity(t, r_eci, v_eci), EigenNear(v, 1e-15 * scale + 1e-15)) << t;
      }
    }
  }
}

TEST(Frames, CoincideAtEpochAndTurnEastwards) {
  const Eigen::Vector3d r(kWgs84A, 0, 0);
  EXPECT_EQ(EciFromEcefPosition(0.0, r), r);
  // A point fixed on the equator at lon 0 moves towards +y (east) in ECI at
  // w a = 465.1 m/s, and is back after one sidereal rotation 2 pi / w.
  const Eigen::Vector3d v_eci = EciFromEcefVelocity(0.0, r, Eigen::Vector3d(Eigen::Vector3d::Zero()));
  EXPECT_THAT(v_eci, EigenNear(Eigen::Vector3d(0, kEarthRotationRate * kWgs84A, 0), 1e-12));
  EXPECT_NEAR(v_eci.norm(), 465.1, 0.05);
  // 2 pi / w = 86164.1006 s: the sidereal day (86164.0905 s) to the 7
  // digits of the WGS84 rate.
  const double sidereal_s = 2.0 * kPi / kEarthRotationRate;
  EXPECT_NEAR(sidereal_s, 86164.0905, 0.02);
  EXPECT_THAT(EciFromEcefPosition(sidereal_s, r), EigenNear(r, 1e-8));
  const Eigen::Vector3d quarter = EciFromEcefPosition(sidereal_s / 4.0, r);
  EXPECT_THAT(quarter, EigenNear(Eigen::Vector3d(0, kWgs84A, 0), 1e-8));
}

TEST(Frames, VelocityIsTheTimeDerivativeOfPosition) {
  // An ECEF trajectory r(t) = r0 + v0 t + a0 t^2 / 2: the ECI velocity from
  // EciFromEcefVelocity must be d/dt of EciFromEcefPosition(t, r(t)).
  const Eigen::Vector3d r0(5.19e6, 2.14e5, 3.79e6), v0(820.9, 1458.4, 2410.4), a0(-3, 1, -7);
  auto r_ecef = [&](double t) -> Eigen::Vector3d { return r0 + v0 * t + 0.5 * a0 * t * t; };
  for (const double t : {0.0, 80.0, 400.0}) {
    const auto f = [&](const Eigen::VectorXd& x) -> Eigen::VectorXd {
      return EciFromEcefPosition(x[0], r_ecef(x[0]));
    };
    const Eigen::MatrixXd numeric =
        testutil::NumericJacobian(f, Eigen::VectorXd::Constant(1, t), Eigen::VectorXd::Constant(1, 0.01));
    const Eigen::Vector3d v_eci = EciFromEcefVelocity(t, r_ecef(t), Eigen::Vector3d(v0 + a0 * t));
    // Five-point stencil at h = 0.01 s: truncation ~ h^4 w^5 r, rounding
    // ~ 1e-16 * 7e6 m / 0.01 s = 7e-8 m/s.
    EXPECT_THAT(Eigen::Vector3d(numeric.col(0)), EigenNear(v_eci, 1e-6)) << t;
  }
}

TEST(Frames, RotateZWorksForAnyAngleType) {
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX();
  EXPECT_THAT(RotateZ(kPi / 2.0, x), EigenNear(Eigen::Vector3d::UnitY(), 1e-16));
  EXPECT_THAT(RotateZ(-kPi / 2.0, x), EigenNear(Eigen::Vector3d(0, -1, 0), 1e-16));
}

}  // namespace
}  // namespace irtrack::sim
