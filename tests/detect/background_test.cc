// SPDX-License-Identifier: MIT
#include "detect/background.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "core/error.h"
#include "tests/detect/synthetic_frame.h"

namespace irtrack::detect {
namespace {

// sqrt(1 - 2 k phi(k) / (2 Phi(k) - 1)) at k = 3: 0.9865784 (evaluated with
// phi(3) = 0.00443184841, 2 Phi(3) - 1 = 0.99730020, from standard tables).
TEST(TruncatedGaussianStdRatio, ReferenceValue) {
  EXPECT_NEAR(TruncatedGaussianStdRatio(3.0), 0.9865784, 1e-6);
}

// One clipping pass over rows with vector bodies and scalar tails, against
// double sums: this CPU's kernel, and the portable one in the *_baseline
// test run.
TEST(AccumulateClipped, MatchesDoubleSumsOverRowsWithTails) {
  std::mt19937_64 rng(5);
  std::normal_distribution<float> value(1000.0f, 20.0f);
  for (const int n : {1, 15, 16, 17, 37, 64, 100}) {
    std::vector<std::vector<float>> data(5, std::vector<float>(static_cast<size_t>(n)));
    std::vector<const float*> rows;
    for (auto& row : data) {
      for (float& v : row) v = value(rng);
      rows.push_back(row.data());
    }
    const float centre = 1003.0f, half = 30.0f;
    double sum = 0.0, sum2 = 0.0, count = 0.0;
    for (const auto& row : data) {
      for (const float v : row) {
        const double d = static_cast<double>(v - centre);
        if (d >= -half && d <= half) {
          sum += d;
          sum2 += d * d;
          ++count;
        }
      }
    }
    ClipSums sums;
    AccumulateClipped(rows.data(), static_cast<int>(rows.size()), n, centre, half, &sums);
    EXPECT_EQ(sums.count, count) << n;
    EXPECT_NEAR(sums.sum, sum, 1e-5 * sum2 + 1e-3) << n;
    EXPECT_NEAR(sums.sum2, sum2, 1e-5 * sum2) << n;
  }
  // No values (no rows, empty rows): the sums are unchanged.
  ClipSums sums{1.0, 2.0, 3.0};
  const float row[1] = {0.0f};
  const float* rows[1] = {row};
  AccumulateClipped(rows, 0, 1, 0.0f, 1.0f, &sums);
  AccumulateClipped(rows, 1, 0, 0.0f, 1.0f, &sums);
  EXPECT_EQ(sums.sum, 1.0);
  EXPECT_EQ(sums.sum2, 2.0);
  EXPECT_EQ(sums.count, 3.0);
}

// The k-th smallest equals std::nth_element's for buffers up to and beyond
// the 64 values the rank count takes, with ties and infinities.
TEST(SelectKth, MatchesNthElement) {
  std::mt19937_64 rng(9);
  std::uniform_int_distribution<int> level(-5, 5);  // many ties
  for (const int n : {1, 2, 9, 15, 16, 17, 25, 48, 49, 63, 64, 65, 100}) {
    for (int trial = 0; trial < 20; ++trial) {
      std::vector<float> values(static_cast<size_t>(n));
      for (float& v : values) v = 0.5f * static_cast<float>(level(rng));
      if (trial % 5 == 0) values[0] = std::numeric_limits<float>::infinity();
      if (trial % 5 == 1) values[static_cast<size_t>(n) - 1] = -std::numeric_limits<float>::infinity();
      for (const int k : {0, n / 2, n - 1}) {
        std::vector<float> expected = values, buffer = values;
        std::nth_element(expected.begin(), expected.begin() + k, expected.end());
        EXPECT_EQ(SelectKth(buffer.data(), n, k), expected[static_cast<size_t>(k)])
            << "n " << n << " k " << k << " trial " << trial;
      }
    }
  }
}

// The sorting-network median and MAD (up to 64 values, AVX-512) and the
// selection they replace agree exactly: with many ties, with continuous
// values, beyond 64 values (the selection's path).
TEST(MedianAndMad, MatchesTwoSelections) {
  std::mt19937_64 rng(13);
  std::uniform_int_distribution<int> level(-4, 4);
  std::normal_distribution<float> normal(1000.0f, 30.0f);
  for (int n = 1; n <= 70; ++n) {
    for (int trial = 0; trial < 12; ++trial) {
      std::vector<float> values(static_cast<size_t>(n));
      for (float& v : values) v = trial % 2 ? normal(rng) : 0.5f * static_cast<float>(level(rng));
      std::vector<float> sorted = values;
      const size_t k = static_cast<size_t>(n / 2);
      std::nth_element(sorted.begin(), sorted.begin() + k, sorted.end());
      const float median = sorted[k];
      for (float& v : sorted) v = std::fabs(v - median);
      std::nth_element(sorted.begin(), sorted.begin() + k, sorted.end());
      float m = 0.0f, mad = 0.0f;
      MedianAndMad(values.data(), n, &m, &mad);
      EXPECT_EQ(m, median) << "n " << n << " trial " << trial;
      EXPECT_EQ(mad, sorted[k]) << "n " << n << " trial " << trial;
    }
  }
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

namespace irtrack::detect {
namespace {

// Straightforward reference of the mesh statistics (the definition in
// detect/background.h): per cell, the kappa-sigma clipped mean of all bin
// means and the clipped standard deviation of the adjacent-pixel
// differences on every sample_step_px-th row over sqrt(2), in double
// precision, each started from the median and MAD of the evenly spread
// 7 x 7 subset `start`, then the 3 x 3 median over the cells.
void ReferenceClipped(const std::vector<double>& v, std::vector<double> w,
                      const BackgroundOptions& o, double* mean, double* sigma) {
  std::nth_element(w.begin(), w.begin() + w.size() / 2, w.end());
  double centre = w[w.size() / 2];
  for (double& x : w) x = std::fabs(x - centre);
  std::nth_element(w.begin(), w.begin() + w.size() / 2, w.end());
  double scale = std::max(1.482602218505602 * w[w.size() / 2], kQuantizationNoiseDn);
  const double ratio = TruncatedGaussianStdRatio(o.clip_sigma);
  for (int pass = 0; pass <= o.clip_iterations; ++pass) {
    double s1 = 0, s2 = 0, n = 0;
    for (const double x : v) {
      if (std::fabs(x - centre) > o.clip_sigma * scale) continue;
      s1 += x;
      s2 += x * x;
      ++n;
    }
    const double m = s1 / n;
    *sigma = std::sqrt(std::max(0.0, s2 / n - m * m) * n / (n - 1)) / ratio;
    centre = m;
    scale = std::max(*sigma, kQuantizationNoiseDn);
  }
  *mean = centre;
}

std::vector<float> Median3x3(const std::vector<float>& g, int nx, int ny) {
  std::vector<float> out(g.size());
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      std::vector<float> w;
      for (int b = std::max(0, j - 1); b <= std::min(ny - 1, j + 1); ++b)
        for (int a = std::max(0, i - 1); a <= std::min(nx - 1, i + 1); ++a) w.push_back(g[b * nx + a]);
      std::nth_element(w.begin(), w.begin() + w.size() / 2, w.end());
      out[j * nx + i] = w[w.size() / 2];
    }
  }
  return out;
}

// The optimized mesh (integer 2 x 2 bins, per-cell contiguous buffers,
// float partial sums) gives the reference statistics: level to 1e-3 of the
// noise and noise to 1e-4 (float rounding of ~1000-term sums is ~1e-6), on
// a frame with clutter, a source and hot pixels.
TEST(EstimateBackground, FastMeshMatchesTheReferenceStatistics) {
  std::mt19937_64 rng(3);
  testing::SyntheticFrameSpec spec;
  spec.width_px = 640;
  spec.height_px = 480;
  spec.background_e = 16000.0;
  spec.clutter_e = 1000.0;
  spec.clutter_scale_px = 100.0;
  spec.gain_e_per_dn = 40.0;
  spec.sources = {{300.2, 200.7, 2e5}};
  spec.hot_pixels = {{100, 100, 1e4}, {500, 300, 1e4}};
  const cv::Mat1w frame = testing::RenderSyntheticFrame(spec, rng);
  const BackgroundOptions o;
  BackgroundMesh mesh;
  EstimateBackground(frame, o, &mesh);
  const int nx = mesh.cells_x(), ny = mesh.cells_y();
  std::vector<float> level(nx * ny), noise(nx * ny);
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      const int x0 = mesh.edge_x_px()[i], x1 = mesh.edge_x_px()[i + 1];
      const int y0 = mesh.edge_y_px()[j], y1 = mesh.edge_y_px()[j + 1];
      std::vector<double> bins, diffs, bin_start, diff_start;
      auto bin_at = [&](int bx, int by) {
        const int x = 2 * bx, y = 2 * by;
        return 0.25 * (double(frame(y, x)) + frame(y, x + 1) + frame(y + 1, x) + frame(y + 1, x + 1));
      };
      const int bx0 = x0 / 2, bx1 = x1 / 2, by0 = y0 / 2, by1 = y1 / 2;
      for (int by = by0; by < by1; ++by)
        for (int bx = bx0; bx < bx1; ++bx) bins.push_back(bin_at(bx, by));
      // The noise's start subset lies on the sampled rows.
      int rows = 0;
      for (int y = y0 + o.sample_step_px / 2; y < y1; y += o.sample_step_px) ++rows;
      for (int a = 0; a < 7; ++a) {
        for (int b = 0; b < 7; ++b) {
          bin_start.push_back(bin_at(bx0 + (2 * b + 1) * (bx1 - bx0) / 14,
                                     by0 + (2 * a + 1) * (by1 - by0) / 14));
          const int y = y0 + o.sample_step_px / 2 +
                        std::min(rows - 1, (2 * a + 1) * rows / 14) * o.sample_step_px;
          const int x = x0 + (2 * b + 1) * (x1 - x0 - 1) / 14;
          diff_start.push_back(double(frame(y, x + 1)) - frame(y, x));
        }
      }
      for (int y = y0 + o.sample_step_px / 2; y < y1; y += o.sample_step_px)
        for (int x = x0; x + 1 < x1; ++x) diffs.push_back(double(frame(y, x + 1)) - frame(y, x));
      double m, s, dm, ds;
      ReferenceClipped(bins, bin_start, o, &m, &s);
      ReferenceClipped(diffs, diff_start, o, &dm, &ds);
      level[j * nx + i] = static_cast<float>(m);
      noise[j * nx + i] = static_cast<float>(ds / std::sqrt(2.0));
    }
  }
  level = Median3x3(level, nx, ny);
  noise = Median3x3(noise, nx, ny);
  for (int k = 0; k < nx * ny; ++k) {
    EXPECT_NEAR(mesh.level_dn()[k], level[k], 1e-3 * noise[k]) << "cell " << k;
    EXPECT_NEAR(mesh.noise_dn()[k] / noise[k], 1.0, 1e-4) << "cell " << k;
  }
}

}  // namespace
}  // namespace irtrack::detect
