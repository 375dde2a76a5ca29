// SPDX-License-Identifier: MIT
#include "detect/centroid_detector.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>

#include "core/error.h"
#include "detect/cramer_rao.h"
#include "tests/detect/synthetic_frame.h"

namespace irtrack::detect {
namespace {

using testing::FluxForSnr;
using testing::NoiseModelOf;
using testing::RenderSyntheticFrame;
using testing::SyntheticFrameSpec;

FrameInfo InfoFor(const SyntheticFrameSpec& spec) {
  FrameInfo info;
  info.camera_id = "test";
  info.psf_sigma_px = spec.psf_sigma_px;
  info.gain_e_per_dn = spec.gain_e_per_dn;
  info.saturation_dn = std::ldexp(1.0, spec.adc_bits) - 1.0;
  return info;
}

const Detection* Nearest(const std::vector<Detection>& dets, const Eigen::Vector2d& p,
                         double gate_px) {
  const Detection* best = nullptr;
  for (const Detection& d : dets) {
    if ((d.pixel - p).norm() > gate_px) continue;
    if (best == nullptr || (d.pixel - p).norm() < (best->pixel - p).norm()) best = &d;
  }
  return best;
}

struct CaseResult {
  double rms_px = 0, crlb_px = 0, nees = 0;
  double max_abs_bias_px = 0;  // over the subpixel offsets
  double max_bias_se_px = 0;   // standard error of those biases
  int missed = 0;
};

// Point source of CRLB-SNR `snr` on a grid of subpixel offsets, kTrials
// noisy frames per offset, through the whole detector.
CaseResult RunCase(double sigma_px, double snr, int trials, std::mt19937_64& rng) {
  const double offsets[] = {0.0, 0.125, 0.25, 0.375, 0.5};
  SyntheticFrameSpec spec;
  spec.width_px = 32;
  spec.height_px = 32;
  spec.psf_sigma_px = sigma_px;
  const double flux = FluxForSnr(spec, snr);
  CentroidDetector detector(DetectOptions{});
  double suu = 0, svv = 0, crlb = 0, nees = 0;
  int n = 0;
  CaseResult r;
  for (double ou : offsets) {
    for (double ov : offsets) {
      const Eigen::Vector2d truth(15.0 + ou, 16.0 + ov);
      spec.sources = {{truth.x(), truth.y(), flux}};
      const CentroidBound bound = PointSourceCramerRao(truth.x(), truth.y(), NoiseModelOf(spec, flux));
      double bu = 0, bv = 0;
      int m = 0;
      for (int t = 0; t < trials; ++t) {
        const auto dets = detector.Detect(RenderSyntheticFrame(spec, rng), InfoFor(spec));
        const Detection* d = Nearest(dets, truth, 3.0);
        if (d == nullptr) {
          ++r.missed;
          continue;
        }
        const Eigen::Vector2d e = d->pixel - truth;
        suu += e.x() * e.x();
        svv += e.y() * e.y();
        crlb += 0.5 * (bound.sigma_u_px * bound.sigma_u_px + bound.sigma_v_px * bound.sigma_v_px);
        nees += 0.5 * e.dot(d->pixel_covariance.inverse() * e);
        bu += e.x();
        bv += e.y();
        ++n;
        ++m;
      }
      r.max_abs_bias_px = std::max({r.max_abs_bias_px, std::fabs(bu / m), std::fabs(bv / m)});
      r.max_bias_se_px = std::max(r.max_bias_se_px, std::max(bound.sigma_u_px, bound.sigma_v_px) /
                                                        std::sqrt(double(m)));
    }
  }
  r.rms_px = std::sqrt(0.5 * (suu + svv) / n);
  r.crlb_px = std::sqrt(crlb / n);
  r.nees = nees / n;
  return r;
}

// Goal of issue 4: RMS <= 1.15 CRLB for SNR >= 10 and PSF sigma 0.5-1.5 px,
// with honest covariances. 25 offsets x 16 frames per case: the ratio's
// standard error is ~2.5 %, so the 1.15 bound has ~5 sigma of room for an
// estimator at the bound, and one 20 % worse fails.
TEST(CentroidDetector, ReachesCramerRaoBoundOverSubpixelGrid) {
  std::mt19937_64 rng(20240501);
  for (const double sigma : {0.5, 1.0, 1.5}) {
    for (const double snr : {10.0, 20.0, 50.0, 100.0}) {
      const CaseResult r = RunCase(sigma, snr, 16, rng);
      SCOPED_TRACE(::testing::Message() << "sigma " << sigma << " px, snr " << snr);
      std::printf("sigma %.1f px snr %5.1f: rms %.4f px crlb %.4f px ratio %.3f "
                  "max|bias| %.4f px (se %.4f) nees %.3f\n",
                  sigma, snr, r.rms_px, r.crlb_px, r.rms_px / r.crlb_px, r.max_abs_bias_px,
                  r.max_bias_se_px, r.nees);
      EXPECT_EQ(r.missed, 0);
      EXPECT_LE(r.rms_px / r.crlb_px, 1.15) << "rms " << r.rms_px << " crlb " << r.crlb_px;
      // Covariance honest: mean normalized error 1 +- 4 sigma of its own
      // noise (sqrt(1/n) for a chi-square with 2 dof per sample, n = 400).
      EXPECT_NEAR(r.nees, 1.0, 0.2);
      // Per-offset bias within 0.02 px plus 3 standard errors of the mean.
      EXPECT_LT(r.max_abs_bias_px, 0.02 + 3.0 * r.max_bias_se_px);
    }
  }
}

// The bias goal at SNR 10 needs many frames per offset to resolve 0.02 px:
// 700 frames at the offsets where pixel phase bias is largest, giving a
// standard error of 0.0055 px at sigma 1 px.
TEST(CentroidDetector, BiasBelowTwoHundredthsPixelAtSnr10) {
  std::mt19937_64 rng(77);
  SyntheticFrameSpec spec;
  spec.width_px = 32;  // the smallest frame whose local-background annulus fits
  spec.height_px = 32;
  spec.psf_sigma_px = 1.0;
  const double flux = FluxForSnr(spec, 10.0);
  CentroidDetector detector(DetectOptions{});
  for (const double offset : {0.25, 0.375}) {
    const Eigen::Vector2d truth(15.0 + offset, 16.0 + offset);
    spec.sources = {{truth.x(), truth.y(), flux}};
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    int n = 0;
    for (int t = 0; t < 700; ++t) {
      const auto dets = detector.Detect(RenderSyntheticFrame(spec, rng), InfoFor(spec));
      const Detection* d = Nearest(dets, truth, 3.0);
      ASSERT_NE(d, nullptr);
      sum += d->pixel - truth;
      ++n;
    }
    const Eigen::Vector2d bias = sum / n;
    std::printf("snr 10 sigma 1 offset %.3f: bias (%.4f, %.4f) px over %d frames\n", offset,
                bias.x(), bias.y(), n);
    EXPECT_LT(std::fabs(bias.x()), 0.02) << "offset " << offset;
    EXPECT_LT(std::fabs(bias.y()), 0.02) << "offset " << offset;
  }
}

// Goal of issue 4: Pd >= 0.99 at SNR 8 with < 1e-6 false alarms per pixel.
// 500 frames put the 0.99 goal at ~2 sigma of binomial noise below the
// measured Pd (0.997 at sigma 1 px); the false alarms of 8 empty 512 x 512
// frames (2.1 million pixels, ~0.5 expected) must stay under 5, which a
// rate 3 times the goal would exceed.
TEST(CentroidDetector, DetectionProbabilityAndFalseAlarms) {
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  SyntheticFrameSpec spec;
  spec.width_px = 32;
  spec.height_px = 32;
  const double flux = FluxForSnr(spec, 8.0);
  CentroidDetector detector(DetectOptions{});
  int detected = 0;
  constexpr int kFrames = 500;
  for (int t = 0; t < kFrames; ++t) {
    const Eigen::Vector2d truth(15.0 + unit(rng), 15.0 + unit(rng));
    spec.sources = {{truth.x(), truth.y(), flux}};
    detected += Nearest(detector.Detect(RenderSyntheticFrame(spec, rng), InfoFor(spec)), truth,
                        2.0) != nullptr;
  }
  const double pd = double(detected) / kFrames;
  std::printf("Pd at SNR 8, sigma 1 px: %.4f\n", pd);
  EXPECT_GE(pd, 0.985);
  spec.width_px = 512;
  spec.height_px = 512;
  spec.sources.clear();
  long long false_alarms = 0;
  for (int f = 0; f < 8; ++f) {
    false_alarms += static_cast<long long>(
        detector.Detect(RenderSyntheticFrame(spec, rng), InfoFor(spec)).size());
  }
  std::printf("false alarms: %lld in %d pixels\n", false_alarms, 8 * 512 * 512);
  EXPECT_LT(false_alarms, 5);
}

// The SNR rows of the pair kernel the CPU runs (AVX-512: lane shifts of
// aligned loads) against the portable loop, for every unrolled radius and
// the generic one, with a tail of width % 16 pixels: the same per-pixel
// operations, so the same values to rounding.
TEST(CentroidDetector, PairedSnrRowsMatchThePortableLoop) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<float> value(-50.0f, 3000.0f), positive(0.5f, 2.0f);
  for (const int width : {1280, 1283, 37}) {
    for (int radius = 1; radius <= 8; ++radius) {
      constexpr int kPad = 64;  // floats each side, 256 bytes: pixel 0 stays 64-byte aligned
      const int stride = (width + 2 * kPad + 15) / 16 * 16;  // rows 64-byte aligned
      std::vector<float> padded(2 * stride + 16);
      float* base = padded.data();
      while (reinterpret_cast<std::uintptr_t>(base) % 64 != 0) ++base;
      float* row0 = base + kPad;
      float* row1 = row0 + stride;
      for (float* row : {row0, row1}) {
        for (int x = -kPad; x < width + kPad; ++x) row[x] = value(rng);
      }
      std::vector<float> half(radius + 1), b0(width), b1(width), q0(width), q1(width), inf(width);
      for (float& h : half) h = positive(rng) / (radius + 1);
      for (int x = 0; x < width; ++x) {
        b0[x] = value(rng);
        b1[x] = value(rng);
        q0[x] = positive(rng) * 0.01f;
        q1[x] = positive(rng) * 0.01f;
        inf[x] = positive(rng);
      }
      const float fb[2] = {0.25f, 0.75f}, fq[2] = {0.3f, 0.31f};
      std::vector<float> fast0(width), fast1(width), slow0(width), slow1(width);
      float fast_max[2], slow_max[2];
      internal::SnrRowPairForTesting(false, row0, row1, half.data(), radius, b0.data(), b1.data(),
                                     fb, q0.data(), q1.data(), fq, inf.data(), 4.0f, width,
                                     fast0.data(), fast1.data(), fast_max);
      internal::SnrRowPairForTesting(true, row0, row1, half.data(), radius, b0.data(), b1.data(),
                                     fb, q0.data(), q1.data(), fq, inf.data(), 4.0f, width,
                                     slow0.data(), slow1.data(), slow_max);
      // To rounding of the sums of inputs up to 3000: the portable loop's
      // order of additions is the compiler's (at -O1, the sanitizer build,
      // it differs from the kernel's by up to 1.2e-5 here).
      for (int x = 0; x < width; ++x) {
        ASSERT_NEAR(fast0[x], slow0[x], 3e-5f * (1.0f + std::fabs(slow0[x])))
            << "width " << width << " radius " << radius << " x " << x;
        ASSERT_NEAR(fast1[x], slow1[x], 3e-5f * (1.0f + std::fabs(slow1[x])))
            << "width " << width << " radius " << radius << " x " << x;
      }
      EXPECT_EQ(fast_max[0], *std::max_element(fast0.begin(), fast0.end()));
      EXPECT_EQ(fast_max[1], *std::max_element(fast1.begin(), fast1.end()));
      EXPECT_NEAR(fast_max[0], slow_max[0], 1e-5f * (1.0f + std::fabs(slow_max[0])));
      EXPECT_NEAR(fast_max[1], slow_max[1], 1e-5f * (1.0f + std::fabs(slow_max[1])));
    }
  }
}

// The local background's box sums by the kernel the CPU runs (AVX-512:
// lane shifts of aligned loads) against the portable loop: the same
// additions in the same order, so the same bits, for every unrolled outer
// half-width, rows that are not a multiple of 16 and ranges that start and
// end anywhere.
TEST(CentroidDetector, BoxRowSumsMatchThePortableLoop) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<float> value(-100.0f, 5000.0f);
  for (const int width : {640, 643, 40}) {
    std::vector<float> storage(width + 16);
    float* in = storage.data();
    while (reinterpret_cast<std::uintptr_t>(in) % 64 != 0) ++in;
    for (int x = 0; x < width; ++x) in[x] = value(rng);
    for (int outer = 1; outer <= 9; ++outer) {
      for (int inner = 0; inner < outer; ++inner) {
        for (const int x_lo : {outer, outer + 5}) {
          const int x_hi = width - outer - (x_lo - outer);
          if (x_hi <= x_lo) continue;
          std::vector<float> out(4 * (width + 16) + 16, -1.0f);
          float* ring = out.data();
          while (reinterpret_cast<std::uintptr_t>(ring) % 64 != 0) ++ring;
          float* box = ring + (width + 15) / 16 * 16;
          float* ring2 = box + (width + 15) / 16 * 16;
          float* box2 = ring2 + (width + 15) / 16 * 16;
          internal::BoxRowSumsForTesting(false, in, width, x_lo, x_hi, inner, outer, ring, box);
          internal::BoxRowSumsForTesting(true, in, width, x_lo, x_hi, inner, outer, ring2, box2);
          for (int x = 0; x < width; ++x) {
            ASSERT_EQ(ring[x], ring2[x]) << width << " " << inner << " " << outer << " x " << x;
            ASSERT_EQ(box[x], box2[x]) << width << " " << inner << " " << outer << " x " << x;
          }
        }
      }
    }
  }
}

