// SPDX-License-Identifier: MIT
#include "detect/burnout.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace irtrack::detect {
namespace {

constexpr double kFrameRateHz = 10.0;

// A plume signature: bright and slowly varying during boost, three decades
// dimmer after burn-out (between frames), 10 % log-normal scintillation.
std::vector<Detection> Signature(int frames, double burnout_s, std::mt19937_64& rng,
                                 double drop_decades = 3.0) {
  std::normal_distribution<double> jitter(0.0, 0.1);
  std::vector<Detection> out;
  for (int f = 0; f < frames; ++f) {
    Detection d;
    d.frame_index = f;
    d.t_s = 100.0 + f / kFrameRateHz;
    const double level = d.t_s < burnout_s ? 6.0 + 0.2 * std::sin(0.05 * f) : 6.0 - drop_decades;
    d.flux_e = std::pow(10.0, level + jitter(rng) / std::log(10.0));
    d.pixel = Eigen::Vector2d(100 + 0.2 * f, 50);
    out.push_back(d);
  }
  return out;
}

TEST(Burnout, RecoveredWithinTwoFrames) {
  std::mt19937_64 rng(1);
  for (const double burnout_s : {112.34, 127.0, 140.96}) {
    const auto series = Signature(600, burnout_s, rng);
    const BurnoutEstimate b = EstimateBurnoutFromSeries(series, BurnoutOptions{});
    ASSERT_TRUE(b.found);
    EXPECT_EQ(b.method, "log_flux_step");
    EXPECT_LT(std::fabs(b.t_s - burnout_s), 2.0 / kFrameRateHz) << burnout_s;
    // The step is between two frames: sigma = spacing / sqrt(12).
    EXPECT_NEAR(b.sigma_s, 0.1 / std::sqrt(12.0), 1e-9);
    EXPECT_NEAR(b.drop_log10, 3.0, 0.1);
    EXPECT_EQ(b.first_dim_frame, b.last_bright_frame + 1);
  }
}

// Issue 25 (paper_dark_body.yaml): the plume rises by three decades as it
// climbs out of the absorbing air, holds its plateau, fades with a 0.5 s
// e-folding time after the cut-off into a body heated by the air at 2 % of
// it. The step fit splits between plateau and glow, deep in the fade; the
// knee walks back to the cut-off frame against the local level, not the
// boost's median (which the burn-through puts decades below the plateau:
// the old walk stopped 2.5 s late), and the sub-frame fit times it.
TEST(Burnout, KneeOfAFadeIntoAGlowingBodyAfterABurnThrough) {
  constexpr double kCutS = 84.93;
  constexpr double kExposureS = 0.05;
  // A steady glow at 2 % of the plateau; one at 5 % that dims as the body
  // climbs (e-folding 7 s) over a longer track (the step then falls deep in
  // the glow: seen at 95 s for a cut-off at 86.6 s before the top search).
  struct Case {
    double glow_e, glow_fold_s, end_s;
  };
  for (const Case c : {Case{1.3e5, 1e9, 100.0}, Case{4e5, 7.0, 130.0}}) {
    std::mt19937_64 rng(25);
    std::normal_distribution<double> noise(0.0, 0.002);
    std::vector<Detection> series;
    for (int f = 370; f < static_cast<int>(c.end_s * kFrameRateHz); ++f) {
      Detection d;
      d.frame_index = f;
      d.t_s = f / kFrameRateHz;
      // The plateau seen through the air: T = exp(-50 exp(-h / 4 km)) with
      // h = 7.3 t^2 [m] (18 km at 50 s), a frame's flux its exposure's mean.
      const double ts = d.t_s - 0.5 * kExposureS;
      double flux = 0.0;
      for (int k = 0; k < 50; ++k) {
        const double t = ts + (k + 0.5) / 50.0 * kExposureS;
        const double h = 7.3 * t * t;
        const double plume = t < kCutS ? 1.0 : std::exp(-(t - kCutS) / 0.5);
        const double glow = t < kCutS ? 0.0 : c.glow_e * std::exp(-(t - kCutS) / c.glow_fold_s);
        flux += (7.4e6 * plume * std::exp(-50.0 * std::exp(-h / 4000.0)) + glow) / 50.0;
      }
      d.flux_e = flux * std::exp(noise(rng));
      d.snr = 500.0;
      d.pixel = Eigen::Vector2d(100 + 0.2 * f, 50);
      series.push_back(d);
    }
    BurnoutOptions options;
    options.integration_time_s = kExposureS;
    const BurnoutEstimate b = EstimateBurnoutFromSeries(series, options);
    ASSERT_TRUE(b.found) << c.glow_e;
    EXPECT_EQ(b.method, "subframe_flux") << c.glow_e;
    EXPECT_NEAR(b.t_s, kCutS, 0.01) << c.glow_e;
    EXPECT_LT(b.last_bright_frame, 851) << c.glow_e;
  }
}

TEST(Burnout, GapAtTheStepWidensTheUncertainty) {
  std::mt19937_64 rng(2);
  auto series = Signature(400, 120.0, rng);
  // Frames 195..204 are missing: the step is somewhere in the gap.
  series.erase(series.begin() + 195, series.begin() + 205);
  const BurnoutEstimate b = EstimateBurnoutFromSeries(series, BurnoutOptions{});
  ASSERT_TRUE(b.found);
  EXPECT_NEAR(b.sigma_s, 1.1 / std::sqrt(12.0), 1e-9);
  EXPECT_LT(std::fabs(b.t_s - 120.0), 1.1 / 2);
}

TEST(Burnout, NoDropIsNotABurnout) {
  std::mt19937_64 rng(3);
  const auto series = Signature(300, 1e9, rng);  // never burns out
  EXPECT_FALSE(EstimateBurnoutFromSeries(series, BurnoutOptions{}).found);
  // A drop smaller than min_drop_log10 neither.
  const auto small = Signature(300, 115.0, rng, 0.5);
  EXPECT_FALSE(EstimateBurnoutFromSeries(small, BurnoutOptions{}).found);
}

TEST(Burnout, JoinsTheTrackThatContinuesAfterTheJump) {
  std::mt19937_64 rng(4);
  const auto series = Signature(400, 120.0, rng);
  // The plume's track ends at burn-out; the body's starts 3 px away.
  Track plume{1, "cam", {series.begin(), series.begin() + 200}};
  Track body{2, "cam", {series.begin() + 203, series.end()}};
  for (auto& d : body.detections) d.pixel += Eigen::Vector2d(3.0, 0.0);
  Track other{3, "cam", {series.begin(), series.begin() + 50}};
  for (auto& d : other.detections) {
    d.pixel += Eigen::Vector2d(500.0, 0.0);
    d.flux_e *= 1e-3;
  }
  const BurnoutEstimate b = EstimateBurnout({plume, body, other}, BurnoutOptions{});
  ASSERT_TRUE(b.found);
  EXPECT_EQ(b.track_ids, (std::vector<int>{1, 2}));
  EXPECT_LT(std::fabs(b.t_s - 120.0), 0.2);
}

// Re-entry heating makes the body brighter near impact than the plume was:
// the brightest detection is then not the boost's, and the plume's track
// ended where its centroid jumped to the body, 7 px away.
TEST(Burnout, BrightReentryDoesNotHideTheBoostDrop) {
  std::mt19937_64 rng(6);
  const auto series = Signature(400, 120.0, rng);
  Track plume{1, "cam", {series.begin(), series.begin() + 205}};
  Track body{2, "cam", {series.begin() + 206, series.end()}};
  for (size_t k = 0; k < body.detections.size(); ++k) {
    Detection& d = body.detections[k];
    d.pixel += Eigen::Vector2d(5.0, 5.0);
    if (k + 20 >= body.detections.size()) d.flux_e = 1e8;  // heating at the end
  }
  const BurnoutEstimate b = EstimateBurnout({body, plume}, BurnoutOptions{});
  ASSERT_TRUE(b.found);
  EXPECT_EQ(b.method, "log_flux_step");
  EXPECT_EQ(b.track_ids, (std::vector<int>{1, 2}));
  EXPECT_LT(std::fabs(b.t_s - 120.0), 0.2);
}

// A fragment of the Earth's limb that flickers bright and dims again makes
// a short track with a bigger drop than the boost's; the target's chain is
// the one that is followed for minutes after its drop.
TEST(Burnout, ShortFlickerWithABiggerDropIsNotTheBurnout) {
  std::mt19937_64 rng(7);
  const auto series = Signature(600, 120.0, rng, 2.0);
  Track target{1, "cam", series};
  Track flicker{2, "cam", {}};
  for (int f = 0; f < 20; ++f) {
    Detection d;
    d.frame_index = 30 + f;
    d.t_s = 103.0 + 0.1 * f;
    d.flux_e = f < 10 ? 1e7 : 1e3;
    d.pixel = Eigen::Vector2d(500.0, 600.0 + 0.5 * f);
    flicker.detections.push_back(d);
  }
  const BurnoutEstimate b = EstimateBurnout({flicker, target}, BurnoutOptions{});
  ASSERT_TRUE(b.found);
  EXPECT_EQ(b.track_ids, (std::vector<int>{1}));
  EXPECT_LT(std::fabs(b.t_s - 120.0), 0.2);
}

// The target's track broke where it passed the limb; the later piece starts
// bright (merged with the limb) and dims: a drop followed for longer than
// the boost's, but later. The boost's is the earliest drop followed for
// min_followed_s.
TEST(Burnout, TheEarliestFollowedDropIsTheBurnout) {
  std::mt19937_64 rng(8);
  const auto series = Signature(2000, 120.0, rng);
  Track before{1, "cam", {series.begin(), series.begin() + 1000}};  // to 200 s
  Track after{2, "cam", {series.begin() + 1200, series.end()}};     // from 220 s
  for (size_t k = 0; k < 50; ++k) after.detections[k].flux_e *= 300.0;
  const BurnoutEstimate b = EstimateBurnout({after, before}, BurnoutOptions{});
  ASSERT_TRUE(b.found);
  EXPECT_EQ(b.track_ids, (std::vector<int>{1}));
  EXPECT_LT(std::fabs(b.t_s - 120.0), 0.2);
}

TEST(Burnout, DarkBodyEndsTheTrack) {
  std::mt19937_64 rng(5);
  const auto series = Signature(200, 1e9, rng);
  Track plume{1, "cam", series};
  const BurnoutEstimate b = EstimateBurnout({plume}, BurnoutOptions{});
  ASSERT_TRUE(b.found);
  EXPECT_EQ(b.method, "track_end");
  EXPECT_NEAR(b.t_s, series.back().t_s + 0.05, 1e-9);
  EXPECT_FALSE(EstimateBurnout({}, BurnoutOptions{}).found);
}

}  // namespace
}  // namespace irtrack::detect
