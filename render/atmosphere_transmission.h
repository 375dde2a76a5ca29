// SPDX-License-Identifier: MIT
// In-band atmospheric transmission of the target's radiance on its way up to
// a GEO camera (issue 25: the atmosphere hides the low plume).
//
// Model: one grey absorber (CO2 in the 4.3 um band, band-averaged) whose
// extinction coefficient falls exponentially with height, k(z) = k0
// exp(-z / H). The vertical optical depth from ellipsoid height h to space
// is tau_v(h) = tau0 exp(-h / H) with tau0 = k0 H the zenith optical depth
// from sea level (`zenith_optical_depth`, [1]) and H the absorber scale
// height (`absorber_scale_height_m`, [m]). Along a line of sight that leaves
// the point at elevation e above its local (geodetic) horizon
//     tau(h, e) = tau0 exp(-h / H) AirMass((R + h) / H, e),   T = exp(-tau).
//
// Air mass: the exact path through a spherical shell atmosphere of radius
// r = R + h (R = kAbsorberShellRadiusM) is
//     AirMass = (1 / H) int_0^inf exp(-(r(s) - r) / H) ds,
//     r(s) = sqrt(r^2 + 2 r s sin e + s^2).
// Expanding r(s) - r = s sin e + s^2 cos^2 e / (2 r) to second order in s/r
// makes the integral closed form, with x = r / H and z = sqrt(x / 2) tan e:
//     AirMass(x, e) = sqrt(pi x / 2) / cos e * erfcx(z),  erfcx(z) = exp(z^2) erfc(z),
// the standard closed-form approximation of Chapman's grazing-incidence
// function of an exponential atmosphere (S. Chapman, Proc. Phys. Soc. 43,
// 483, 1931; F. L. Smith and C. Smith, J. Geophys. Res. 77, 3592, 1972;
// Brasseur and Solomon, "Aeronomy of the Middle Atmosphere", ch. 4). It is exactly 1 at the zenith (the expansion is
// exact on a radial path), tends to the plane-parallel 1 / sin e for
// z >> 1 and stays finite at the horizon, sqrt(pi x / 2) (~50 for H = 4 km).
// Against a numerical quadrature of the exact integral its error is below
// 2e-5 for e >= 30 deg and below 6e-4 down to the horizon, for H of 4 to
// 8 km (tests/render/atmosphere_transmission_test.cc). Below the horizon
// (e < 0: the path dips to the tangent radius r cos e and climbs again)
//     tau(h, e) = 2 tau_v(h_t) AirMass(x_t, 0) - tau(h, -e),
// h_t = r cos e - R the tangent height, x_t = (R + h_t) / H.
//
// Validity and simplifications: band-averaged (grey) absorption with
// Beer-Lambert along the path, so the strong-line curve of growth of a real
// band (absorption ~ sqrt(column)) is folded into tau0 and H; no refraction
// (~0.3 mrad of bending at the reference 48 deg, which changes the air mass
// by ~3e-4; ~10 mrad at the horizon from sea level, where this model is
// coarser); no scattering, no path emission (the Earth background of the scenario is
// already the upper-atmosphere CO2 emission seen from space); a spherical
// shell about the local geodetic up, its radius the mean Earth radius. Any
// h >= 0 (below the ellipsoid the formula is extrapolated), any e.
//
// Burn-through: T(h, e) = 1/2 at h_bt = H ln(tau0 AirMass / ln 2). At the
// reference scenario's elevation (48.2 deg from the launch area to both GEO
// satellites, AirMass 1.34), tau0 = 50 and H = 4 km give h_bt = 18.3 km
// (data/scenarios/paper.yaml explains the choice). A source N times
// brighter than the faintest detectable one is seen from the height where
// T = 1 / N, H ln(ln N / ln 2) below h_bt (for the reference plume, N ~ 1e3:
// ~9 km below).
#pragma once

#include <Eigen/Core>

#include <cmath>

#include "render/render_config.h"

namespace irtrack::render {

// Radius of the absorbing shell below the point: the IUGG mean Earth radius
// R1 [m] (H. Moritz, Geodetic Reference System 1980). The local radius of
// curvature differs by < 0.5 %, which changes the air mass near the horizon
// by < 0.25 % and nothing at the zenith.
inline constexpr double kAbsorberShellRadiusM = 6371008.8;

// erfcx(z) = exp(z^2) erfc(z) for z >= 0 (no overflow for large z).
double ScaledErfc(double z);

// AirMass above: the slant over the vertical optical depth from a point at
// x = (R + h) / H [1] toward elevation e, given as sin e (in [-1, 1]).
// Defined for e >= 0; below the horizon see AtmosphereTransmission.
double ChapmanAirMass(double radius_over_scale_height, double sin_elevation);

// The line of sight from one source point: its optical depth there, and at
// points a few kilometres above or below it on the same source (the plume
// samples behind the body), tau(h + dh) = tau(h) exp(-dh / H) with dh the
// offset along the geodetic up of the reference point. The air mass of the
// reference point is kept for those: over dh it changes by ~dh / (R + h) of
// its curvature part (< 1e-6 at the reference elevation), and the curvature
// of the Earth under an 8 km plume moves dh by ~5 m.
class SlantPath {
 public:
  SlantPath() = default;  // no absorption
  SlantPath(double optical_depth, double scale_height_m, const Eigen::Vector3d& up_ecef)
      : optical_depth_(optical_depth), inv_scale_height_per_m_(1.0 / scale_height_m), up_ecef_(up_ecef) {}

  double optical_depth() const { return optical_depth_; }  // [1] at the reference point
  // Geodetic up (unit, ECEF) at the reference point.
  const Eigen::Vector3d& up_ecef() const { return up_ecef_; }
  double Transmission() const { return std::exp(-optical_depth_); }
  // At dh above the reference point (negative: below) [m].
  double TransmissionAt(double height_offset_m) const {
    return std::exp(-optical_depth_ * std::exp(-height_offset_m * inv_scale_height_per_m_));
  }

 private:
  double optical_depth_ = 0.0;
  double inv_scale_height_per_m_ = 0.0;
  Eigen::Vector3d up_ecef_ = Eigen::Vector3d::Zero();
};

class AtmosphereTransmission {
 public:
  explicit AtmosphereTransmission(const AtmosphereConfig& config);

  const AtmosphereConfig& config() const { return config_; }
  // tau(h, e) [1] at ellipsoid height h [m] toward elevation e (sin e), any e.
  double OpticalDepth(double height_m, double sin_elevation) const;
  // T = exp(-tau) [1].
  double Transmission(double height_m, double sin_elevation) const {
    return std::exp(-OpticalDepth(height_m, sin_elevation));
  }
  // The path from a point toward the unit direction `toward_ecef` (e.g. to
  // the satellite), elevation taken against the geodetic up at the point.
  SlantPath PathFrom(const Eigen::Vector3d& position_ecef, const Eigen::Vector3d& toward_ecef) const;

 private:
  AtmosphereConfig config_;
};

}  // namespace irtrack::render
