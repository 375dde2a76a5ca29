// SPDX-License-Identifier: MIT
#include "render/atmosphere_transmission.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/units.h"
#include "sim/earth.h"

namespace irtrack::render {
namespace {

AtmosphereTransmission Co2(double tau0 = 50.0, double scale_height_m = 4000.0) {
  return AtmosphereTransmission(AtmosphereConfig{tau0, scale_height_m});
}

// The exact air mass of a spherically stratified exponential atmosphere,
// (1 / H) int_0^inf exp(-(r(s) - r) / H) ds along the straight path from
// radius r at elevation e (any sign), by composite Simpson with steps of
// H / 200 until the integrand is below 1e-22 of its start (beyond the
// tangent point when e < 0).
double ExactAirMass(double height_m, double elevation_rad, double scale_height_m) {
  const double r = kAbsorberShellRadiusM + height_m;
  const double sin_e = std::sin(elevation_rad);
  auto f = [&](double s) {
    const double q = 2.0 * r * s * sin_e + s * s;  // r(s)^2 - r^2
    return std::exp(-q / (std::sqrt(r * r + q) + r) / scale_height_m);
  };
  const double ds = scale_height_m / 200.0;
  // Past the tangent point (s_t = -r sin e) the integrand falls monotonically.
  const double s_tangent = std::max(0.0, -r * sin_e);
  double sum = 0.0;
  for (double s = 0.0;; s += 2.0 * ds) {
    const double a = f(s), b = f(s + ds), c = f(s + 2.0 * ds);
    sum += ds / 3.0 * (a + 4.0 * b + c);
    if (s > s_tangent && c < 1e-22) break;
  }
  return sum / scale_height_m;
}

TEST(ChapmanAirMass, OneAtTheZenith) {
  for (const double x : {100.0, 850.0, 1600.0, 1e5}) EXPECT_EQ(ChapmanAirMass(x, 1.0), 1.0) << x;
}

// Against the quadrature of the exact path: the second-order expansion of
// r(s) leaves < 2e-5 above 30 deg and < 6e-4 down to the horizon (measured:
// 1.4e-6 at 47 deg, 2.7e-4 at 0.5 deg for H = 4 km; 1.2e-5 at 30 deg,
// 5.1e-4 at 1 deg for H = 7.5 km; the quadrature itself is good to ~1e-9).
TEST(ChapmanAirMass, MatchesTheExactSphericalPath) {
  for (const double scale_height_m : {4000.0, 7500.0}) {
    for (const double height_m : {0.0, 15000.0, 60000.0}) {
      const double x = (kAbsorberShellRadiusM + height_m) / scale_height_m;
      for (const double elevation_deg : {90.0, 75.0, 47.0, 30.0, 10.0, 3.0, 1.0, 0.3, 0.0}) {
        const double e = DegToRad(elevation_deg);
        const double exact = ExactAirMass(height_m, e, scale_height_m);
        const double tol = elevation_deg >= 30.0 ? 2e-5 : 6e-4;
        EXPECT_NEAR(ChapmanAirMass(x, std::sin(e)) / exact, 1.0, tol)
            << "H " << scale_height_m << " h " << height_m << " e " << elevation_deg;
      }
      // High elevation: the plane-parallel 1 / sin e with its first
      // curvature term, (1 - cot^2 e / x) / sin e.
      const double sin_60 = std::sin(DegToRad(60.0));
      EXPECT_NEAR(ChapmanAirMass(x, sin_60), (1.0 - 1.0 / (3.0 * x)) / sin_60, 1e-6);
    }
  }
}

// Below the horizon the path dips to its tangent point and climbs again.
TEST(AtmosphereTransmission, BelowTheHorizonMatchesTheExactPath) {
  const AtmosphereTransmission atm = Co2();
  for (const double height_m : {30000.0, 80000.0}) {
    for (const double elevation_deg : {-0.5, -2.0, -5.0}) {
      const double e = DegToRad(elevation_deg);
      const double exact = 50.0 * std::exp(-height_m / 4000.0) * ExactAirMass(height_m, e, 4000.0);
      EXPECT_NEAR(atm.OpticalDepth(height_m, std::sin(e)) / exact, 1.0, 1e-3)
          << height_m << " " << elevation_deg;
    }
    // Continuous through the horizon.
    EXPECT_NEAR(atm.OpticalDepth(height_m, -1e-9) / atm.OpticalDepth(height_m, 1e-9), 1.0, 1e-6);
  }
}

// At the zenith the transmission is that of the vertical column,
// exp(-tau0 exp(-h / H)).
TEST(AtmosphereTransmission, ZenithIsTheVerticalColumn) {
  for (const double tau0 : {0.0, 5.0, 50.0, 200.0}) {
    for (const double scale_height_m : {4000.0, 7500.0}) {
      const AtmosphereTransmission atm = Co2(tau0, scale_height_m);
      for (const double h : {0.0, 5000.0, 18400.0, 40000.0, 200000.0}) {
        const double expected = std::exp(-tau0 * std::exp(-h / scale_height_m));
        EXPECT_NEAR(atm.Transmission(h, 1.0), expected, 1e-15 * expected) << tau0 << " " << h;
      }
    }
  }
  // No absorber: transmission exactly 1.
  EXPECT_EQ(Co2(0.0).Transmission(0.0, 0.0), 1.0);
}

// Strictly in the optical depth (the transmission underflows to 0 low down
// near the horizon and rounds to 1 high up), never the wrong way in T.
TEST(AtmosphereTransmission, DecreasesTowardTheHorizonIncreasesWithHeight) {
  const AtmosphereTransmission atm = Co2();
  for (const double h : {0.0, 5000.0, 15000.0, 25000.0, 40000.0, 100000.0}) {
    double tau_before = -1.0, t_before = 2.0;
    for (double elevation_deg = 90.0; elevation_deg >= -10.0; elevation_deg -= 0.25) {
      const double sin_e = std::sin(DegToRad(elevation_deg));
      const double tau = atm.OpticalDepth(h, sin_e), t = atm.Transmission(h, sin_e);
      EXPECT_GT(tau, tau_before) << h << " m, " << elevation_deg << " deg";
      EXPECT_LE(t, t_before) << h << " m, " << elevation_deg << " deg";
      tau_before = tau;
      t_before = t;
    }
  }
  for (const double elevation_deg : {90.0, 47.0, 10.0, 1.0, 0.0, -3.0}) {
    const double sin_e = std::sin(DegToRad(elevation_deg));
    double tau_before = 1e300, t_before = -1.0;
    for (double h = 0.0; h <= 100000.0; h += 250.0) {
      const double tau = atm.OpticalDepth(h, sin_e), t = atm.Transmission(h, sin_e);
      EXPECT_LT(tau, tau_before) << elevation_deg << " deg, " << h << " m";
      EXPECT_GE(t, t_before) << elevation_deg << " deg, " << h << " m";
      tau_before = tau;
      t_before = t;
    }
    EXPECT_GT(atm.Transmission(100000.0, sin_e), 0.99);
  }
}

// The header's burn-through: T = 1/2 at h_bt = H ln(tau0 AirMass / ln 2),
// 18.3 km for tau0 = 50, H = 4 km at 48.2 deg (the reference views).
TEST(AtmosphereTransmission, BurnThroughAltitude) {
  const AtmosphereTransmission atm = Co2();
  const double sin_e = std::sin(DegToRad(48.2));
  const double air_mass = ChapmanAirMass((kAbsorberShellRadiusM + 18300.0) / 4000.0, sin_e);
  const double h_bt = 4000.0 * std::log(50.0 * air_mass / std::log(2.0));
  EXPECT_NEAR(h_bt, 18300.0, 50.0);
  EXPECT_NEAR(atm.Transmission(h_bt, sin_e), 0.5, 1e-6);
}

// PathFrom: the elevation against the geodetic up, and points above and
// below the reference point through dh along that up.
TEST(SlantPath, ElevationFromTheGeodeticUpAndHeightOffsets) {
  const AtmosphereTransmission atm = Co2();
  const sim::Geodetic g = sim::GeodeticFromDegrees(36.0, 2.0, 15000.0);
  const Eigen::Vector3d p = sim::EcefFromGeodetic(g);
  const Eigen::Matrix3d enu_from_ecef = sim::EnuFromEcef(g.latitude_rad, g.longitude_rad);
  const double e = DegToRad(47.0), az = DegToRad(190.0);
  const Eigen::Vector3d toward_enu(std::cos(e) * std::sin(az), std::cos(e) * std::cos(az), std::sin(e));
  const SlantPath path = atm.PathFrom(p, enu_from_ecef.transpose() * toward_enu);
  EXPECT_NEAR(path.optical_depth(), atm.OpticalDepth(15000.0, std::sin(e)), 1e-9 * path.optical_depth());
  EXPECT_NEAR((path.up_ecef() - enu_from_ecef.row(2).transpose()).norm(), 0.0, 1e-12);
  for (const double dh : {-6000.0, -2000.0, 0.0, 3000.0}) {
    EXPECT_NEAR(path.TransmissionAt(dh), atm.Transmission(15000.0 + dh, std::sin(e)), 1e-5) << dh;
  }
  EXPECT_EQ(SlantPath().Transmission(), 1.0);
  EXPECT_EQ(SlantPath().TransmissionAt(-5000.0), 1.0);
}

TEST(ScaledErfc, BothBranchesAgreeWithErfc) {
  for (const double z : {0.0, 0.5, 3.0, 10.0, 24.9}) {
    EXPECT_NEAR(ScaledErfc(z), std::exp(z * z) * std::erfc(z), 1e-14 * ScaledErfc(z)) << z;
  }
  // The asymptotic series beyond the switch at z = 25 (still in range of
  // the direct form up to z ~ 26.5).
  for (const double z : {25.0, 25.5, 26.0}) {
    EXPECT_NEAR(ScaledErfc(z), std::exp(z * z) * std::erfc(z), 1e-12 * ScaledErfc(z)) << z;
  }
  const double w = 0.5e-6;  // 1 / (2 z^2) at z = 1000
  EXPECT_NEAR(ScaledErfc(1e3), (1.0 - w + 3.0 * w * w) / (1e3 * std::sqrt(kPi)), 1e-19);
}

}  // namespace
}  // namespace irtrack::render
