// SPDX-License-Identifier: MIT
// The pixel-integrated circular Gaussian PSF, the model that the renderer
// draws and the detector fits.
//
// A point source of flux F [e-] at (u, v) [px] with a Gaussian PSF of
// standard deviation sigma [px] puts, on the pixel whose centre is (x, y),
//
//   mu(x, y) = F * E(x; u, sigma) * E(y; v, sigma)
//   E(x; u, sigma) = 1/2 [erf((x + 1/2 - u) / (sqrt(2) sigma))
//                         - erf((x - 1/2 - u) / (sqrt(2) sigma))]
//
// electrons: the Gaussian integrated exactly over the unit square of the
// pixel (pixel convention of docs/design.md: the centre of pixel (0,0) is at
// (0,0), u along columns, v along rows). The model is separable, so a window
// needs only one E per column and one per row. Valid for sigma > 0; below
// ~0.3 px almost all the flux falls in one pixel and the position is poorly
// determined inside it (the Cramer-Rao bound grows without limit).
#pragma once

#include <cmath>
#include <numbers>

namespace irtrack::detect {

// E(x; u, sigma) and its partial derivatives with respect to u and sigma.
struct PixelFraction {
  double value = 0.0;     // fraction of the flux on pixel x, in [0, 1]
  double d_center = 0.0;  // dE/du [1/px]
  double d_sigma = 0.0;   // dE/dsigma [1/px]
};

// Fraction of a 1-D Gaussian (centre `center_px`, sigma `sigma_px`) that
// falls on the pixel whose centre is `pixel_px` (the pixel spans +-0.5).
inline PixelFraction IntegratedGaussian1D(double pixel_px, double center_px, double sigma_px) {
  const double inv = 1.0 / (std::numbers::sqrt2 * sigma_px);
  const double a = (pixel_px + 0.5 - center_px) * inv;
  const double b = (pixel_px - 0.5 - center_px) * inv;
  const double ea = std::exp(-a * a);
  const double eb = std::exp(-b * b);
  PixelFraction f;
  f.value = 0.5 * (std::erf(a) - std::erf(b));
  // d/du erf(a) = 2/sqrt(pi) * exp(-a^2) * da/du, da/du = -inv.
  f.d_center = -inv * std::numbers::inv_sqrtpi * (ea - eb);
  // da/dsigma = -a / sigma.
  f.d_sigma = -std::numbers::inv_sqrtpi * (a * ea - b * eb) / sigma_px;
  return f;
}

// IntegratedGaussian1D for the `count` consecutive pixels first_px,
// first_px + 1, ...: adjacent pixels share an edge, so count + 1 erf and
// exp instead of 2 count (the same values, to the last bit: the edges are
// the same doubles).
inline void IntegratedGaussianRun(int first_px, int count, double center_px, double sigma_px,
                                  PixelFraction* out) {
  const double inv = 1.0 / (std::numbers::sqrt2 * sigma_px);
  double b = (first_px - 0.5 - center_px) * inv;
  double eb = std::exp(-b * b), fb = std::erf(b);
  for (int i = 0; i < count; ++i) {
    const double a = (first_px + i + 0.5 - center_px) * inv;
    const double ea = std::exp(-a * a), fa = std::erf(a);
    out[i].value = 0.5 * (fa - fb);
    out[i].d_center = -inv * std::numbers::inv_sqrtpi * (ea - eb);
    out[i].d_sigma = -std::numbers::inv_sqrtpi * (a * ea - b * eb) / sigma_px;
    b = a;
    eb = ea;
    fb = fa;
  }
}

}  // namespace irtrack::detect
