// SPDX-License-Identifier: MIT
// The celestial WCS of a rendered frame (issue 22): where each pixel looks
// on the sky, as a FITS gnomonic (TAN) WCS that astropy, ds9 and astrometry
// tools read.
//
// A camera is fixed in ECEF; its pixel (u, v) sees the apparent direction
// DirectionFromPixel (the satellite's aberration included: the truth draws
// the target there). The WCS gives the catalog direction a star seen in
// that pixel has in the GCRS: the apparent ECEF direction with the
// satellite's aberration removed (first order in v/c, as sim/line_of_sight.h
// adds it), turned from ITRS to GCRS at the frame's UTC time by ERFA's
// IAU 2006/2000A Earth orientation (eraC2t06a). Assumed, since no IERS
// table reaches the scenario epochs: UT1 - UTC = 0 (up to 0.9 s: 66 urad,
// ~2.4 px, of Earth rotation) and zero polar motion (~1.5 urad); the
// leap seconds are ERFA's table (a later one would shift the time by 1 s).
// The TAN WCS is the least-squares fit over a grid of the frame, with
// CRPIX at the principal point; its residual (< 0.001 px for the reference
// cameras) is checked by the tests.
#pragma once

#include <Eigen/Core>

#include "core/utc_time.h"
#include "sim/satellite_camera.h"

namespace irtrack::render {

// Rotation taking ITRS (ECEF) vectors to GCRS at a UTC instant.
Eigen::Matrix3d GcrsFromItrs(const UtcTime& utc);

// The catalog GCRS unit direction of pixel (u, v) [irtrack convention].
Eigen::Vector3d CelestialDirection(const sim::SatelliteCamera& camera, const Eigen::Matrix3d& gcrs_from_itrs,
                                   const Eigen::Vector2d& pixel);

struct TanWcs {
  double crpix1 = 0.0, crpix2 = 0.0;  // FITS pixel (1-based) of the reference point
  double crval1_deg = 0.0;            // right ascension of the reference point [deg, 0-360)
  double crval2_deg = 0.0;            // declination [deg]
  Eigen::Matrix2d cd_deg = Eigen::Matrix2d::Zero();  // [deg/px] CDi_j
  double max_residual_px = 0.0;       // of the fit over its grid
};

TanWcs FitTanWcs(const sim::SatelliteCamera& camera, const UtcTime& utc);

// The unit GCRS direction of FITS pixel (x, y) (1-based) under `wcs`, by the
// FITS TAN projection (for the tests and for users without astropy).
Eigen::Vector3d TanDirection(const TanWcs& wcs, double x_fits, double y_fits);

}  // namespace irtrack::render