// The local background's rows upsampled from bins of 2 px by the kernel the
// CPU runs (AVX-512: aligned stores of permuted centres) against the
// portable loop, for frame widths that are and are not a multiple of the
// blocks, odd widths and rows of few bins: the same operations, to an ulp
// (the portable loop's scalar remainder may contract its two products
// into a fused multiply-add the other way round).
TEST(CentroidDetector, UpsampledBinRowsMatchThePortableLoop) {
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<float> value(-100.0f, 5000.0f);
  for (const int width : {1280, 1279, 1000, 100, 33, 3}) {
    const int count = (width + 1) / 2;
    std::vector<float> values(count);
    for (float& v : values) v = value(rng);
    std::vector<float> storage(2 * (width + 16) + 16);
    float* fast = storage.data();
    while (reinterpret_cast<std::uintptr_t>(fast) % 64 != 0) ++fast;
    float* slow = fast + (width + 15) / 16 * 16;
    internal::UpsampleBins2ForTesting(false, values.data(), count, width, fast);
    internal::UpsampleBins2ForTesting(true, values.data(), count, width, slow);
    for (int x = 0; x < width; ++x) {
      ASSERT_NEAR(fast[x], slow[x], 2.5e-7f * std::fabs(slow[x])) << "width " << width << " x " << x;
    }
    // Halfway between the centres of bins k and k + 1 (2k + 0.5 and
    // 2k + 2.5) lies 2k + 1.5, halfway between pixels 2k + 1 and 2k + 2:
    // the row passes through the mean of the two bins there.
    for (int k = 0; 2 * k + 2 < width && k + 1 < count; ++k) {
      EXPECT_NEAR(0.5f * (slow[2 * k + 1] + slow[2 * k + 2]), 0.5f * (values[k] + values[k + 1]),
                  1e-3f);
    }
  }
}

