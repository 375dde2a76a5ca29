// SPDX-License-Identifier: MIT
#include "render/noise.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

namespace irtrack::render {
namespace {

TEST(FastLog, MatchesLogToFloatPrecision) {
  double worst = 0.0;
  for (int i = 0; i < 200000; ++i) {
    const float x = std::ldexp(1.0f + i / 200000.0f, (i % 50) - 25);
    worst = std::max(worst, std::abs(FastLog(x) - std::log(static_cast<double>(x))));
  }
  // Absolute error: the series is exact to 3e-10 and float rounding of
  // e ln2 + log(m) (|value| <= 18) adds a few ulp of 1e-6.
  EXPECT_LT(worst, 4e-6);
  EXPECT_EQ(FastLog(1.0f), 0.0f);
}

TEST(FastSinCosTurns, MatchesSinCos) {
  double worst = 0.0;
  for (int i = 0; i < 100000; ++i) {
    const float t = i / 100000.0f;
    float s = 0.0f, c = 0.0f;
    FastSinCosTurns(t, &s, &c);
    const double a = 2.0 * std::numbers::pi * t;
    worst = std::max({worst, std::abs(s - std::sin(a)), std::abs(c - std::cos(a))});
  }
  EXPECT_LT(worst, 3e-7);
}

TEST(RowNormals, VectorKernelEqualsScalarPathBitForBit) {
  const PhiloxKey key = KeyFor(11, "cam", Stream::kPixelNoise);
  for (int width : {1, 7, 64, 1280, 1283}) {
    const int nb = (width + 3) / 4;
    std::vector<float> z(4 * nb);
    RowNormals(key, 1000, 42, nb, z.data());
    for (int x = 0; x < 4 * nb; ++x) {
      ASSERT_EQ(z[x], PixelNormal(key, 1000, 42, nb, x)) << "width " << width << " x " << x;
    }
  }
}

TEST(RowNormals, HasStandardNormalMoments) {
  const PhiloxKey key = KeyFor(3, "cam", Stream::kPixelNoise);
  const int nb = 320, rows = 960;
  std::vector<float> z(4 * nb);
  double n = 0, s1 = 0, s2 = 0, s3 = 0, s4 = 0, beyond4 = 0;
  for (int y = 0; y < rows; ++y) {
    RowNormals(key, static_cast<std::uint32_t>(y * nb), 0, nb, z.data());
    for (float v : z) {
      n += 1;
      s1 += v;
      s2 += v * v;
      s3 += v * v * v;
      s4 += v * v * v * v;
      beyond4 += std::abs(v) > 4.0f ? 1 : 0;
    }
  }
  const double mean = s1 / n, var = s2 / n - mean * mean;
  // 1.2 M samples: standard errors 0.0009 (mean), 0.0013 (variance),
  // 0.0022 (skewness), 0.0044 (kurtosis).
  EXPECT_NEAR(mean, 0.0, 0.005);
  EXPECT_NEAR(var, 1.0, 0.006);
  EXPECT_NEAR(s3 / n, 0.0, 0.011);
  EXPECT_NEAR(s4 / n, 3.0, 0.025);
  // P(|z| > 4) = 6.3e-5: ~78 expected; the tails exist and are not inflated.
  EXPECT_GT(beyond4, 40);
  EXPECT_LT(beyond4, 130);
}

TEST(PoissonDraw, HasPoissonMeanAndVariance) {
  const PhiloxKey key = KeyFor(5, "cam", Stream::kPoisson);
  for (double mean : {0.3, 4.0, 9.99, 10.0, 57.0, 999.0}) {
    const int n = 200000;
    double s1 = 0, s2 = 0;
    for (int i = 0; i < n; ++i) {
      const double k = PoissonDraw(mean, key, static_cast<std::uint32_t>(i), 1);
      s1 += k;
      s2 += k * k;
    }
    const double m = s1 / n, v = s2 / n - m * m;
    // Standard errors: sqrt(mean / n) for the mean, ~mean sqrt(2 / n) for the variance.
    EXPECT_NEAR(m, mean, 5 * std::sqrt(mean / n)) << mean;
    EXPECT_NEAR(v, mean, 5 * mean * std::sqrt(2.0 / n) + 0.01) << mean;
  }
  EXPECT_EQ(PoissonDraw(0.0, key, 0, 0), 0u);
}

TEST(PoissonDraw, SmallMeanProbabilities) {
  // P(0) = exp(-mean) exactly (inversion).
  const PhiloxKey key = KeyFor(6, "cam", Stream::kPoisson);
  const int n = 400000;
  int zeros = 0;
  for (int i = 0; i < n; ++i) zeros += PoissonDraw(1.5, key, static_cast<std::uint32_t>(i), 0) == 0 ? 1 : 0;
  const double p = std::exp(-1.5);
  EXPECT_NEAR(zeros / static_cast<double>(n), p, 5 * std::sqrt(p * (1 - p) / n));
}

SensorChain TestChain() {
  SensorChain c;
  c.inv_gain_dn_per_e = 1.0f / 40.0f;
  c.bias_dn = 500.0f;
  c.read_noise_e = 30.0f;
  c.full_well_e = 6e5f;
  c.adc_max_dn = 16383.0f;
  c.gaussian_min_e = 1000.0f;
  return c;
}

TEST(QuantizeRow, NoiselessRoundsSaturatesAndClips) {
  SensorChain c = TestChain();
  c.noise = false;
  const std::vector<float> mean = {0.0f, 40.0f, 59.0f, 61.0f, 7e5f};
  const std::vector<std::int16_t> offset = {0, 0, 0, 0, 0};
  std::vector<std::uint16_t> out(mean.size());
  int low = -1;
  QuantizeRow(c, mean.data(), mean.data(), offset.data(), 1.0f, 5, out.data(), &low);
  EXPECT_EQ(low, 0);
  EXPECT_EQ(out[0], 500);
  EXPECT_EQ(out[1], 501);
  EXPECT_EQ(out[2], 501);  // 1.475 DN rounds down
  EXPECT_EQ(out[3], 502);  // 1.525 DN rounds up
  EXPECT_EQ(out[4], 500 + 15000);  // the full well, not 7e5 e-
  // A gain so high that the ADC clips first.
  c.inv_gain_dn_per_e = 1.0f;
  QuantizeRow(c, mean.data(), mean.data(), offset.data(), 1.0f, 5, out.data(), &low);
  EXPECT_EQ(out[4], 16383);
  // Negative counts clip at 0.
  c.bias_dn = 0.0f;
  const std::vector<std::int16_t> negative_offset = {-10, -10, -10, -10, -10};
  QuantizeRow(c, mean.data(), mean.data(), negative_offset.data(), 0.5f, 5, out.data(), &low);
  EXPECT_EQ(out[0], 0);
}

// Flat-field variance = (m + read^2) / gain^2 + 1/12 within 3 % (the issue's
// requirement; the sampling error of 1e6 pixels is 0.14 %), on the Gaussian
// and on the exact Poisson path.
TEST(QuantizeRow, FlatFieldVarianceIsShotPlusReadPlusQuantization) {
  for (const float m : {16500.0f, 600.0f, 40.0f}) {
    const SensorChain c = TestChain();
    const int width = 1024, rows = 1000, nb = width / 4;
    std::vector<float> mean(width, m), z(4 * nb);
    std::vector<std::int16_t> offset(width, 0);
    std::vector<std::uint16_t> out(width);
    const PhiloxKey noise = KeyFor(9, "flat", Stream::kPixelNoise);
    const PhiloxKey poisson = KeyFor(9, "flat", Stream::kPoisson);
    double s1 = 0, s2 = 0, n = 0;
    for (int y = 0; y < rows; ++y) {
      RowNormals(noise, static_cast<std::uint32_t>(y * nb), 0, nb, z.data());
      int low = 0;
      QuantizeRow(c, mean.data(), z.data(), offset.data(), 0.0f, width, out.data(), &low);
      if (low > 0) {
        FixLowSignalPixels(c, poisson, static_cast<std::uint32_t>(y * width), 0, mean.data(), z.data(),
                           offset.data(), 0.0f, width, out.data());
      }
      for (std::uint16_t v : out) {
        s1 += v;
        s2 += static_cast<double>(v) * v;
        n += 1;
      }
    }
    const double measured = s2 / n - (s1 / n) * (s1 / n);
    const double gain = 40.0;
    const double expected = (m + 30.0 * 30.0) / (gain * gain) + 1.0 / 12.0;
    EXPECT_NEAR(measured / expected, 1.0, 0.03) << "mean " << m << " e-";
    EXPECT_NEAR(s1 / n, 500.0 + m / gain, 0.01) << "mean " << m << " e-";
  }
}

// The row path draws each low-signal pixel's first block in chunks (vector
// Philox); every pixel must get exactly the draw PoissonDraw gives it alone,
// across chunk boundaries, for both the inversion (mean < 10) and the
// rejection (mean >= 10) branch, with pixels above gaussian_min_e untouched.
TEST(FixLowSignalPixels, EqualsOnePoissonDrawPerPixel) {
  SensorChain c = TestChain();
  c.inv_gain_dn_per_e = 1.0f;
  c.read_noise_e = 0.0f;
  const int width = 700;  // three chunks, the last partial
  std::vector<float> mean(width), z(width, 0.0f);
  // Runs of equal means (the per-mean caches hit) and changes (they miss).
  const float levels[] = {0.0f, 0.3f, 2.5f, 2.5f, 9.99f, 10.0f, 37.0f, 37.0f, 400.0f, 5000.0f};
  for (int x = 0; x < width; ++x) mean[x] = levels[(x / 3) % 10];
  std::vector<std::int16_t> offset(width, 0);
  std::vector<std::uint16_t> out(width, 7);
  const PhiloxKey poisson = KeyFor(11, "row", Stream::kPoisson);
  const std::uint32_t first = 123456;
  const long long frame = 4242;
  FixLowSignalPixels(c, poisson, first, frame, mean.data(), z.data(), offset.data(), 0.0f, width,
                     out.data());
  for (int x = 0; x < width; ++x) {
    if (!(mean[x] < c.gaussian_min_e)) {
      EXPECT_EQ(out[x], 7) << "pixel " << x << " is not low-signal";
      continue;
    }
    const std::uint32_t k = PoissonDraw(mean[x], poisson, first + x, frame);
    EXPECT_EQ(out[x], 500 + k) << "pixel " << x << " mean " << mean[x];
  }
}

}  // namespace
}  // namespace irtrack::render
