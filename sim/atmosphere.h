// SPDX-License-Identifier: MIT
// U.S. Standard Atmosphere, 1976 (NOAA/NASA/USAF, NOAA-S/T 76-1562).
//
// 0-86 km (geometric): the standard's defining equations, exactly: seven
// layers of linear molecular-scale temperature in geopotential altitude
// (r0 = 6356.766 km), hydrostatic pressure with g0, R* = 8.31432 J/(mol K),
// M0 = 28.9644 g/mol, and the tabulated M/M0 ratio for 80-86 km (kinetic
// temperature = molecular temperature x M/M0).
//
// 86-1000 km: the standard's kinetic temperature profile, exactly
// (isothermal 86-91 km, elliptical 91-110 km, linear 110-120 km, exponential
// approach to 1000 K above), and density from a piecewise-exponential fit to
// the 1976 tables, log-linear between its base densities (Vallado,
// "Fundamentals of Astrodynamics and
// Applications", 4th ed., Table 8-4, which is CIRA-72 above 100 km),
// anchored to the standard's 86 km value and log-interpolated to it between
// 86 and 100 km; 0.85x to 1.34x the 1976 tables (5 % low at 100 km, 34 %
// high near 500 km; tests/sim/atmosphere_test.cc), which is inside the
// day-to-day variability of the real thermosphere. Pressure above 86 km is rho R* T / M0 (the mean molecular
// mass falls above 100 km; this matters for nothing irtrack computes:
// drag needs density and, below 86 km, the speed of sound).
// Below 0 km the troposphere layer is extended down to -5 km; above
// 1000 km density decays with the last scale height.
//
// Density is templated so that Ceres can differentiate drag through it.
#pragma once

#include <array>
#include <cmath>

#include "core/scalar.h"

