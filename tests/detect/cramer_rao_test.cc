// SPDX-License-Identifier: MIT
#include "detect/cramer_rao.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace irtrack::detect {
namespace {

// Photon-limited (no background, no read noise), wide PSF: the bound on a
// centroid is the rms width over sqrt(N), with the pixel adding 1/12 px^2 to
// the PSF variance. 0.5 % covers the small non-Gaussianity of the pixelated
// profile at sigma 3 px.
TEST(PointSourceCramerRao, PhotonLimitedIsWidthOverSqrtN) {
  PointSourceModel m;
  m.psf_sigma_px = 3.0;
  m.flux_e = 1e4;
  const CentroidBound b = PointSourceCramerRao(10.3, 20.6, m);
  const double expected = std::sqrt(9.0 + 1.0 / 12.0) / std::sqrt(1e4);
  EXPECT_NEAR(b.sigma_u_px / expected, 1.0, 5e-3);
  EXPECT_NEAR(b.sigma_v_px / expected, 1.0, 5e-3);
  EXPECT_NEAR(b.sigma_flux_e / std::sqrt(1e4), 1.0, 1e-6);  // Poisson flux
}

// Background-limited, wide PSF: var(u) = 8 pi sigma^4 B / F^2 (continuous
// Gaussian; the pixel adds ~1/12 px^2 to sigma^2, so 1 % at sigma 3 px).
TEST(PointSourceCramerRao, BackgroundLimitedMatchesClosedForm) {
  PointSourceModel m;
  m.psf_sigma_px = 3.0;
  m.flux_e = 100.0;
  m.background_e_per_px = 1e6;
  const CentroidBound b = PointSourceCramerRao(0.0, 0.0, m);
  const double s2 = 9.0 + 1.0 / 12.0;
  const double expected = std::sqrt(8.0 * std::numbers::pi * s2 * s2 * 1e6) / 100.0;
  EXPECT_NEAR(b.sigma_u_px / expected, 1.0, 1e-2);
}

TEST(PointSourceCramerRao, UnknownBackgroundOnlyLoosensTheBound) {
  PointSourceModel m;
  m.psf_sigma_px = 1.0;
  m.flux_e = 2000.0;
  m.background_e_per_px = 500.0;
  m.read_noise_e = 20.0;
  const CentroidBound known = PointSourceCramerRao(3.2, 4.4, m, true);
  const CentroidBound unknown = PointSourceCramerRao(3.2, 4.4, m, false);
  EXPECT_GE(unknown.sigma_u_px, known.sigma_u_px);
  EXPECT_GT(unknown.sigma_flux_e, known.sigma_flux_e * 1.01);
  // More read noise, larger bound.
  m.read_noise_e = 40.0;
  EXPECT_GT(PointSourceCramerRao(3.2, 4.4, m).sigma_u_px, known.sigma_u_px);
  m.flux_e = 0.0;
  EXPECT_THROW(PointSourceCramerRao(0, 0, m), std::logic_error);
}

}  // namespace
}  // namespace irtrack::detect