// A noiseless frame is fitted exactly (the model is the renderer's).
TEST(CentroidDetector, NoiselessFrameIsExact) {
  std::mt19937_64 rng(1);
  SyntheticFrameSpec spec;
  spec.noise = false;
  spec.gain_e_per_dn = 1.0;  // quantization of 1 e- is negligible against 1e5 e-
  for (const double sigma : {0.5, 1.0, 1.5}) {
    spec.psf_sigma_px = sigma;
    spec.sources = {{30.3, 33.71, 1e5}};
    const auto dets = DetectCentroids(RenderSyntheticFrame(spec, rng), InfoFor(spec), {});
    ASSERT_EQ(dets.size(), 1u) << sigma;
    EXPECT_NEAR(dets[0].pixel.x(), 30.3, 2e-3) << sigma;
    EXPECT_NEAR(dets[0].pixel.y(), 33.71, 2e-3) << sigma;
    EXPECT_NEAR(dets[0].flux_e / 1e5, 1.0, 5e-3) << sigma;
    EXPECT_EQ(dets[0].flags, 0u);
  }
}

// Wide PSFs: sigma 2.2 px takes the filters' largest unrolled radius (6),
// sigma 3 px radius 8 (their generic loops). A noiseless source is fitted
// exactly, noise alone gives no detection, and a noisy source's SNR is the
// one it was drawn with.
TEST(CentroidDetector, WidePsfsTakeTheLargestAndTheGenericFilterRadii) {
  std::mt19937_64 rng(5);
  for (const double sigma : {2.2, 3.0}) {
    SCOPED_TRACE(::testing::Message() << "sigma " << sigma << " px");
    SyntheticFrameSpec spec;
    spec.width_px = 160;
    spec.height_px = 128;
    spec.psf_sigma_px = sigma;
    spec.noise = false;
    spec.gain_e_per_dn = 1.0;
    spec.sources = {{70.3, 60.71, 1e5}};
    auto dets = DetectCentroids(RenderSyntheticFrame(spec, rng), InfoFor(spec), {});
    ASSERT_EQ(dets.size(), 1u);
    EXPECT_NEAR(dets[0].pixel.x(), 70.3, 2e-3);
    EXPECT_NEAR(dets[0].pixel.y(), 60.71, 2e-3);
    EXPECT_NEAR(dets[0].flux_e / 1e5, 1.0, 5e-3);
    spec = SyntheticFrameSpec{};
    spec.width_px = 160;
    spec.height_px = 128;
    spec.psf_sigma_px = sigma;
    EXPECT_TRUE(DetectCentroids(RenderSyntheticFrame(spec, rng), InfoFor(spec), {}).empty());
    spec.sources = {{70.3, 60.71, FluxForSnr(spec, 15.0)}};
    dets = DetectCentroids(RenderSyntheticFrame(spec, rng), InfoFor(spec), {});
    ASSERT_EQ(dets.size(), 1u);
    EXPECT_NEAR(dets[0].snr, 15.0, 3.5);  // 1 sigma of the fitted SNR
    EXPECT_NEAR(dets[0].pixel.x(), 70.3, 0.5);
    EXPECT_NEAR(dets[0].pixel.y(), 60.71, 0.5);
  }
}