namespace irtrack::sim {

struct AtmosphereState {
  double temperature_k = 0.0;        // kinetic temperature [K]
  double pressure_pa = 0.0;          // [Pa]
  double density_kgpm3 = 0.0;        // [kg/m^3]
  double speed_of_sound_mps = 0.0;   // [m/s]
};

// Full state at geometric altitude z [m] (clamped below at -5 km).
AtmosphereState StandardAtmosphere1976(double altitude_m);

// Geopotential altitude [m'] from geometric altitude [m] (r0 = 6356766 m).
double GeopotentialFromGeometric(double altitude_m);
double GeometricFromGeopotential(double geopotential_m);

namespace atmosphere_internal {

inline constexpr double kR0 = 6356766.0;        // [m] effective Earth radius of the standard
inline constexpr double kG0 = 9.80665;          // [m/s^2]
inline constexpr double kRStar = 8.31432;       // [J/(mol K)] as in the standard
inline constexpr double kM0 = 0.0289644;        // [kg/mol]
inline constexpr double kGmr = kG0 * kM0 / kRStar;  // [K/m] hydrostatic constant (34.1632 K/km)

struct Layer {
  double base_geopotential_m;  // H_b [m']
  double base_temperature_k;   // T_M,b [K]
  double lapse_kpm;            // L_M,b [K/m']
  double base_pressure_pa;     // P_b [Pa]
};

// Table 4 of the standard; base pressures from its equations (tabulated to
// 7 digits in the standard).
inline constexpr std::array<Layer, 8> kLayers = {{
    {0.0, 288.15, -0.0065, 101325.0},
    {11000.0, 216.65, 0.0, 22632.06},
    {20000.0, 216.65, 0.001, 5474.889},
    {32000.0, 228.65, 0.0028, 868.0187},
    {47000.0, 270.65, 0.0, 110.9063},
    {51000.0, 270.65, -0.0028, 66.93887},
    {71000.0, 214.65, -0.002, 3.956420},
    {84852.0, 186.946, 0.0, 0.3733836},
}};

// Density fit above 86 km: base altitude [m], base density [kg/m^3], scale height [m].
struct ExpLayer {
  double base_m;
  double density_kgpm3;
  double scale_height_m;
};
inline constexpr std::array<ExpLayer, 19> kUpper = {{
    {100e3, 5.297e-7, 5877.0},    {110e3, 9.661e-8, 7263.0},   {120e3, 2.438e-8, 9473.0},
    {130e3, 8.484e-9, 12636.0},   {140e3, 3.845e-9, 16149.0},  {150e3, 2.070e-9, 22523.0},
    {180e3, 5.464e-10, 29740.0},  {200e3, 2.789e-10, 37105.0}, {250e3, 7.248e-11, 45546.0},
    {300e3, 2.418e-11, 53628.0},  {350e3, 9.518e-12, 53298.0}, {400e3, 3.725e-12, 58515.0},
    {450e3, 1.585e-12, 60828.0},  {500e3, 6.967e-13, 63822.0}, {600e3, 1.454e-13, 71835.0},
    {700e3, 3.614e-14, 88667.0},  {800e3, 1.170e-14, 124640.0}, {900e3, 5.245e-15, 181050.0},
    {1000e3, 3.019e-15, 268000.0},
}};
inline constexpr int kNumUpper = static_cast<int>(kUpper.size());
inline constexpr double kRho86 = 6.957880e-6;  // [kg/m^3] the standard at 86 km

// M/M0 at 80.0, 80.5, ..., 86.0 km geometric (Table 8 of the standard).
inline constexpr std::array<double, 13> kMolecularRatio = {
    1.000000, 0.999996, 0.999989, 0.999971, 0.999941, 0.999909, 0.999870,
    0.999829, 0.999786, 0.999741, 0.999694, 0.999641, 0.999579};

template <typename T>
T MolecularRatio(const T& z) {
  if (z <= T(80e3)) return T(1.0);
  if (z >= T(86e3)) return T(kMolecularRatio.back());
  const T x = (z - T(80e3)) / T(500.0);
  int i = static_cast<int>(std::floor(ScalarPart(x)));
  if (i > 11) i = 11;
  const T f = x - T(i);
  return T(kMolecularRatio[i]) * (T(1.0) - f) + T(kMolecularRatio[i + 1]) * f;
}

// Kinetic temperature above 86 km (section 1.2.2 of the standard).
template <typename T>
T UpperTemperature(const T& z) {
  using std::exp;
  using std::sqrt;
  if (z <= T(91e3)) return T(186.8673);
  if (z <= T(110e3)) {  // elliptical segment
    const T x = (z - T(91e3)) / T(-19942.9);
    return T(263.1905) - T(76.3232) * sqrt(T(1.0) - x * x);
  }
  if (z <= T(120e3)) return T(240.0) + T(0.012) * (z - T(110e3));
  const T xi = (z - T(120e3)) * T(kR0 + 120e3) / (T(kR0) + z);
  return T(1000.0) - T(640.0) * exp(T(-0.01875e-3) * xi);
}

// Density [kg/m^3] above 86 km: log-linear between the tabulated base
// densities (the table's own scale heights would leave ~0.2-2 % jumps at
// the layer bases, which an integrator and its derivatives should not see),
// and the last scale height above the last base.
template <typename T>
T UpperDensity(const T& z) {
  using std::exp;
  using std::log;
  if (z < T(kUpper[0].base_m)) {
    // Log-linear between the standard's 86 km value and the 100 km base.
    const T f = (z - T(86e3)) / T(kUpper[0].base_m - 86e3);
    return exp(T(std::log(kRho86)) * (T(1.0) - f) + T(std::log(kUpper[0].density_kgpm3)) * f);
  }
  int i = 0;
  while (i + 1 < kNumUpper && z >= T(kUpper[i + 1].base_m)) ++i;
  if (i + 1 == kNumUpper) {
    return T(kUpper[i].density_kgpm3) * exp(-(z - T(kUpper[i].base_m)) / T(kUpper[i].scale_height_m));
  }
  const T f = (z - T(kUpper[i].base_m)) / T(kUpper[i + 1].base_m - kUpper[i].base_m);
  return exp(T(std::log(kUpper[i].density_kgpm3)) * (T(1.0) - f) +
             T(std::log(kUpper[i + 1].density_kgpm3)) * f);
}

}  // namespace atmosphere_internal

// Temperature [K], pressure [Pa] and density [kg/m^3] at geometric altitude
// z [m]; any scalar type (double or ceres::Jet).
template <typename T>
void Us1976(const T& altitude_m, T* temperature_k, T* pressure_pa, T* density_kgpm3) {
  using namespace atmosphere_internal;
  using std::exp;
  using std::pow;
  const T z = altitude_m < T(-5000.0) ? T(-5000.0) : altitude_m;
  if (z < T(86e3)) {
    const T h = T(kR0) * z / (T(kR0) + z);  // geopotential altitude
    int i = 0;
    while (i + 1 < static_cast<int>(kLayers.size()) && h >= T(kLayers[i + 1].base_geopotential_m)) {
      ++i;
    }
    const Layer& layer = kLayers[i];
    const T dh = h - T(layer.base_geopotential_m);
    const T tm = T(layer.base_temperature_k) + T(layer.lapse_kpm) * dh;  // molecular temperature
    T p;
    if (layer.lapse_kpm == 0.0) {
      p = T(layer.base_pressure_pa) * exp(T(-kGmr) * dh / T(layer.base_temperature_k));
    } else {
      p = T(layer.base_pressure_pa) *
          pow(T(layer.base_temperature_k) / tm, T(kGmr / layer.lapse_kpm));
    }
    *pressure_pa = p;
    *density_kgpm3 = p * T(kM0 / kRStar) / tm;
    *temperature_k = tm * MolecularRatio(z);
    return;
  }
  *temperature_k = UpperTemperature(z);
  *density_kgpm3 = UpperDensity(z);
  *pressure_pa = *density_kgpm3 * T(kRStar / kM0) * *temperature_k;
}

// Speed of sound [m/s], a = sqrt(gamma R* T_M / M0) (eq. 50 of the standard),
// T_M = T M0/M the molecular-scale temperature; above 86 km M is held at M0.
template <typename T>
T SpeedOfSound1976(const T& altitude_m, const T& temperature_k) {
  using std::sqrt;
  constexpr double kGamma = 1.40;
  return sqrt(T(kGamma * atmosphere_internal::kRStar / atmosphere_internal::kM0) * temperature_k /
              atmosphere_internal::MolecularRatio(altitude_m));
}

template <typename T>
T Density1976(const T& altitude_m) {
  T temperature, pressure, density;
  Us1976(altitude_m, &temperature, &pressure, &density);
  return density;
}


}  // namespace irtrack::sim
