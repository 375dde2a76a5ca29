// SPDX-License-Identifier: MIT
// Gravity: the zonal series against GeographicLib's closed-form normal
// gravitation, against mu/r^2, against the J2 and J3 accelerations and the
// gradient of an explicitly written potential, the WGS84 normal gravity at
// the equator and pole, Jet == double, Jet derivatives against numeric
// differences, and the rotating-frame terms of EcefAcceleration.
#include "sim/gravity.h"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <cmath>

#include "core/units.h"
#include "tests/testutil/numeric_diff.h"
#include "tests/testutil/testutil.h"

namespace irtrack::sim {
namespace {

using testutil::EigenNear;
using testutil::PrintFigure;

// Grid of positions: poles, equator, mid-latitudes, from the surface (and
// 1 km below it, a launch pad below sea level is possible) to GEO.
std::vector<Eigen::Vector3d> GridPoints() {
  std::vector<Eigen::Vector3d> points;
  for (const double lat : {-90.0, -63.0, -30.0, 0.0, 15.0, 36.0, 42.3, 75.0, 89.99, 90.0}) {
    for (const double lon : {-100.0, 0.0, 6.0, 137.0}) {
      for (const double h : {-1e3, 0.0, 3e3, 60e3, 330e3, 1000e3, 5000e3, 35786e3}) {
        points.push_back(EcefFromGeodetic(GeodeticFromDegrees(lat, lon, h)));
      }
    }
  }
  return points;
}

double RelativeError(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return (a - b).norm() / b.norm();
}

TEST(ZonalGravity, Wgs84ZonalsOfDegree8MatchGeographicLibNormalGravitation) {
  const ZonalGravityModel model = Wgs84Zonals(8);
  double max_rel = 0.0;
  for (const Eigen::Vector3d& r : GridPoints()) {
    const double rel = RelativeError(ZonalGravity(model, r), NormalGravitation(r));
    // The series is truncated after J8; J10 ~ 3e-14 and rounding of the
    // recursion ~1e-15: 1e-12 relative (1e-11 m/s^2) is the stated accuracy.
    EXPECT_LT(rel, 1e-12) << r.transpose();
    max_rel = std::max(max_rel, rel);
  }
  PrintFigure("zonal(8) vs GeographicLib NormalGravitation, max relative error", max_rel);
  // Truncating at J2 or J4 is visibly worse: J4 ~ 2.4e-6, J6 ~ 6e-9.
  const Eigen::Vector3d surface = EcefFromGeodetic(GeodeticFromDegrees(45.0, 0.0, 0.0));
  const double rel2 = RelativeError(ZonalGravity(Wgs84Zonals(2), surface), NormalGravitation(surface));
  const double rel4 = RelativeError(ZonalGravity(Wgs84Zonals(4), surface), NormalGravitation(surface));
  PrintFigure("J2-only vs normal gravitation at 45 deg, surface", rel2);
  PrintFigure("J2+J4 vs normal gravitation at 45 deg, surface", rel4);
  EXPECT_GT(rel2, 1e-7);
  EXPECT_LT(rel2, 1e-5);
  EXPECT_GT(rel4, 1e-10);
  EXPECT_LT(rel4, 1e-7);
}

TEST(ZonalGravity, Wgs84ZonalsAreTheNormalFieldOfTheDefiningConstants) {
  // The zonals of a level ellipsoid follow from its four defining constants
  // a, f, GM, omega (Heiskanen & Moritz, Physical Geodesy, 1967, eqs. 2-90,
  // 2-92; Moritz, Geodetic Reference System 1980, J. Geodesy 74 (2000)):
  //   J2 = e^2/3 (1 - 2 m e' / (15 q0)),  m = omega^2 a^2 b / GM,
  //   q0 = ((1 + 3/e'^2) atan e' - 3/e') / 2
  //      = sum_k (-1)^(k+1) 2k e'^(2k+1) / ((2k+1)(2k+3))  (no cancellation),
  //   J2n = (-1)^(n+1) 3 e^2n / ((2n+1)(2n+3)) (1 - n + 5 n J2 / e^2).
  // Written here independently of GeographicLib, from TR8350.2's constants.
  const double a = kWgs84A, f = kWgs84F, b = a * (1.0 - f);
  const double e2 = f * (2.0 - f), ep = std::sqrt(e2 / (1.0 - e2));
  double q0 = 0.0;
  for (int k = 1; k <= 30; ++k) {
    q0 += (k % 2 == 1 ? 1.0 : -1.0) * 2.0 * k * std::pow(ep, 2 * k + 1) / ((2.0 * k + 1) * (2.0 * k + 3));
  }
  const double m = kEarthRotationRate * kEarthRotationRate * a * a * b / kWgs84Gm;
  const double j2 = e2 / 3.0 * (1.0 - 2.0 * m * ep / (15.0 * q0));
  const ZonalGravityModel model = Wgs84Zonals(8);
  EXPECT_NEAR(model.j[2], j2, 1e-14 * j2);
  PrintFigure("WGS84 normal J2 (from a, f, GM, omega)", j2);
  for (int n = 2; n <= 4; ++n) {
    const double j2n = (n % 2 == 1 ? 1.0 : -1.0) * 3.0 * std::pow(e2, n) / ((2.0 * n + 1) * (2.0 * n + 3)) *
                       (1.0 - n + 5.0 * n * j2 / e2);
    EXPECT_NEAR(model.j[2 * n], j2n, 1e-12 * std::abs(j2n)) << "J" << 2 * n;
  }
  EXPECT_LT(model.j[4], 0.0);  // J4 of an oblate level ellipsoid is negative
  EXPECT_EQ(model.j[3], 0.0);  // no odd zonals in a normal field
  EXPECT_EQ(model.j[5], 0.0);
  EXPECT_EQ(model.mu_m3ps2, kWgs84Gm);
  EXPECT_EQ(model.radius_m, kWgs84A);
  EXPECT_THROW(Wgs84Zonals(9), std::logic_error);
}

TEST(ZonalGravity, PointMassIsMuOverRSquared) {
  ZonalGravityModel model = Wgs84Zonals(8);
  model.max_degree = 0;
  for (const Eigen::Vector3d& r : GridPoints()) {
    const Eigen::Vector3d g = ZonalGravity(model, r);
    EXPECT_NEAR(g.norm(), kWgs84Gm / r.squaredNorm(), 1e-15 * g.norm());
    EXPECT_NEAR(g.normalized().dot(-r.normalized()), 1.0, 1e-15);  // towards the centre
  }
  // At the equatorial radius: 3.986004418e14 / 6378137^2 = 9.798285 m/s^2.
  EXPECT_NEAR(ZonalGravity(model, Eigen::Vector3d(kWgs84A, 0, 0)).norm(), 9.798285, 1e-6);
  // At GEO the whole zonal field is mu/r^2 to J2 (a/r)^2 ~ 2.5e-5.
  const Eigen::Vector3d geo(42164e3, 0, 0);
  EXPECT_NEAR(NormalGravitation(geo).norm() / (kWgs84Gm / geo.squaredNorm()), 1.0, 5e-5);
}

TEST(ZonalGravity, J2OnlyMatchesTheClosedFormAcceleration) {
  // Closed form of the J2 acceleration (Vallado, 4th ed., eq. 8-30; written
  // here independently of the Legendre recursion):
  //   a_x = -mu x / r^3 [1 - 3/2 J2 (R/r)^2 (5 z^2/r^2 - 1)],  a_y likewise,
  //   a_z = -mu z / r^3 [1 - 3/2 J2 (R/r)^2 (5 z^2/r^2 - 3)].
  const ZonalGravityModel model = Wgs84Zonals(2);
  const double j2 = model.j[2], mu = model.mu_m3ps2, re = model.radius_m;
  double max_rel = 0.0;
  for (const Eigen::Vector3d& r : GridPoints()) {
    const double rn = r.norm(), k = 1.5 * j2 * (re / rn) * (re / rn), zz = r.z() * r.z() / (rn * rn);
    const double c = -mu / (rn * rn * rn);
    const Eigen::Vector3d expected(c * r.x() * (1.0 - k * (5.0 * zz - 1.0)),
                                   c * r.y() * (1.0 - k * (5.0 * zz - 1.0)),
                                   c * r.z() * (1.0 - k * (5.0 * zz - 3.0)));
    const double rel = RelativeError(ZonalGravity(model, r), expected);
    EXPECT_LT(rel, 1e-15 * 4) << r.transpose();  // same maths, different rounding
    max_rel = std::max(max_rel, rel);
  }
  PrintFigure("J2 vs closed form, max relative error", max_rel);
}

TEST(ZonalGravity, OddZonalJ3MatchesTheClosedFormAcceleration) {
  // J3 is not in the normal field but can be set for studies; closed form
  // (Vallado, 4th ed., eq. 8-31) with J3 = -2.53266e-6 (EGM96):
  //   a_x = -5 J3 mu R^3 x / (2 r^7) (3 z - 7 z^3 / r^2),
  //   a_z = -5 J3 mu R^3 / (2 r^7) (6 z^2 - 7 z^4 / r^2 - 3 r^2 / 5).
  ZonalGravityModel model = Wgs84Zonals(3);
  model.j[2] = 0.0;
  model.j[3] = -2.53266e-6;
  ZonalGravityModel point = model;
  point.max_degree = 0;
  const double j3 = model.j[3], mu = model.mu_m3ps2, re = model.radius_m;
  for (const Eigen::Vector3d& r : GridPoints()) {
    const double rn = r.norm(), z = r.z(), r2 = rn * rn;
    const double c = -5.0 * j3 * mu * re * re * re / (2.0 * std::pow(rn, 7));
    const Eigen::Vector3d expected(c * r.x() * (3.0 * z - 7.0 * z * z * z / r2),
                                   c * r.y() * (3.0 * z - 7.0 * z * z * z / r2),
                                   c * (6.0 * z * z - 7.0 * z * z * z * z / r2 - 0.6 * r2));
    const Eigen::Vector3d j3_part = ZonalGravity(model, r) - ZonalGravity(point, r);
    // The J3 part is ~4e-6 of g; compare it to 1e-9 of itself (the point
    // mass cancels to rounding, ~1e-16 g = 1e-10 of the J3 part).
    EXPECT_THAT(j3_part, EigenNear(expected, 1e-9 * expected.norm() + 1e-15)) << r.transpose();
  }
}

// U = mu/r [1 - sum_n J_n (a/r)^n P_n(sin phi')] with the Legendre
// polynomials written out (not the three-term recursion of gravity.h).
double ExplicitPotential(const ZonalGravityModel& m, const Eigen::Vector3d& r) {
  const double rn = r.norm(), x = r.z() / rn, x2 = x * x;
  const double p[9] = {1.0,
                       x,
                       (3 * x2 - 1) / 2,
                       (5 * x2 - 3) * x / 2,
                       (35 * x2 * x2 - 30 * x2 + 3) / 8,
                       (63 * x2 * x2 - 70 * x2 + 15) * x / 8,
                       (231 * x2 * x2 * x2 - 315 * x2 * x2 + 105 * x2 - 5) / 16,
                       (429 * x2 * x2 * x2 - 693 * x2 * x2 + 315 * x2 - 35) * x / 16,
                       (6435 * x2 * x2 * x2 * x2 - 12012 * x2 * x2 * x2 + 6930 * x2 * x2 -
                        1260 * x2 + 35) / 128};
  double sum = 0.0;
  for (int n = 2; n <= m.max_degree; ++n) sum += m.j[n] * std::pow(m.radius_m / rn, n) * p[n];
  return m.mu_m3ps2 / rn * (1.0 - sum);
}

TEST(ZonalGravity, IsTheGradientOfTheExplicitPotentialToDegree8) {
  // All zonals J2..J8 set, odd ones included (EGM96-like magnitudes),
  // exaggerated x1000 above J2 so that each degree matters at 1e-9.
  ZonalGravityModel model = Wgs84Zonals(8);
  const double j[9] = {0, 0, 1.0826e-3, -2.5327e-6, -1.6196e-6, -2.2730e-7, 5.4068e-7, -3.5236e-7, -2.0480e-7};
  for (int n = 3; n <= 8; ++n) model.j[n] = 1000.0 * j[n];
  double max_rel = 0.0;
  for (const Eigen::Vector3d& r : GridPoints()) {
    const auto potential = [&](const Eigen::VectorXd& x) {
      return Eigen::VectorXd::Constant(1, ExplicitPotential(model, x));
    };
    // Step 100 m: truncation ~ (h/r)^4 ~ 1e-19 relative; rounding of U
    // (6e7 m^2/s^2, a few ulp) / 100 m ~ 1e-10 m/s^2 ~ 1e-11 relative.
    const Eigen::Vector3d numeric =
        testutil::NumericJacobian(potential, r, Eigen::VectorXd::Constant(3, 100.0)).transpose();
    const double rel = RelativeError(ZonalGravity(model, r), numeric);
    EXPECT_LT(rel, 1e-9) << r.transpose();
    max_rel = std::max(max_rel, rel);
  }
  PrintFigure("zonal(8) vs numeric gradient of explicit potential, max relative error", max_rel);
}

TEST(NormalGravitation, GivesWgs84NormalGravityAtEquatorAndPole) {
  // NIMA TR8350.2 Table 3.4: normal gravity (gravitation + centrifugal) on
  // the ellipsoid, gamma_e = 9.7803253359 m/s^2, gamma_p = 9.8321849378.
  const Eigen::Vector3d equator(kWgs84A, 0, 0), pole(0, 0, kWgs84B);
  const Eigen::Vector3d centrifugal = kEarthRotationRate * kEarthRotationRate * equator;
  EXPECT_NEAR((NormalGravitation(equator) + centrifugal).norm(), 9.7803253359, 1e-9);
  EXPECT_NEAR(NormalGravitation(pole).norm(), 9.8321849378, 1e-9);
  // Gravity is normal to the ellipsoid: at 45 deg it has no component
  // along the local east/north plane beyond rounding.
  const Geodetic g = GeodeticFromDegrees(45.0, 30.0, 0.0);
  const Eigen::Vector3d r = EcefFromGeodetic(g);
  const Eigen::Vector3d w = EarthRotationVector();
  const Eigen::Vector3d gravity = NormalGravitation(r) - w.cross(w.cross(r));
  const Eigen::Matrix3d enu = EnuFromEcef(g.latitude_rad, g.longitude_rad);
  EXPECT_NEAR((enu * gravity).head<2>().norm(), 0.0, 1e-12);
}

TEST(ZonalGravity, JetValuesEqualDoubleValues) {
  using Jet = ceres::Jet<double, 3>;
  const ZonalGravityModel model = Wgs84Zonals(8);
  double max_rel = 0.0;
  for (const Eigen::Vector3d& r : GridPoints()) {
    const Vector3<Jet> r_jet(Jet(r.x(), 0), Jet(r.y(), 1), Jet(r.z(), 2));
    const Vector3<Jet> g_jet = ZonalGravity(model, r_jet);
    const Eigen::Vector3d g = ZonalGravity(model, r);
    const Eigen::Vector3d g_real(g_jet[0].a, g_jet[1].a, g_jet[2].a);
    // Same formula; a Jet divides as a * (1/b), so the last bits may differ.
    EXPECT_THAT(g_real, EigenNear(g, 1e-14 * g.norm())) << r.transpose();
    max_rel = std::max(max_rel, RelativeError(g_real, g));
  }
  PrintFigure("zonal(8) Jet value vs double, max relative difference", max_rel);
}

TEST(ZonalGravity, JetGradientMatchesNumericDifferencesAndIsLaplaceFree) {
  using Jet = ceres::Jet<double, 3>;
  const ZonalGravityModel model = Wgs84Zonals(8);
  double max_rel = 0.0, max_trace = 0.0, max_asym = 0.0;
  for (const Eigen::Vector3d& r : GridPoints()) {
    const Vector3<Jet> r_jet(Jet(r.x(), 0), Jet(r.y(), 1), Jet(r.z(), 2));
    const Vector3<Jet> g_jet = ZonalGravity(model, r_jet);
    Eigen::Matrix3d jet_gradient;
    for (int i = 0; i < 3; ++i) jet_gradient.row(i) = g_jet[i].v.transpose();
    const auto g = [&](const Eigen::VectorXd& x) -> Eigen::VectorXd {
      return ZonalGravity(model, Eigen::Vector3d(x));
    };
    // Step 1e-5 r (64 m at the surface): truncation ~ (h/r)^4 = 1e-20;
    // rounding ~ 10 ulp(g) / h ~ 1e-16 g / (1e-5 r) against entries ~ 2 g/r,
    // i.e. ~1e-11 relative.
    const Eigen::MatrixXd numeric =
        testutil::NumericJacobian(g, r, Eigen::VectorXd::Constant(3, 1e-5 * r.norm()));
    const double rel = testutil::MaxRelativeError(jet_gradient, numeric);
    EXPECT_LT(rel, 1e-9) << r.transpose();
    max_rel = std::max(max_rel, rel);
    // g = grad U: its Jacobian is the Hessian of U, symmetric, and U is
    // harmonic outside the masses (Laplace), so the trace vanishes.
    const double scale = jet_gradient.cwiseAbs().maxCoeff();
    max_trace = std::max(max_trace, std::abs(jet_gradient.trace()) / scale);
    max_asym = std::max(max_asym, (jet_gradient - jet_gradient.transpose()).cwiseAbs().maxCoeff() / scale);
  }
  EXPECT_LT(max_trace, 1e-13);
  EXPECT_LT(max_asym, 1e-13);
  PrintFigure("zonal(8) Jet gradient vs numeric, max relative error", max_rel);
  PrintFigure("gravity gradient |trace| / max entry", max_trace);
  PrintFigure("gravity gradient asymmetry / max entry", max_asym);
}

TEST(EcefAcceleration, IsTheApparentAccelerationOfAnInertialMotion) {
  // A body in free inertial motion x_eci(t) = x0 + u t (no forces): seen from
  // ECEF its acceleration must be -2 w x v - w x (w x r), which is what
  // EcefAcceleration returns for zero gravitation and zero specific force.
  const Eigen::Vector3d x0(5.19e6, 2.14e5, 3.79e6), u(1200.0, -300.0, 2500.0);
  auto r_ecef = [&](double t) -> Eigen::Vector3d { return EcefFromEciPosition(t, Eigen::Vector3d(x0 + u * t)); };
  for (const double t : {0.0, 100.0, 600.0}) {
    const double h = 0.5;  // [s] second difference: error h^2 w^4 r / 12 ~ 1e-11 m/s^2
    const Eigen::Vector3d v = (r_ecef(t + h) - r_ecef(t - h)) / (2 * h);
    const Eigen::Vector3d a = (r_ecef(t + h) - 2 * r_ecef(t) + r_ecef(t - h)) / (h * h);
    const Eigen::Vector3d v_exact = EcefFromEciVelocity(t, Eigen::Vector3d(x0 + u * t), u);
    const Eigen::Vector3d predicted =
        EcefAcceleration(Eigen::Vector3d::Zero().eval(), Eigen::Vector3d::Zero().eval(), r_ecef(t), v_exact);
    // Rounding of the second difference: 1e-16 * 7e6 m * 4 / 0.25 s^2 ~ 1e-8.
    EXPECT_THAT(a, EigenNear(predicted, 5e-8)) << t;
    EXPECT_THAT(v, EigenNear(v_exact, 1e-6)) << t;
  }
  // Gravitation and the specific force add unchanged.
  const Eigen::Vector3d r(kWgs84A, 0, 0), zero = Eigen::Vector3d::Zero();
  const Eigen::Vector3d g(-9.8, 0, 0), f(0, 0, 20.0);
  EXPECT_THAT(EcefAcceleration(g, f, r, zero),
              EigenNear(Eigen::Vector3d(g + f + Eigen::Vector3d(kEarthRotationRate * kEarthRotationRate * kWgs84A, 0, 0)), 1e-15));
}

}  // namespace
}  // namespace irtrack::sim
