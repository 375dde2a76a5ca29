// SPDX-License-Identifier: MIT
// Unit conversions and physical constants. Everything inside irtrack is SI
// (m, s, rad, kg); degrees and km appear only at the edges (YAML, reports)
// and are converted here.
#pragma once

#include <numbers>

namespace irtrack {

inline constexpr double kPi = std::numbers::pi;
inline constexpr double kDegToRad = kPi / 180.0;
inline constexpr double kRadToDeg = 180.0 / kPi;

inline constexpr double DegToRad(double deg) { return deg * kDegToRad; }
inline constexpr double RadToDeg(double rad) { return rad * kRadToDeg; }

inline constexpr double kSpeedOfLight = 299792458.0;  // [m/s], exact (SI)
inline constexpr double kStandardGravity = 9.80665;   // [m/s^2], g0 (CGPM 1901)
inline constexpr double kPlanck = 6.62607015e-34;      // [J s], exact (SI)
inline constexpr double kBoltzmann = 1.380649e-23;     // [J/K], exact (SI)

}  // namespace irtrack