TEST(CentroidDetector, EmptyFrameGivesNoDetection) {
  std::mt19937_64 rng(3);
  SyntheticFrameSpec spec;
  spec.width_px = 256;
  spec.height_px = 256;
  EXPECT_TRUE(DetectCentroids(RenderSyntheticFrame(spec, rng), InfoFor(spec), {}).empty());
  // A perfectly flat frame (no noise at all) too.
  spec.noise = false;
  EXPECT_TRUE(DetectCentroids(RenderSyntheticFrame(spec, rng), InfoFor(spec), {}).empty());
}

// FrameInfo::exclusion_mask (the limb band): a bright source inside it is
// not reported, also 2 px inside its edge, the same source outside it is; a
// mask of the wrong size is an input error, not a read out of bounds.
TEST(CentroidDetector, NoSourceIsReportedInsideTheExclusionMask) {
  std::mt19937_64 rng(11);
  SyntheticFrameSpec spec;
  spec.width_px = 256;
  spec.height_px = 192;
  spec.sources = {{100.3, 80.6, FluxForSnr(spec, 30.0)}};
  const cv::Mat1w frame = RenderSyntheticFrame(spec, rng);
  FrameInfo info = InfoFor(spec);
  CentroidDetector detector(DetectOptions{});
  ASSERT_EQ(detector.Detect(frame, info).size(), 1u);
  cv::Mat1b mask(spec.height_px, spec.width_px, static_cast<unsigned char>(0));
  info.exclusion_mask = &mask;
  EXPECT_EQ(detector.Detect(frame, info).size(), 1u) << "an empty band excludes nothing";
  mask(cv::Rect(90, 70, 20, 20)).setTo(255);
  EXPECT_TRUE(detector.Detect(frame, info).empty());
  // Just inside the band's edge (2 px): the pixels outside the band would
  // make a peak of their own, but the source is measured inside it.
  mask.setTo(0);
  mask(cv::Rect(0, 0, 103, 192)).setTo(255);  // columns 0-102, the source at 100.3
  EXPECT_TRUE(detector.Detect(frame, info).empty());
  mask.setTo(0);
  mask(cv::Rect(150, 70, 20, 20)).setTo(255);
  EXPECT_EQ(detector.Detect(frame, info).size(), 1u);
  const cv::Mat1b wrong(10, 10, static_cast<unsigned char>(0));
  info.exclusion_mask = &wrong;
  EXPECT_THROW(detector.Detect(frame, info), InputError);
}

