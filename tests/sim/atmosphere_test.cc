// SPDX-License-Identifier: MIT
// U.S. Standard Atmosphere 1976 against the published tables, density
// monotonic and continuous, speed of sound, and the Jet path.
//
// Reference: U.S. Standard Atmosphere, 1976, NOAA-S/T 76-1562 (NOAA, NASA,
// USAF, Washington DC, Oct. 1976). Table 4 gives the layer bases in
// geopotential altitude H with their molecular-scale temperature T_M,b and
// the base pressures P_b; Table I (part 1, geometric altitude Z) the
// tabulated T, P, rho at other heights; section 1.2.2 the kinetic
// temperature above 86 km.
#include "sim/atmosphere.h"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <cmath>

#include "tests/testutil/numeric_diff.h"

namespace irtrack::sim {
namespace {

using testutil::PrintFigure;

struct Reference {
  double altitude_m;       // geometric
  double temperature_k;    // kinetic T (= T_M below 80 km)
  double pressure_pa;
  double density_kgpm3;
};

double Rel(double a, double b) { return std::abs(a - b) / std::abs(b); }

void ExpectMatches(const Reference& ref, double tolerance, double* max_error) {
  const AtmosphereState s = StandardAtmosphere1976(ref.altitude_m);
  const double et = Rel(s.temperature_k, ref.temperature_k);
  const double ep = Rel(s.pressure_pa, ref.pressure_pa);
  const double er = Rel(s.density_kgpm3, ref.density_kgpm3);
  EXPECT_LT(et, tolerance) << "T at " << ref.altitude_m << " m: " << s.temperature_k;
  EXPECT_LT(ep, tolerance) << "p at " << ref.altitude_m << " m: " << s.pressure_pa;
  EXPECT_LT(er, tolerance) << "rho at " << ref.altitude_m << " m: " << s.density_kgpm3;
  *max_error = std::max({*max_error, et, ep, er});
}

TEST(StandardAtmosphere1976, LayerBasesMatchTable4) {
  // Table 4 of the standard: bases at geopotential H = 0, 11, 20, 32, 47,
  // 51, 71 km', T_M,b and P_b as printed; densities rho_b from Table I at
  // those geopotential altitudes (rho = P M0 / (R* T_M)). Below 80 km the
  // kinetic and molecular-scale temperatures coincide (M = M0).
  const Reference bases[] = {
      {GeometricFromGeopotential(0.0), 288.15, 101325.0, 1.2250},
      {GeometricFromGeopotential(11e3), 216.65, 22632.06, 0.36392},
      {GeometricFromGeopotential(20e3), 216.65, 5474.889, 0.088035},
      {GeometricFromGeopotential(32e3), 228.65, 868.0187, 0.013225},
      {GeometricFromGeopotential(47e3), 270.65, 110.9063, 0.0014275},
      {GeometricFromGeopotential(51e3), 270.65, 66.93887, 0.00086160},
      {GeometricFromGeopotential(71e3), 214.65, 3.956420, 6.4211e-5},
      // 86 km geometric (84.852 km'): kinetic T = T_M M/M0 = 186.946 x
      // 0.999579 = 186.87 K (Table I), p = 0.37338 Pa, rho = 6.958e-6.
      {86e3, 186.87, 0.37338, 6.958e-6},
  };
  double max_error = 0.0;
  for (const Reference& ref : bases) ExpectMatches(ref, 1e-3, &max_error);  // 0.1 %
  PrintFigure("US76 layer bases (0..86 km), max relative error in T, p, rho", max_error);
}

TEST(StandardAtmosphere1976, InteriorPointsMatchTableI) {
  // Table I (geometric altitude), points inside the layers, where the
  // hydrostatic integration (not only the base values) is exercised.
  const Reference points[] = {
      {5e3, 255.676, 54048.0, 0.73643},      {25e3, 221.552, 2549.2, 0.040084},
      {40e3, 250.35, 287.14, 3.9957e-3},     {60e3, 247.02, 21.958, 3.0968e-4},
      {80e3, 198.64, 1.0524, 1.8458e-5},
  };
  double max_error = 0.0;
  for (const Reference& ref : points) ExpectMatches(ref, 1e-3, &max_error);
  PrintFigure("US76 interior points (5..80 km), max relative error in T, p, rho", max_error);
}

TEST(StandardAtmosphere1976, KineticTemperatureAbove86KmMatchesTableI) {
  // Section 1.2.2 profile: isothermal to 91 km, elliptical to 110 km,
  // linear to 120 km, exponential towards T_inf = 1000 K (Table I values).
  const double z_km[] = {86, 91, 100, 110, 120, 150, 200, 300, 500, 1000};
  const double t_k[] = {186.87, 186.87, 195.08, 240.00, 360.00, 634.39, 854.56, 976.01, 999.24, 1000.0};
  double max_error = 0.0;
  for (size_t i = 0; i < std::size(z_km); ++i) {
    const double t = StandardAtmosphere1976(z_km[i] * 1e3).temperature_k;
    EXPECT_NEAR(t, t_k[i], 0.01) << z_km[i] << " km";  // Table I prints 0.01 K
    max_error = std::max(max_error, std::abs(t - t_k[i]));
  }
  PrintFigure("US76 kinetic temperature 86..1000 km, max error", max_error, "K");
}

TEST(StandardAtmosphere1976, UpperDensityIsWithinItsDocumentedBandOfTableI) {
  // Above 86 km the density is a piecewise-exponential fit (Vallado, Table
  // 8-4, itself CIRA-72 above 100 km), not the 1976 values: compared to
  // Table I it is 5 % low at 100 km and up to ~34 % high near 500 km. For
  // irtrack this is immaterial (drag above 100 km is < 1e-4 m/s^2 for the
  // paper's vehicle) but the band is asserted so that a broken table shows.
  const double z_km[] = {90, 100, 110, 120, 150, 200, 300, 400, 500, 600, 700, 800, 900, 1000};
  const double rho[] = {3.416e-6,  5.604e-7,  9.708e-8,  2.222e-8,  2.076e-9,  2.541e-10, 1.916e-11,
                        2.803e-12, 5.215e-13, 1.137e-13, 3.070e-14, 1.136e-14, 5.759e-15, 3.561e-15};
  double min_ratio = 10.0, max_ratio = 0.0;
  for (size_t i = 0; i < std::size(z_km); ++i) {
    const double ratio = StandardAtmosphere1976(z_km[i] * 1e3).density_kgpm3 / rho[i];
    EXPECT_GT(ratio, 0.80) << z_km[i] << " km";
    EXPECT_LT(ratio, 1.40) << z_km[i] << " km";
    min_ratio = std::min(min_ratio, ratio);
    max_ratio = std::max(max_ratio, ratio);
  }
  PrintFigure("upper density / US76 Table I, min ratio (90..1000 km)", min_ratio);
  PrintFigure("upper density / US76 Table I, max ratio (90..1000 km)", max_ratio);
}

TEST(StandardAtmosphere1976, SpeedOfSoundAtSeaLevel) {
  // Table I: C_s = 340.294 m/s at 0 km; 295.07 m/s at 11 km' (216.65 K).
  EXPECT_NEAR(StandardAtmosphere1976(0.0).speed_of_sound_mps, 340.294, 1e-3);
  EXPECT_NEAR(StandardAtmosphere1976(GeometricFromGeopotential(11e3)).speed_of_sound_mps, 295.07, 0.01);
}

TEST(StandardAtmosphere1976, DensityFallsMonotonicallyTo1000Km) {
  double previous = StandardAtmosphere1976(-5e3).density_kgpm3;
  int checked = 0;
  for (double z = -5e3 + 50.0; z <= 1000e3; z += 50.0) {
    const double rho = StandardAtmosphere1976(z).density_kgpm3;
    ASSERT_LT(rho, previous) << "at " << z << " m";
    ASSERT_GT(rho, 0.0);
    previous = rho;
    ++checked;
  }
  EXPECT_GT(checked, 20000);
}

TEST(StandardAtmosphere1976, ContinuousAcrossLayerBasesAnd86Km) {
  std::vector<double> joints;
  for (const double h : {11e3, 20e3, 32e3, 47e3, 51e3, 71e3, 84852.0}) joints.push_back(GeometricFromGeopotential(h));
  for (const double z : {80e3, 86e3, 91e3, 110e3, 120e3}) joints.push_back(z);
  for (const auto& layer : atmosphere_internal::kUpper) joints.push_back(layer.base_m);
  double max_rho = 0.0, max_t = 0.0, max_p = 0.0, worst_z = 0.0;
  for (const double z : joints) {
    const double eps = 1e-6 * std::max(1.0, z * 1e-3);  // [m] far below any physical gradient
    const AtmosphereState below = StandardAtmosphere1976(z - eps);
    const AtmosphereState above = StandardAtmosphere1976(z + eps);
    const double jump_rho = Rel(above.density_kgpm3, below.density_kgpm3);
    EXPECT_LT(jump_rho, 5e-3) << "density jump at " << z << " m";
    EXPECT_LT(Rel(above.temperature_k, below.temperature_k), 5e-3) << "temperature jump at " << z << " m";
    EXPECT_LT(Rel(above.pressure_pa, below.pressure_pa), 5e-3) << "pressure jump at " << z << " m";
    if (jump_rho > max_rho) worst_z = z;
    max_rho = std::max(max_rho, jump_rho);
    max_t = std::max(max_t, Rel(above.temperature_k, below.temperature_k));
    max_p = std::max(max_p, Rel(above.pressure_pa, below.pressure_pa));
  }
  PrintFigure("largest density jump at a layer joint (0..1000 km)", max_rho);
  PrintFigure("  ... at altitude", worst_z, "m");
  PrintFigure("largest temperature jump at a layer joint", max_t);
  PrintFigure("largest pressure jump at a layer joint", max_p);
  // Below 86 km the layers share their base values exactly (the standard's
  // equations): the jump there must be rounding only.
  for (size_t i = 0; i < 7; ++i) {
    const double z = joints[i];
    EXPECT_LT(Rel(StandardAtmosphere1976(z + 1e-6).density_kgpm3, StandardAtmosphere1976(z - 1e-6).density_kgpm3), 1e-6)
        << z;
  }
}

TEST(StandardAtmosphere1976, GeopotentialConversionsRoundTrip) {
  EXPECT_NEAR(GeopotentialFromGeometric(86e3), 84852.05, 0.01);  // Table 4 note
  for (double z = -5e3; z <= 1000e3; z += 12345.0) {
    EXPECT_NEAR(GeometricFromGeopotential(GeopotentialFromGeometric(z)), z, 1e-9);
  }
}

TEST(StandardAtmosphere1976, BelowMinusFiveKmIsClamped) {
  EXPECT_EQ(StandardAtmosphere1976(-6e3).density_kgpm3, StandardAtmosphere1976(-5e3).density_kgpm3);
}

TEST(Us1976, JetMatchesDoubleAndNumericDerivative) {
  using Jet = ceres::Jet<double, 1>;
  double max_rel = 0.0, max_value = 0.0;
  // Away from layer joints, where the derivative is discontinuous.
  for (const double z : {1e3, 15e3, 25e3, 40e3, 49e3, 60e3, 78e3, 83e3, 90e3, 105e3, 115e3, 320e3, 950e3}) {
    Jet t, p, rho;
    Us1976(Jet(z, 0), &t, &p, &rho);
    double td, pd, rhod;
    Us1976(z, &td, &pd, &rhod);
    // Same formulas; Jet pow/division round differently in the last bits.
    EXPECT_LT(Rel(rho.a, rhod), 1e-14) << z;
    EXPECT_LT(Rel(t.a, td), 1e-14) << z;
    EXPECT_LT(Rel(p.a, pd), 1e-14) << z;
    max_value = std::max({max_value, Rel(rho.a, rhod), Rel(t.a, td), Rel(p.a, pd)});
    const auto f = [](const Eigen::VectorXd& x) { return Eigen::VectorXd::Constant(1, Density1976(x[0])); };
    // 1 m step against scale heights >= 5 km: truncation (1/5000)^4 ~ 1e-15.
    const double numeric =
        testutil::NumericJacobian(f, Eigen::VectorXd::Constant(1, z), Eigen::VectorXd::Constant(1, 1.0))(0, 0);
    const double rel = Rel(rho.v[0], numeric);
    EXPECT_LT(rel, 1e-7) << z;
    max_rel = std::max(max_rel, rel);
    const Jet a = SpeedOfSound1976(Jet(z, 0), t);
    EXPECT_LT(Rel(a.a, SpeedOfSound1976(z, td)), 1e-14);
  }
  PrintFigure("US76 Jet value vs double, max relative difference", max_value);
  PrintFigure("density Jet derivative vs numeric, max relative error", max_rel);
}

}  // namespace
}  // namespace irtrack::sim
