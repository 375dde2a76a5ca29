// SPDX-License-Identifier: MIT
#include "render/fits_wcs.h"

#include <erfa.h>

#include <Eigen/Dense>
#include <cmath>

#include "core/error.h"
#include "core/units.h"
#include "sim/frames.h"

namespace irtrack::render {

namespace {

constexpr double kUnixEpochJd = 2440587.5;  // JD of 1970-01-01T00:00:00

// Tangent-plane basis at a unit direction: east (increasing RA), north.
void TangentBasis(const Eigen::Vector3d& d0, double* ra, double* dec, Eigen::Vector3d* east,
                  Eigen::Vector3d* north) {
  *ra = std::atan2(d0.y(), d0.x());
  *dec = std::asin(std::clamp(d0.z(), -1.0, 1.0));
  *east = Eigen::Vector3d(-std::sin(*ra), std::cos(*ra), 0.0);
  *north = Eigen::Vector3d(-std::sin(*dec) * std::cos(*ra), -std::sin(*dec) * std::sin(*ra), std::cos(*dec));
}

}  // namespace

Eigen::Matrix3d GcrsFromItrs(const UtcTime& utc) {
  // UTC as a two-part quasi Julian Date (no leap second within the day).
  const double days = std::floor(static_cast<double>(utc.seconds) / 86400.0);
  const double utc1 = kUnixEpochJd + days;
  const double utc2 = (static_cast<double>(utc.seconds) - days * 86400.0 + utc.fraction) / 86400.0;
  double tai1 = 0.0, tai2 = 0.0, tt1 = 0.0, tt2 = 0.0;
  // Status 1 is "dubious year": past ERFA's leap-second table, its last value is used.
  const int status = eraUtctai(utc1, utc2, &tai1, &tai2);
  if (status < 0) throw RuntimeFailure("ERFA: no TAI for UTC " + utc.Iso(3) + " (status " + std::to_string(status) + ")");
  eraTaitt(tai1, tai2, &tt1, &tt2);
  double rc2t[3][3];
  eraC2t06a(tt1, tt2, utc1, utc2, /*xp=*/0.0, /*yp=*/0.0, rc2t);  // UT1 = UTC
  Eigen::Matrix3d itrs_from_gcrs;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) itrs_from_gcrs(i, j) = rc2t[i][j];
  }
  return itrs_from_gcrs.transpose();
}

Eigen::Vector3d CelestialDirection(const sim::SatelliteCamera& camera, const Eigen::Matrix3d& gcrs_from_itrs,
                                   const Eigen::Vector2d& pixel) {
  const Eigen::Vector3d apparent = camera.DirectionFromPixel(pixel);
  // The inverse of sim/line_of_sight.h's first-order aberration.
  const Eigen::Vector3d beta = camera.InertialVelocityEcef() / kSpeedOfLight;
  return gcrs_from_itrs * (apparent - beta).normalized();
}

TanWcs FitTanWcs(const sim::SatelliteCamera& camera, const UtcTime& utc) {
  IRTRACK_CHECK(camera.width_px > 0 && camera.height_px > 0) << "camera " << camera.id;
  const Eigen::Matrix3d r = GcrsFromItrs(utc);
  TanWcs wcs;
  const Eigen::Vector2d centre(camera.intrinsics[2], camera.intrinsics[3]);
  wcs.crpix1 = centre.x() + 1.0;
  wcs.crpix2 = centre.y() + 1.0;
  const Eigen::Vector3d d0 = CelestialDirection(camera, r, centre);
  double ra = 0.0, dec = 0.0;
  Eigen::Vector3d east, north;
  TangentBasis(d0, &ra, &dec, &east, &north);
  wcs.crval1_deg = std::fmod(RadToDeg(ra) + 360.0, 360.0);
  wcs.crval2_deg = RadToDeg(dec);
  // Standard (gnomonic) coordinates of an 11 x 11 grid over the frame, in
  // degrees, against the pixel offsets from the reference point.
  constexpr int kGrid = 11;
  Eigen::Matrix<double, kGrid * kGrid, 2> offsets, world;
  int n = 0;
  for (int i = 0; i < kGrid; ++i) {
    for (int j = 0; j < kGrid; ++j, ++n) {
      const Eigen::Vector2d p(-0.5 + camera.width_px * i / (kGrid - 1.0), -0.5 + camera.height_px * j / (kGrid - 1.0));
      const Eigen::Vector3d d = CelestialDirection(camera, r, p);
      const double z = d.dot(d0);
      offsets.row(n) = (p - centre).transpose();
      world.row(n) << RadToDeg(d.dot(east) / z), RadToDeg(d.dot(north) / z);
    }
  }
  // world = offsets * CD^T, least squares.
  const Eigen::Matrix2d cd_t = offsets.colPivHouseholderQr().solve(world);
  wcs.cd_deg = cd_t.transpose();
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector2d p = offsets.row(k).transpose() + centre;
    const Eigen::Vector3d fit = TanDirection(wcs, p.x() + 1.0, p.y() + 1.0);
    const Eigen::Vector3d truth = CelestialDirection(camera, r, p);
    // Angle to pixels with the camera's focal length.
    const double angle = std::atan2(fit.cross(truth).norm(), fit.dot(truth));
    wcs.max_residual_px = std::max(wcs.max_residual_px, angle * std::sqrt(camera.intrinsics[0] * camera.intrinsics[1]));
  }
  return wcs;
}

Eigen::Vector3d TanDirection(const TanWcs& wcs, double x_fits, double y_fits) {
  const Eigen::Vector2d xy = wcs.cd_deg * Eigen::Vector2d(x_fits - wcs.crpix1, y_fits - wcs.crpix2);
  const double ra0 = DegToRad(wcs.crval1_deg), dec0 = DegToRad(wcs.crval2_deg);
  const Eigen::Vector3d d0(std::cos(dec0) * std::cos(ra0), std::cos(dec0) * std::sin(ra0), std::sin(dec0));
  double ra = 0.0, dec = 0.0;
  Eigen::Vector3d east, north;
  TangentBasis(d0, &ra, &dec, &east, &north);
  return (d0 + DegToRad(xy.x()) * east + DegToRad(xy.y()) * north).normalized();
}

}  // namespace irtrack::render