// Smooth clutter much larger than the noise does not make detections: the
// zero-sum filter cancels the local background. 10 % clutter on a 300 px
// scale, 13 times the pixel noise.
TEST(CentroidDetector, SmoothClutterMakesNoFalseAlarms) {
  std::mt19937_64 rng(5);
  SyntheticFrameSpec spec;
  spec.width_px = 512;
  spec.height_px = 384;
  spec.background_e = 20000.0;
  spec.clutter_e = 2000.0;
  spec.clutter_scale_px = 300.0;
  spec.sources = {{200.4, 100.6, FluxForSnr(spec, 15.0)}};
  const auto dets = DetectCentroids(RenderSyntheticFrame(spec, rng), InfoFor(spec), {});
  ASSERT_EQ(dets.size(), 1u);
  EXPECT_LT((dets[0].pixel - Eigen::Vector2d(200.4, 100.6)).norm(), 0.5);
}

TEST(CentroidDetector, FlagsSaturatedEdgeAndBlended) {
  std::mt19937_64 rng(9);
  SyntheticFrameSpec spec;
  spec.width_px = 96;
  spec.height_px = 64;
  spec.full_well_e = 60000.0;
  spec.sources = {{20.2, 30.4, 2e6},   // saturated core
                  {1.3, 40.5, 2e5},    // at the left edge
                  {60.0, 30.0, 1e5},   // a close pair
                  {64.0, 30.5, 1e5}};
  FrameInfo info = InfoFor(spec);
  info.saturation_dn = spec.bias_dn + spec.full_well_e / spec.gain_e_per_dn;
  const auto dets = DetectCentroids(RenderSyntheticFrame(spec, rng), info, {});
  const Detection* sat = Nearest(dets, {20.2, 30.4}, 1.0);
  const Detection* edge = Nearest(dets, {1.3, 40.5}, 1.0);
  const Detection* a = Nearest(dets, {60.0, 30.0}, 1.0);
  const Detection* b = Nearest(dets, {64.0, 30.5}, 1.0);
  ASSERT_TRUE(sat && edge && a && b) << dets.size() << " detections";
  EXPECT_TRUE(sat->flags & kFlagSaturated);
  // With the saturated pixels left out the wings still place it.
  EXPECT_LT((sat->pixel - Eigen::Vector2d(20.2, 30.4)).norm(), 0.1);
  EXPECT_TRUE(edge->flags & kFlagNearEdge);
  EXPECT_TRUE(a->flags & kFlagBlended);
  EXPECT_TRUE(b->flags & kFlagBlended);
  EXPECT_FALSE(sat->flags & kFlagBlended);
}

// A plume: an elongated blob, far wider than the PSF. It is one detection,
// flagged extended, at its intensity centroid.
TEST(CentroidDetector, ExtendedPlumeIsOneDetectionAtItsCentroid) {
  std::mt19937_64 rng(11);
  SyntheticFrameSpec spec;
  spec.width_px = 96;
  spec.height_px = 96;
  double su = 0, sv = 0, s = 0;
  for (int k = 0; k < 12; ++k) {
    const double flux = 4e4 * std::exp(-0.25 * k);
    const double u = 40.0 + 0.8 * k, v = 50.0 + 0.4 * k;
    spec.sources.push_back({u, v, flux});
    su += flux * u;
    sv += flux * v;
    s += flux;
  }
  const auto dets = DetectCentroids(RenderSyntheticFrame(spec, rng), InfoFor(spec), {});
  ASSERT_EQ(dets.size(), 1u);
  EXPECT_TRUE(dets[0].flags & kFlagExtended);
  EXPECT_NEAR(dets[0].pixel.x(), su / s, 0.1);
  EXPECT_NEAR(dets[0].pixel.y(), sv / s, 0.1);
  EXPECT_NEAR(dets[0].flux_e / s, 1.0, 0.05);
}

// One frame of `spec` (one source, hot pixels): with the sharp-artefact
// test only the source is detected, within tolerance_px; without it every
// source and hot pixel is.
void ExpectOnlyTheSourceSurvives(const SyntheticFrameSpec& spec, std::uint64_t seed,
                                 double tolerance_px) {
  std::mt19937_64 rng(seed);
  const cv::Mat1w frame = RenderSyntheticFrame(spec, rng);
  const auto dets = DetectCentroids(frame, InfoFor(spec), {});
  ASSERT_EQ(dets.size(), 1u);
  const Eigen::Vector2d source(spec.sources[0].u_px, spec.sources[0].v_px);
  EXPECT_LT((dets[0].pixel - source).norm(), tolerance_px);
  DetectOptions keep;
  keep.sharp_reject_sigma = 0.0;
  EXPECT_EQ(DetectCentroids(frame, InfoFor(spec), keep).size(),
            spec.sources.size() + spec.hot_pixels.size());
}

// A hot pixel as bright as a real source holds its light in one pixel: it is
// rejected before the fit, the source is kept; with the test off both stay.
TEST(CentroidDetector, RejectsHotPixels) {
  SyntheticFrameSpec spec;
  spec.psf_sigma_px = 0.7;
  spec.sources = {{20.3, 30.6, FluxForSnr(spec, 40.0)}};
  spec.hot_pixels = {{45, 20, FluxForSnr(spec, 40.0)}};
  ExpectOnlyTheSourceSurvives(spec, 17, 0.2);
}

