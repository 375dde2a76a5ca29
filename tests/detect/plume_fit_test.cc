// SPDX-License-Identifier: MIT
#include "detect/plume_fit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "detect/burnout.h"
#include "detect/burnout_subframe.h"
#include "detect/centroid_detector.h"
#include "detect/tracker.h"
#include "tests/detect/synthetic_frame.h"

namespace irtrack::detect {
namespace {

using testing::RenderSyntheticFrame;
using testing::SyntheticFrameSpec;

// The renderer's sensor and plume (data/scenarios/paper.yaml): 0.05 s
// exposures, 40 e-/DN, 6e5 e- full well, a 1e5 W/sr plume of ~7.6e6 e- per
// frame drawn as a line of Gaussians (sigma 0.73 px: PSF 0.7 px and the
// plume's width) with an exponential profile cut at 4 e-foldings.
constexpr double kPsfSigmaPx = 0.7;
constexpr double kPlumeSigmaPx = 0.73;
constexpr double kPlumeFluxE = 7.6e6;
constexpr int kLineSegments = 32;

SyntheticFrameSpec PaperSensor() {
  SyntheticFrameSpec spec;
  spec.width_px = 48;
  spec.height_px = 48;
  spec.psf_sigma_px = kPlumeSigmaPx;
  spec.background_e = 1200.0;
  spec.read_noise_e = 30.0;
  spec.gain_e_per_dn = 40.0;
  spec.bias_dn = 500.0;
  spec.full_well_e = 6e5;
  spec.adc_bits = 14;
  return spec;
}

FrameInfo InfoFor(const SyntheticFrameSpec& spec) {
  FrameInfo info;
  info.camera_id = "test";
  info.psf_sigma_px = kPsfSigmaPx;
  info.gain_e_per_dn = spec.gain_e_per_dn;
  info.saturation_dn = std::floor(spec.bias_dn + spec.full_well_e / spec.gain_e_per_dn);
  return info;
}

// Adds a plume of `flux` whose body is at `body` and whose e-folding image
// is `axis` (body to tail), as the renderer draws it; returns its intensity
// centroid.
Eigen::Vector2d AddPlume(const Eigen::Vector2d& body, const Eigen::Vector2d& axis, double flux,
                         SyntheticFrameSpec* spec) {
  const double extent = 4.0, norm = 1.0 - std::exp(-extent);
  Eigen::Vector2d moment = Eigen::Vector2d::Zero();
  for (int i = 0; i < kLineSegments; ++i) {
    const double l0 = extent * i / kLineSegments, l1 = extent * (i + 1) / kLineSegments;
    const double w = (std::exp(-l0) - std::exp(-l1)) / norm;
    const Eigen::Vector2d at = body + 0.5 * (l0 + l1) * axis;
    spec->sources.push_back({at.x(), at.y(), flux * w});
    moment += w * at;
  }
  return moment;
}

const Detection* Brightest(const std::vector<Detection>& dets) {
  return dets.empty() ? nullptr : &dets.front();  // sorted by decreasing flux
}

// Over a grid of subpixel positions, orientations and lengths, the
// saturated plume's centroid is recovered to better than 0.05 px (the
// model is the one the frames are drawn with: what is left is noise and
// the fit's convergence), with the kFlagPlumeFit flag.
TEST(PlumeFit, RecoversTheCentroidOfASaturatedPlumeOverAGrid) {
  std::mt19937_64 rng(25);
  double s2 = 0.0;
  int n = 0;
  for (const double length_px : {0.8, 2.0}) {
    for (int a = 0; a < 6; ++a) {
      const double angle = 2.0 * M_PI * a / 6.0 + 0.3;
      for (const double du : {0.0, 0.3, 0.55}) {
        for (const double dv : {0.1, 0.75}) {
          SyntheticFrameSpec spec = PaperSensor();
          const Eigen::Vector2d axis = length_px * Eigen::Vector2d(std::cos(angle), std::sin(angle));
          const Eigen::Vector2d truth = AddPlume({22.0 + du, 23.0 + dv}, axis, kPlumeFluxE, &spec);
          const auto dets = DetectCentroids(RenderSyntheticFrame(spec, rng), InfoFor(spec), {});
          const Detection* d = Brightest(dets);
          ASSERT_NE(d, nullptr);
          EXPECT_TRUE(d->flags & kFlagSaturated);
          EXPECT_TRUE(d->flags & kFlagPlumeFit);
          const Eigen::Vector2d e = d->pixel - truth;
          EXPECT_LT(e.norm(), 0.05) << "length " << length_px << " angle " << angle << " at +" << du
                                    << ", +" << dv;
          s2 += e.squaredNorm();
          n += 2;
          // The flux survives the saturated core.
          EXPECT_NEAR(d->flux_e / kPlumeFluxE, 1.0, 0.01);
        }
      }
    }
  }
  std::printf("saturated plume centroid rms %.4f px per axis over %d frames\n", std::sqrt(s2 / n),
              n / 2);
  EXPECT_LT(std::sqrt(s2 / n), 0.02);
}

// Over noisy draws the reported covariance (without the model-error floor
// and the relative pixel error, which the renderer's frames need but these
// do not) is honest: the
// normalized error per axis has an rms in [0.8, 1.25]. A fainter plume
// makes the noise, not the floor, the error.
TEST(PlumeFit, CovarianceIsHonestOverNoisyDraws) {
  std::mt19937_64 rng(26);
  DetectOptions options;
  options.plume.sigma_floor_px = 0.0;
  options.plume.unsaturated_sigma_floor_px = 0.0;  // the fainter plume has no saturated pixel
  options.plume.fit.relative_model_error = 0.0;  // these frames have no pixel-gain spread
  options.plume.fit_unsaturated = true;
  CentroidDetector detector(options);
  for (const double flux : {kPlumeFluxE, 3e5}) {
    double nu2 = 0.0, nv2 = 0.0;
    int n = 0;
    for (int draw = 0; draw < 80; ++draw) {
      SyntheticFrameSpec spec = PaperSensor();
      const double angle = 0.7 + 0.05 * draw;
      const Eigen::Vector2d truth =
          AddPlume({22.3, 23.6}, 1.8 * Eigen::Vector2d(std::cos(angle), std::sin(angle)), flux, &spec);
      const auto dets = detector.Detect(RenderSyntheticFrame(spec, rng), InfoFor(spec));
      const Detection* d = Brightest(dets);
      ASSERT_NE(d, nullptr);
      ASSERT_TRUE(d->flags & kFlagPlumeFit) << flux;
      const Eigen::Vector2d e = d->pixel - truth;
      nu2 += e.x() * e.x() / d->pixel_covariance(0, 0);
      nv2 += e.y() * e.y() / d->pixel_covariance(1, 1);
      ++n;
    }
    const double ru = std::sqrt(nu2 / n), rv = std::sqrt(nv2 / n);
    std::printf("flux %.3g e-: normalized error rms u %.3f v %.3f over %d draws\n", flux, ru, rv, n);
    EXPECT_GT(ru, 0.8) << flux;
    EXPECT_LT(ru, 1.25) << flux;
    EXPECT_GT(rv, 0.8) << flux;
    EXPECT_LT(rv, 1.25) << flux;
  }
}

// A window of a saturated plume: the model's expectation with Poisson and
// read noise, the core clipped at the full well.
PlumeWindow SaturatedWindow(const Eigen::Vector2d& centroid, const Eigen::Vector2d& axis,
                            std::mt19937_64& rng) {
  PlumeWindow w;
  w.x0_px = 10;
  w.y0_px = 12;
  w.width_px = 21;
  w.height_px = 19;
  w.background_variance_e2 = 35.0 * 35.0;
  std::normal_distribution<double> unit(0.0, 1.0);
  for (int r = 0; r < w.height_px; ++r) {
    for (int c = 0; c < w.width_px; ++c) {
      const double m = PlumeModelAt(w.x0_px + c, w.y0_px + r, centroid.x(), centroid.y(), axis.x(),
                                    axis.y(), kPlumeSigmaPx, kPlumeFluxE, PlumeFitOptions{});
      const double value = m + std::sqrt(w.background_variance_e2 + m) * unit(rng);
      const bool saturated = value >= 6e5;
      w.value_e.push_back(static_cast<float>(saturated ? 6e5 : value));
      w.saturated.push_back(saturated ? 1 : 0);
      w.valid.push_back(saturated ? 0 : 1);
    }
  }
  return w;
}

// Saturated pixels carry no value: left out (censor_saturated = false),
// whatever they hold does not change the fit by a bit; censored, the model
// stays at or above their level and the centroid is as good.
TEST(PlumeFit, SaturatedPixelsAreIgnored) {
  std::mt19937_64 rng(27);
  const Eigen::Vector2d centroid(20.37, 21.81), axis(1.2, -1.5);
  PlumeWindow w = SaturatedWindow(centroid, axis, rng);
  int saturated = 0;
  for (unsigned char s : w.saturated) saturated += s;
  ASSERT_GE(saturated, 3);
  PlumeFitOptions left_out;
  left_out.censor_saturated = false;
  const PlumeFitResult a = FitPlume(w, 20.0, 21.5, kPsfSigmaPx, left_out);
  for (size_t k = 0; k < w.value_e.size(); ++k) {
    if (w.saturated[k]) w.value_e[k] = 1e9f;
  }
  const PlumeFitResult b = FitPlume(w, 20.0, 21.5, kPsfSigmaPx, left_out);
  ASSERT_TRUE(a.usable && b.usable);
  EXPECT_EQ(a.u_px, b.u_px);
  EXPECT_EQ(a.v_px, b.v_px);
  EXPECT_EQ(a.flux_e, b.flux_e);
  EXPECT_EQ(a.saturated_px, 0);
  EXPECT_LT(std::hypot(a.u_px - centroid.x(), a.v_px - centroid.y()), 0.02);

  rng.seed(27);
  const PlumeWindow clipped = SaturatedWindow(centroid, axis, rng);
  const PlumeFitResult c = FitPlume(clipped, 20.0, 21.5, kPsfSigmaPx, PlumeFitOptions{});
  ASSERT_TRUE(c.usable);
  EXPECT_EQ(c.saturated_px, saturated);
  EXPECT_LT(std::hypot(c.u_px - centroid.x(), c.v_px - centroid.y()), 0.02);
  EXPECT_NEAR(c.flux_e / kPlumeFluxE, 1.0, 0.005);
  EXPECT_NEAR(c.axis_px.x(), axis.x(), 0.05);
  EXPECT_NEAR(c.axis_px.y(), axis.y(), 0.05);
}

// A flux series with a known cut-off inside one frame's exposure (and one
// between two exposures): 0.05 s exposures at 10 Hz, a boost level that
// drifts, a 0.5 s e-folding tail and 1 % frame-to-frame noise. The fitted
// cut-off is within 0.01 s and its sigma is honest over draws.
TEST(SubframeCutoff, RecoversACutoffInsideAFrame) {
  std::mt19937_64 rng(28);
  std::normal_distribution<double> unit(0.0, 1.0);
  const double t_int = 0.05;
  double z2 = 0.0;
  int n = 0;
  for (int draw = 0; draw < 40; ++draw) {
    // Cut-offs spread over a frame period: inside exposures and between them.
    const double t_cut = 80.0 + 0.0037 + 0.1 * draw / 40.0;
    std::vector<FluxSample> samples;
    for (int f = 700; f < 860; ++f) {
      const double t = 0.013 + 0.1 * f;
      const double flux = SubframeModelFlux(t, t_int, 7.6e6, 0.01, 80.0, t_cut, 0.5, 0.0);
      samples.push_back({t, flux * std::exp(0.01 * unit(rng)), 0.0});
    }
    const SubframeCutoff cut = FitSubframeCutoff(samples, t_cut + 0.04, t_int, SubframeCutoffOptions{});
    ASSERT_TRUE(cut.found) << t_cut;
    EXPECT_LT(std::fabs(cut.t_s - t_cut), 0.01) << t_cut;
    EXPECT_NEAR(cut.tau_s, 0.5, 0.02);
    z2 += (cut.t_s - t_cut) * (cut.t_s - t_cut) / (cut.sigma_s * cut.sigma_s);
    ++n;
  }
  const double z = std::sqrt(z2 / n);
  std::printf("sub-frame cut-off: normalized error rms %.2f over %d draws\n", z, n);
  EXPECT_LT(z, 1.25);
  EXPECT_GT(z, 0.5);  // the 2 ms floor makes it conservative for clean series
}

// A plume that fades by decades after its cut-off, moving at 2 px/s, in
// frames of the detector: one track holds the boost and the tail, and the
// burn-out from its fluxes is sub-frame.
TEST(SubframeCutoff, FadingTailKeepsOneTrack) {
  std::mt19937_64 rng(29);
  const double t_int = 0.05, tau = 0.5, t_cut = 3.0271;
  CentroidDetector detector(DetectOptions{});
  Tracker tracker("test", TrackerOptions{});
  int tail_frames = 0;
  for (int f = 0; f < 70; ++f) {
    const double t = 0.1 * f;
    SyntheticFrameSpec spec = PaperSensor();
    spec.width_px = 64;
    // The exposure's share of the plume (the model of detect/burnout_subframe.h).
    const double flux = SubframeModelFlux(t, t_int, kPlumeFluxE, 0.0, 0.0, t_cut, tau, 0.0);
    AddPlume({15.0 + 2.0 * t, 24.0 + 1.0 * t}, {1.5, -0.8}, flux, &spec);
    FrameInfo info = InfoFor(spec);
    info.frame_index = f;
    info.t_s = t;
    const auto dets = detector.Detect(RenderSyntheticFrame(spec, rng), info);
    if (t > t_cut && !dets.empty()) ++tail_frames;
    tracker.AddFrame(f, t, dets);
  }
  const std::vector<Track> tracks = tracker.Tracks();
  ASSERT_EQ(tracks.size(), 1u);
  // The tail stays detectable for ~3.5 s (seven decades to the noise).
  EXPECT_GE(tail_frames, 25);
  // It holds (nearly) every boost and tail frame, to the end of the tail.
  EXPECT_GE(static_cast<int>(tracks[0].detections.size()), 31 + tail_frames - 3);
  EXPECT_GT(tracks[0].detections.back().t_s, t_cut + 3.5);
  BurnoutOptions options;
  options.integration_time_s = t_int;
  const BurnoutEstimate b = EstimateBurnout(tracks, options);
  ASSERT_TRUE(b.found);
  EXPECT_EQ(b.method, "subframe_flux");
  std::printf("fading tail: %d tail frames, cut-off error %+.4f s (sigma %.4f)\n", tail_frames,
              b.t_s - t_cut, b.sigma_s);
  EXPECT_LT(std::fabs(b.t_s - t_cut), 0.01);
  EXPECT_LT(std::fabs(b.t_s - t_cut), 4.0 * b.sigma_s);
}

}  // namespace
}  // namespace irtrack::detect
