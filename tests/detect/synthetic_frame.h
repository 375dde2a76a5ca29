// SPDX-License-Identifier: MIT
// Synthetic IR frames for the detect tests and benchmark: point sources with
// the pixel-integrated Gaussian PSF (detect/psf_model.h), a flat or smoothly
// varying background, hot pixels, Poisson shot noise, Gaussian read noise,
// gain, bias, saturation at full well and the ADC range, and rounding to
// integer counts. Deterministic from the caller's generator. This is a test
// double of the renderer (render/ is not a dependency of detect/).
#pragma once

#include <opencv2/core.hpp>
#include <random>
#include <vector>

#include "detect/cramer_rao.h"

namespace irtrack::detect::testing {

struct SyntheticSource {
  double u_px = 0.0;
  double v_px = 0.0;
  double flux_e = 0.0;  // [e-]
};

struct HotPixel {
  int x = 0;
  int y = 0;
  double extra_e = 0.0;  // [e-] added every frame
};

struct SyntheticFrameSpec {
  int width_px = 64;
  int height_px = 64;
  double psf_sigma_px = 1.0;       // [px]
  double background_e = 1000.0;    // [e-] mean per pixel
  double clutter_e = 0.0;          // [e-] amplitude of the smooth clutter
  double clutter_scale_px = 200.0; // [px] shortest clutter wavelength
  // A linear background gradient [e- per px], zero at the frame's centre.
  double gradient_u_e_per_px = 0.0;
  double gradient_v_e_per_px = 0.0;
  // A step of the background [e-] for columns >= step_column_px (a limb).
  double step_e = 0.0;
  int step_column_px = 0;
  double read_noise_e = 30.0;      // [e-]
  double gain_e_per_dn = 4.0;      // [e-/DN]
  double bias_dn = 200.0;          // [DN]
  double full_well_e = 1e6;        // [e-]
  int adc_bits = 16;
  bool noise = true;               // false: the noiseless expectation, rounded
  std::vector<SyntheticSource> sources;
  std::vector<HotPixel> hot_pixels;
};

// Draws one frame.
cv::Mat1w RenderSyntheticFrame(const SyntheticFrameSpec& spec, std::mt19937_64& rng);

// The renderer's noise model of a source of `spec` (for the Cramer-Rao bound):
// background, read noise and the quantization noise gain^2/12.
PointSourceModel NoiseModelOf(const SyntheticFrameSpec& spec, double flux_e);

// Flux [e-] that gives a point source of `spec` the Cramer-Rao SNR `snr`
// (flux over the bound on its standard deviation) at a pixel centre.
double FluxForSnr(const SyntheticFrameSpec& spec, double snr);

}  // namespace irtrack::detect::testing