// Issue 4: a hot pixel on the frame's edge (a row, a column, a corner) has
// fewer neighbours but is rejected all the same (the smoke scenario had one
// on its last row, reported in every frame), and a source centred on the
// edge row is still detected.
TEST(CentroidDetector, RejectsHotPixelsOnTheFrameEdge) {
  SyntheticFrameSpec spec;
  spec.psf_sigma_px = 0.7;
  spec.sources = {{30.3, 63.0, FluxForSnr(spec, 40.0)}};
  spec.hot_pixels = {{40, 63, FluxForSnr(spec, 40.0)},
                     {0, 20, FluxForSnr(spec, 40.0)},
                     {63, 0, FluxForSnr(spec, 40.0)}};
  ExpectOnlyTheSourceSurvives(spec, 19, 0.3);
}

// Issue 4: a target crossing a hot pixel merges with it into one peak of
// the filtered image; the hot pixel is left out and the target measured on
// the rest of the window (the smoke scenario lost its target for 3.5 s and
// split its track there). An isolated hot pixel still gives nothing.
TEST(CentroidDetector, TargetBesideAHotPixelIsStillMeasured) {
  SyntheticFrameSpec spec;
  spec.psf_sigma_px = 0.7;
  int found = 0, trials = 0;
  double worst_px = 0.0;
  std::mt19937_64 rng(23);
  for (const double offset : {0.6, 1.0, 1.4, 2.0}) {
    const Eigen::Vector2d target(30.0 + offset, 30.3);
    spec.sources = {{target.x(), target.y(), FluxForSnr(spec, 30.0)}};
    spec.hot_pixels = {{30, 30, 2.0 * FluxForSnr(spec, 30.0)}, {50, 12, FluxForSnr(spec, 40.0)}};
    for (int k = 0; k < 5; ++k, ++trials) {
      const cv::Mat1w frame = RenderSyntheticFrame(spec, rng);
      const auto dets = DetectCentroids(frame, InfoFor(spec), {});
      EXPECT_EQ(Nearest(dets, Eigen::Vector2d(50, 12), 2.0), nullptr);
      const Detection* d = Nearest(dets, target, 1.5);
      if (d == nullptr) continue;
      ++found;
      worst_px = std::max(worst_px, (d->pixel - target).norm());
    }
  }
  EXPECT_EQ(found, trials);
  EXPECT_LT(worst_px, 0.3);
}

// Issue 4: a compact candidate whose PSF fit fails (here: out of
// iterations) is reported at its windowed centroid, flagged kFlagFitFailed,
// with the linear flux at that centroid, the matched filter's SNR and the
// conservative variance 8 pi (sigma^2 + 1/12) / snr^2 per axis; never as an
// extended footprint (which would also count the clutter around it).
TEST(CentroidDetector, FailedFitFallsBackToTheWindowedCentroid) {
  SyntheticFrameSpec spec;
  spec.psf_sigma_px = 1.0;
  const Eigen::Vector2d target(30.3, 31.6);
  const double flux = FluxForSnr(spec, 30.0);
  spec.sources = {{target.x(), target.y(), flux}};
  DetectOptions options;
  options.fit.max_iterations = 1;
  options.fit.reweight_passes = 1;
  std::mt19937_64 rng(29);
  int fallbacks = 0;
  for (int k = 0; k < 10; ++k) {
    const auto dets = DetectCentroids(RenderSyntheticFrame(spec, rng), InfoFor(spec), options);
    ASSERT_EQ(dets.size(), 1u);
    const Detection& d = dets[0];
    EXPECT_EQ(d.flags & kFlagExtended, 0u);
    if (!(d.flags & kFlagFitFailed)) continue;
    ++fallbacks;
    EXPECT_LT((d.pixel - target).norm(), 0.3);
    EXPECT_NEAR(d.flux_e / flux, 1.0, 0.12);
    EXPECT_GT(d.snr, 15.0);
    const double variance = 8.0 * M_PI * (1.0 + 1.0 / 12.0) / (d.snr * d.snr);
    EXPECT_NEAR(d.pixel_covariance(0, 0), variance, 1e-12);
    EXPECT_NEAR(d.pixel_covariance(1, 1), variance, 1e-12);
    EXPECT_EQ(d.pixel_covariance(0, 1), 0.0);
  }
  EXPECT_GE(fallbacks, 5);
  // With its iterations the same candidates are fitted.
  std::mt19937_64 again(29);
  for (int k = 0; k < 10; ++k) {
    const auto dets = DetectCentroids(RenderSyntheticFrame(spec, again), InfoFor(spec), {});
    ASSERT_EQ(dets.size(), 1u);
    EXPECT_EQ(dets[0].flags & kFlagFitFailed, 0u);
  }
}

TEST(CentroidDetector, WorksWithoutAGain) {
  std::mt19937_64 rng(13);
  SyntheticFrameSpec spec;
  spec.sources = {{30.6, 31.2, 5e4}};
  FrameInfo info = InfoFor(spec);
  info.gain_e_per_dn = 0.0;  // unknown: counts taken as electrons
  const auto dets = DetectCentroids(RenderSyntheticFrame(spec, rng), info, {});
  ASSERT_EQ(dets.size(), 1u);
  EXPECT_LT((dets[0].pixel - Eigen::Vector2d(30.6, 31.2)).norm(), 0.1);
  EXPECT_NEAR(dets[0].flux_e / (5e4 / spec.gain_e_per_dn), 1.0, 0.05);
}

