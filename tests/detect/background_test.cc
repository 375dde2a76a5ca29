// SPDX-License-Identifier: MIT
#include "detect/background.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/error.h"
#include "tests/detect/synthetic_frame.h"

namespace irtrack::detect {
namespace {

// sqrt(1 - 2 k phi(k) / (2 Phi(k) - 1)) at k = 3: 0.9865784 (evaluated with
// phi(3) = 0.00443184841, 2 Phi(3) - 1 = 0.99730020, from standard tables).
TEST(TruncatedGaussianStdRatio, ReferenceValue) {
  EXPECT_NEAR(TruncatedGaussianStdRatio(3.0), 0.9865784, 1e-6);
}

TEST(EstimateBackground, FlatFieldLevelAndNoise) {
  std::mt19937_64 rng(1);
  testing::SyntheticFrameSpec spec;
  spec.width_px = 640;
  spec.height_px = 480;
  spec.background_e = 2000.0;
  spec.read_noise_e = 20.0;
  spec.gain_e_per_dn = 2.0;
  spec.bias_dn = 100.0;
  const cv::Mat1w frame = testing::RenderSyntheticFrame(spec, rng);
  BackgroundMesh mesh;
  EstimateBackground(frame, BackgroundOptions{}, &mesh);
  EXPECT_EQ(mesh.cells_x(), 10);
  EXPECT_EQ(mesh.cells_y(), 8);
  const double level = spec.bias_dn + spec.background_e / spec.gain_e_per_dn;
  const double noise = std::sqrt(spec.background_e + spec.read_noise_e * spec.read_noise_e +
                                 spec.gain_e_per_dn * spec.gain_e_per_dn / 12.0) /
                       spec.gain_e_per_dn;
  for (int j = 0; j < mesh.cells_y(); ++j) {
    for (int i = 0; i < mesh.cells_x(); ++i) {
      // Level to 0.15 sigma (4096 pixels per cell: 0.02 sigma of noise,
      // plus the slight skew of Poisson counts); noise to 6 % (1024 pixel
      // differences per cell: 2.2 % rms, less after the 3x3 median).
      EXPECT_NEAR(mesh.level_dn()[j * 10 + i], level, 0.15 * noise);
      EXPECT_NEAR(mesh.noise_dn()[j * 10 + i] / noise, 1.0, 0.06);
    }
  }
}

// A gradient inside a cell does not inflate the noise; a bright source in a
// cell does not pull the level.
TEST(EstimateBackground, RobustToGradientsAndSources) {
  std::mt19937_64 rng(2);
  testing::SyntheticFrameSpec spec;
  spec.width_px = 256;
  spec.height_px = 256;
  spec.background_e = 20000.0;  // stays positive under the clutter
  spec.clutter_e = 3000.0;
  spec.clutter_scale_px = 200.0;
  spec.sources = {{100.0, 100.0, 1e6}};
  const cv::Mat1w frame = testing::RenderSyntheticFrame(spec, rng);
  BackgroundMesh mesh;
  EstimateBackground(frame, BackgroundOptions{}, &mesh);
  testing::SyntheticFrameSpec clean_spec = spec;
  clean_spec.sources.clear();
  clean_spec.noise = false;
  std::mt19937_64 same(2);  // same clutter draw
  const cv::Mat1w clean = testing::RenderSyntheticFrame(clean_spec, same);
  auto clean_level_e = [&](int x, int y) {
    return (clean(y, x) - spec.bias_dn) * spec.gain_e_per_dn;
  };
  // The shot noise follows the clutter (+-15 % in variance here), so 10 %.
  auto noise_at = [&](int x, int y) {
    return std::sqrt(clean_level_e(x, y) + 900.0 + 16.0 / 12.0) / spec.gain_e_per_dn;
  };
  EXPECT_NEAR(mesh.NoiseAt(100, 100) / noise_at(100, 100), 1.0, 0.1);
  EXPECT_NEAR(mesh.NoiseAt(30, 200) / noise_at(30, 200), 1.0, 0.1);
  // The level near the source follows the clutter, not the source: within
  // the bilinear mesh's curvature error (~1 % of the clutter).
  EXPECT_NEAR(mesh.LevelAt(100, 100), clean(100, 100), 0.01 * spec.clutter_e);
}

TEST(BackgroundOptions, Validate) {
  BackgroundOptions o;
  o.clip_sigma = 0.5;
  EXPECT_THROW(o.Validate(), ConfigError);
  o = BackgroundOptions{};
  o.bin_px = 0;
  EXPECT_THROW(o.Validate(), ConfigError);
  o = BackgroundOptions{};
  o.sample_step_px = 0;
  EXPECT_THROW(o.Validate(), ConfigError);
  EXPECT_THROW(EstimateBackground(cv::Mat1w(), BackgroundOptions{}, nullptr), InputError);
}

}  // namespace
}  // namespace irtrack::detect
