// SPDX-License-Identifier: MIT
#include "render/atmosphere_transmission.h"

#include <algorithm>
#include <cmath>

#include "core/units.h"
#include "sim/earth.h"

namespace irtrack::render {

namespace {

// Above this argument erfcx is its asymptotic series (Abramowitz and Stegun
// 7.1.23, five terms: the first one left out is < 4e-13 here); below it
// exp(z^2) erfc(z) is computed directly (z^2 <= 625 does not overflow, and
// erfc(25) ~ 1e-273 is still a normal double).
constexpr double kSeriesMinZ = 25.0;

// 1 - w + 3 w^2 - 15 w^3 + 105 w^4 with w = 1 / (2 z^2): z sqrt(pi) erfcx(z).
double ScaledErfcSeries(double w) { return 1.0 - w * (1.0 - 3.0 * w * (1.0 - 5.0 * w * (1.0 - 7.0 * w))); }

}  // namespace

double ScaledErfc(double z) {
  if (z < kSeriesMinZ) return std::exp(z * z) * std::erfc(z);
  return ScaledErfcSeries(0.5 / (z * z)) / (z * std::sqrt(kPi));
}

double ChapmanAirMass(double x, double sin_elevation) {
  const double sin_e = std::clamp(sin_elevation, 0.0, 1.0);
  const double cos_e = std::sqrt(std::max(0.0, 1.0 - sin_e * sin_e));
  // z = sqrt(x / 2) tan e, compared without dividing by cos e (0 at the zenith).
  const double z_cos_e = std::sqrt(0.5 * x) * sin_e;
  if (z_cos_e >= kSeriesMinZ * cos_e) {
    // sqrt(pi x / 2) / cos e * erfcx(z) = S(w) / sin e, w = 1 / (2 z^2)
    // = cos^2 e / (x sin^2 e): exactly 1 at the zenith.
    return ScaledErfcSeries(cos_e * cos_e / (x * sin_e * sin_e)) / sin_e;
  }
  return std::sqrt(0.5 * kPi * x) / cos_e * ScaledErfc(z_cos_e / cos_e);
}

AtmosphereTransmission::AtmosphereTransmission(const AtmosphereConfig& config) : config_(config) {}

double AtmosphereTransmission::OpticalDepth(double height_m, double sin_elevation) const {
  const double tau0 = config_.zenith_optical_depth;
  const double scale_m = config_.absorber_scale_height_m;
  const double radius_m = kAbsorberShellRadiusM + height_m;
  const double up = tau0 * std::exp(-height_m / scale_m) *
                    ChapmanAirMass(radius_m / scale_m, std::abs(sin_elevation));
  if (!(sin_elevation < 0.0)) return up;
  // Below the horizon: down to the tangent point and up again; the way up
  // from the tangent point is twice the horizontal column there minus the
  // part from the tangent point up to this point (the mirror path).
  const double cos_e = std::sqrt(std::max(0.0, 1.0 - sin_elevation * sin_elevation));
  const double tangent_radius_m = radius_m * cos_e;
  const double tangent_height_m = tangent_radius_m - kAbsorberShellRadiusM;
  const double horizontal = tau0 * std::exp(-tangent_height_m / scale_m) *
                            ChapmanAirMass(tangent_radius_m / scale_m, 0.0);
  return std::max(up, 2.0 * horizontal - up);
}

SlantPath AtmosphereTransmission::PathFrom(const Eigen::Vector3d& position_ecef,
                                           const Eigen::Vector3d& toward_ecef) const {
  const sim::Geodetic g = sim::GeodeticFromEcef(position_ecef);
  const double cos_lat = std::cos(g.latitude_rad);
  const Eigen::Vector3d up_ecef(cos_lat * std::cos(g.longitude_rad), cos_lat * std::sin(g.longitude_rad),
                                std::sin(g.latitude_rad));
  const double sin_elevation = std::clamp(up_ecef.dot(toward_ecef), -1.0, 1.0);
  return SlantPath(OpticalDepth(g.height_m, sin_elevation), config_.absorber_scale_height_m, up_ecef);
}

}  // namespace irtrack::render