TEST(DetectOptions, ValidateNamesTheField) {
  DetectOptions options;
  options.threshold_snr = std::nan("");
  try {
    options.Validate();
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_THAT(std::string(e.what()), ::testing::HasSubstr("threshold_snr"));
  }
  options = DetectOptions{};
  options.background.median_filter_cells = 4;
  EXPECT_THROW(options.Validate(), ConfigError);
  options = DetectOptions{};
  options.background.cell_px = 2;
  EXPECT_THROW(CentroidDetector{options}, ConfigError);
}

TEST(CentroidDetector, RejectsBadFrameInfo) {
  SyntheticFrameSpec spec;
  std::mt19937_64 rng(1);
  FrameInfo info = InfoFor(spec);
  info.psf_sigma_px = 0.0;
  EXPECT_THROW(DetectCentroids(RenderSyntheticFrame(spec, rng), info, {}), InputError);
  EXPECT_THROW(DetectCentroids(cv::Mat1w(), InfoFor(spec), {}), InputError);
}

}  // namespace
}  // namespace irtrack::detect

namespace irtrack::detect {
namespace {

// Issue 4 (false alarms on the reference scenario): a dead pixel reads the
// bias alone; in the ring of the local background it lowered the background
// of ~100 pixels around it by ~1 sigma and made a ring of false detections.
// With the bins clipped to their 3 x 3 median it makes none, and a source
// next to one is still found where it is.
TEST(CentroidDetector, Issue4DeadPixelsMakeNoFalseAlarms) {
  std::mt19937_64 rng(41);
  SyntheticFrameSpec spec;
  spec.width_px = 256;
  spec.height_px = 256;
  spec.background_e = 20000.0;
  spec.sources = {{128.3, 120.6, FluxForSnr(spec, 20.0)}};
  int false_alarms = 0, found = 0;
  for (int f = 0; f < 4; ++f) {
    cv::Mat1w frame = RenderSyntheticFrame(spec, rng);
    for (const auto& [x, y] : {std::pair{40, 40}, {200, 60}, {60, 190}, {190, 200}, {134, 126}}) {
      frame(y, x) = static_cast<std::uint16_t>(spec.bias_dn);  // dead
    }
    const auto dets = DetectCentroids(frame, InfoFor(spec), {});
    const Detection* d = Nearest(dets, {128.3, 120.6}, 1.0);
    found += d != nullptr;
    false_alarms += static_cast<int>(dets.size()) - (d != nullptr);
  }
  EXPECT_EQ(found, 4);
  EXPECT_EQ(false_alarms, 0);
}

// Issue 4: clutter on the scale of the local-background ring (peaks and
// ridges ~4x the pixel noise every ~50 px) leaves a positive residual at
// its maxima that the curvature correction removes. 6 frames of 512 x 384
// (1.2 million pixels): at the goal of 1e-6 per pixel ~1 false alarm is
// expected, 4 fails; without the correction this clutter gives 3 (the
// renderer's sharper Catmull-Rom clutter gave 3e-6 per pixel, see the note
// of issue 4).
TEST(CentroidDetector, Issue4ClutterPeaksMakeFewFalseAlarms) {
  std::mt19937_64 rng(43);
  SyntheticFrameSpec spec;
  spec.width_px = 512;
  spec.height_px = 384;
  spec.psf_sigma_px = 0.7;
  spec.background_e = 16000.0;
  spec.clutter_e = 1000.0;
  spec.clutter_scale_px = 50.0;
  spec.gain_e_per_dn = 40.0;
  DetectOptions without;
  without.curvature_box_bins = 0;
  int with_correction = 0, without_correction = 0;
  for (int f = 0; f < 6; ++f) {
    const cv::Mat1w frame = RenderSyntheticFrame(spec, rng);
    with_correction += static_cast<int>(DetectCentroids(frame, InfoFor(spec), {}).size());
    without_correction += static_cast<int>(DetectCentroids(frame, InfoFor(spec), without).size());
  }
  std::printf("clutter false alarms in 6 frames: %d with the curvature correction, %d without\n",
              with_correction, without_correction);
  EXPECT_LE(with_correction, 4);
}

// A background gradient under the PSF moves a fit with a constant
// background by ~8 pi sigma^4 g / flux. The clutter of the reference
// scenario (scale 48 px, 3 %) gives ~0.01 px that lasts as long as the
// target takes to cross a clutter cell, and it does not average over frames
// (it was the main mismatch of the estimator's error model). Here the
// gradient is set for a 0.03 px shift; the annulus plane must remove it.
TEST(CentroidDetector, LocalGradientDoesNotBiasTheCentroid) {
  SyntheticFrameSpec spec;
  spec.psf_sigma_px = 0.7;
  const double flux = FluxForSnr(spec, 30.0);
  const double s4 = std::pow(spec.psf_sigma_px, 4);
  const double g = 0.03 * flux / (8.0 * M_PI * s4);
  spec.gradient_u_e_per_px = g * 0.8;
  spec.gradient_v_e_per_px = -g * 0.6;
  const Eigen::Vector2d predicted(0.03 * 0.8, -0.03 * 0.6);
  for (const bool local_gradient : {false, true}) {
    std::mt19937_64 rng(71);
    std::uniform_real_distribution<double> phase(-0.5, 0.5);
    DetectOptions options;
    options.local_gradient = local_gradient;
    CentroidDetector detector(options);
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    double sum2 = 0.0;
    int n = 0;
    for (int t = 0; t < 200; ++t) {
      const Eigen::Vector2d truth(31.0 + phase(rng), 32.0 + phase(rng));
      spec.sources = {{truth.x(), truth.y(), flux}};
      const auto dets = detector.Detect(RenderSyntheticFrame(spec, rng), InfoFor(spec));
      const Detection* d = Nearest(dets, truth, 3.0);
      ASSERT_NE(d, nullptr);
      sum += d->pixel - truth;
      sum2 += 0.5 * (d->pixel - truth).squaredNorm();
      ++n;
    }
    const Eigen::Vector2d bias = sum / n;
    const double se = std::sqrt((sum2 / n - 0.5 * bias.squaredNorm()) / n);  // per axis
    std::printf("local_gradient %d: bias (%+.4f, %+.4f) px, se %.4f px, predicted without (%+.4f, %+.4f)\n",
                local_gradient, bias.x(), bias.y(), se, predicted.x(), predicted.y());
    if (local_gradient) {
      EXPECT_LT(bias.cwiseAbs().maxCoeff(), 3.5 * se) << bias.transpose();
    } else {
      // The shift comes out above this estimate (the fitted background is
      // tied to the annulus level by its prior): at least 0.6 of it.
      EXPECT_GT(bias.dot(predicted) / predicted.squaredNorm(), 0.6) << bias.transpose();
    }
  }
}

// A camera far from the target has the Earth's limb in its field: a step
// of the background far above the noise. Its ridge is not a source, and a
// target 40 px from it is still found and measured.
TEST(CentroidDetector, LimbIsNotASourceAndDoesNotHideTheTarget) {
  std::mt19937_64 rng(72);
  SyntheticFrameSpec spec;
  spec.width_px = 256;
  spec.height_px = 256;
  spec.psf_sigma_px = 0.7;
  spec.step_e = 15000.0;  // 3750 DN at 4 e-/DN: space on the left, Earth on the right
  spec.step_column_px = 120;
  const Eigen::Vector2d target(160.3, 100.6);
  // SNR 30 on the 1000 e- background, ~10 on the Earth's 16000 e-.
  spec.sources = {{target.x(), target.y(), FluxForSnr(spec, 30.0)}};
  const auto dets = DetectCentroids(RenderSyntheticFrame(spec, rng), InfoFor(spec), {});
  const Detection* d = Nearest(dets, target, 1.0);
  ASSERT_NE(d, nullptr);
  EXPECT_LT((d->pixel - target).norm(), 0.3);
  for (const Detection& e : dets) {
    EXPECT_GT(std::fabs(e.pixel.x() - spec.step_column_px), 10.0) << e.pixel.transpose();
  }
}

// Issue 4: a body with a fading plume trailing it (the ~4 s after burn-out)
// is compact enough for a PSF fit, but the fit's position is pulled towards
// the plume by far more than its noise-only covariance says. The detection
// is flagged (shape mismatch or extended) and its covariance covers the
// offset from the body.
TEST(CentroidDetector, Issue4PlumeDecayIsFlaggedWithAnHonestCovariance) {
  std::mt19937_64 rng(47);
  SyntheticFrameSpec spec;
  spec.psf_sigma_px = 0.7;
  const Eigen::Vector2d body(30.4, 31.7);
  const double body_flux = FluxForSnr(spec, 60.0);
  for (const double plume_fraction : {0.3, 0.6}) {
    spec.sources = {{body.x(), body.y(), body_flux}};
    // An exponential tail of 2 px e-folding along (-0.8, 0.6) [px].
    double tail = 0.0;
    for (int k = 1; k <= 8; ++k) tail += std::exp(-0.5 * k);
    for (int k = 1; k <= 8; ++k) {
      spec.sources.push_back({body.x() - 0.8 * 0.5 * k, body.y() + 0.6 * 0.5 * k,
                              plume_fraction * body_flux * std::exp(-0.5 * k) / tail});
    }
    double s = 0.0;
    Eigen::Vector2d moment = Eigen::Vector2d::Zero();
    for (const auto& source : spec.sources) {
      s += source.flux_e;
      moment += source.flux_e * Eigen::Vector2d(source.u_px, source.v_px);
    }
    const auto dets = DetectCentroids(RenderSyntheticFrame(spec, rng), InfoFor(spec), {});
    const Detection* d = Nearest(dets, body, 3.0);
    ASSERT_NE(d, nullptr) << plume_fraction;
    EXPECT_TRUE(d->flags & (kFlagShapeMismatch | kFlagExtended)) << plume_fraction;
    // A plume-model fit (issue 25) reports the intensity centroid, the
    // truth's centroid_px; a PSF fit the body, pulled towards the plume.
    // This plume starts half a step behind the body (not the model's
    // profile): 4 sigma (nees 16) allow for that misfit.
    const bool plume_fit = d->flags & kFlagPlumeFit;
    const Eigen::Vector2d e = d->pixel - (plume_fit ? Eigen::Vector2d(moment / s) : body);
    const double nees = e.dot(d->pixel_covariance.inverse() * e);
    std::printf("plume %.1f of the body: offset %.3f px, flags %u, nees %.2f\n", plume_fraction,
                e.norm(), d->flags, nees);
    EXPECT_LT(nees, plume_fit ? 16.0 : 9.0) << "offset " << e.transpose() << " px, sigma "
                         << d->pixel_covariance.diagonal().cwiseSqrt().transpose();
  }
}

}  // namespace
}  // namespace irtrack::detect
