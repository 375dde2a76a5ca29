// SPDX-License-Identifier: MIT
#include "tests/detect/synthetic_frame.h"

#include <algorithm>
#include <cmath>

#include "detect/psf_model.h"

namespace irtrack::detect::testing {

namespace {

// Sources are drawn over +-kSourceSigmas sigma (+1 px for the pixel): the
// flux beyond is < 1e-12 of the total.
constexpr double kSourceSigmas = 7.0;
constexpr int kClutterModes = 6;

}  // namespace

cv::Mat1w RenderSyntheticFrame(const SyntheticFrameSpec& spec, std::mt19937_64& rng) {
  cv::Mat1d mean_e(spec.height_px, spec.width_px, spec.background_e);
  if (spec.gradient_u_e_per_px != 0.0 || spec.gradient_v_e_per_px != 0.0) {
    const double cx = 0.5 * (spec.width_px - 1), cy = 0.5 * (spec.height_px - 1);
    for (int y = 0; y < spec.height_px; ++y) {
      for (int x = 0; x < spec.width_px; ++x) {
        mean_e(y, x) += spec.gradient_u_e_per_px * (x - cx) + spec.gradient_v_e_per_px * (y - cy);
      }
    }
  }
  if (spec.step_e != 0.0) {
    for (int y = 0; y < spec.height_px; ++y) {
      for (int x = std::max(0, spec.step_column_px); x < spec.width_px; ++x) mean_e(y, x) += spec.step_e;
    }
  }
  if (spec.clutter_e > 0.0) {
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    for (int m = 0; m < kClutterModes; ++m) {
      const double angle = 2.0 * M_PI * unit(rng);
      const double wavelength = spec.clutter_scale_px * (1.0 + 3.0 * unit(rng));
      const double phase = 2.0 * M_PI * unit(rng);
      const double kx = 2.0 * M_PI * std::cos(angle) / wavelength;
      const double ky = 2.0 * M_PI * std::sin(angle) / wavelength;
      const double amp = spec.clutter_e / std::sqrt(double(kClutterModes));
      for (int y = 0; y < spec.height_px; ++y) {
        double* row = mean_e[y];
        for (int x = 0; x < spec.width_px; ++x) row[x] += amp * std::sin(kx * x + ky * y + phase);
      }
    }
  }
  for (const SyntheticSource& s : spec.sources) {
    const int half = static_cast<int>(std::ceil(kSourceSigmas * spec.psf_sigma_px)) + 1;
    const int cx = static_cast<int>(std::lround(s.u_px));
    const int cy = static_cast<int>(std::lround(s.v_px));
    for (int y = std::max(0, cy - half); y <= std::min(spec.height_px - 1, cy + half); ++y) {
      const double ey = IntegratedGaussian1D(y, s.v_px, spec.psf_sigma_px).value;
      for (int x = std::max(0, cx - half); x <= std::min(spec.width_px - 1, cx + half); ++x) {
        mean_e(y, x) += s.flux_e * ey * IntegratedGaussian1D(x, s.u_px, spec.psf_sigma_px).value;
      }
    }
  }
  for (const HotPixel& h : spec.hot_pixels) mean_e(h.y, h.x) += h.extra_e;

  const double max_dn = std::ldexp(1.0, spec.adc_bits) - 1.0;
  cv::Mat1w frame(spec.height_px, spec.width_px);
  std::normal_distribution<double> read(0.0, spec.read_noise_e);
  for (int y = 0; y < spec.height_px; ++y) {
    for (int x = 0; x < spec.width_px; ++x) {
      double e = std::max(0.0, mean_e(y, x));
      if (spec.noise) {
        std::poisson_distribution<long long> shot(e);
        e = static_cast<double>(shot(rng)) + read(rng);
      }
      e = std::min(e, spec.full_well_e);
      const double dn = std::clamp(std::round(e / spec.gain_e_per_dn + spec.bias_dn), 0.0, max_dn);
      frame(y, x) = static_cast<std::uint16_t>(dn);
    }
  }
  return frame;
}

PointSourceModel NoiseModelOf(const SyntheticFrameSpec& spec, double flux_e) {
  PointSourceModel model;
  model.psf_sigma_px = spec.psf_sigma_px;
  model.flux_e = flux_e;
  model.background_e_per_px = spec.background_e;
  model.read_noise_e = spec.read_noise_e;
  model.extra_variance_e2 = spec.gain_e_per_dn * spec.gain_e_per_dn / 12.0;
  return model;
}

double FluxForSnr(const SyntheticFrameSpec& spec, double snr) {
  // SNR grows monotonically with flux: bisect in log flux.
  double lo = 1e-2, hi = 1e9;
  for (int it = 0; it < 200; ++it) {
    const double mid = std::sqrt(lo * hi);
    const double s = PointSourceCramerRao(0.0, 0.0, NoiseModelOf(spec, mid)).snr;
    (s < snr ? lo : hi) = mid;
  }
  return std::sqrt(lo * hi);
}

}  // namespace irtrack::detect::testing
