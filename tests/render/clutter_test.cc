// SPDX-License-Identifier: MIT
#include "render/clutter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace irtrack::render {
namespace {

TEST(CatmullRomWeights, PartitionUnityAndInterpolateNodes) {
  for (double f = 0.0; f < 1.0; f += 0.1) {
    const auto w = CatmullRomWeights(f);
    EXPECT_NEAR(w[0] + w[1] + w[2] + w[3], 1.0, 1e-15);
    // Linear functions are reproduced: sum_k w_k (k - 1) = f.
    EXPECT_NEAR(-w[0] + w[2] + 2 * w[3], f, 1e-15);
  }
  const auto w0 = CatmullRomWeights(0.0);
  EXPECT_EQ(w0[1], 1.0);
  EXPECT_EQ(w0[0], 0.0);
}

TEST(ClutterField, UnitVarianceZeroMeanAndSmooth) {
  const ClutterField field(KeyFor(1, "cam", Stream::kClutter), 16.0, {0.0, 0.0});
  const ClutterFrame frame = field.Prepare(0.0, 640, 640);
  std::vector<float> row(640);
  double s1 = 0, s2 = 0, n = 0, step2 = 0;
  for (int y = 0; y < 640; ++y) {
    // 100 (1 + 0.01 c) - 100 = c (no clipping at 0 for |c| < 100).
    BackgroundRow(&frame, y, 0.01f, 100.0f, std::vector<std::int16_t>(640, 0).data(), 0.0f, -100.0f, 0,
                  640, 640, row.data());
    for (int x = 0; x < 640; ++x) {
      const double c = row[x];
      s1 += c;
      s2 += c * c;
      n += 1;
      if (x > 0) step2 += (c - row[x - 1]) * (c - row[x - 1]);
    }
  }
  // 40 x 40 independent nodes: the sample mean and variance scatter by ~0.03-0.05.
  EXPECT_NEAR(s1 / n, 0.0, 0.12);
  EXPECT_NEAR(s2 / n - (s1 / n) * (s1 / n), 1.0, 0.15);
  // Band-limited: the rms change from one pixel to the next is a small part
  // of the field's rms (white noise: sqrt 2; a 16 px grid: ~0.1).
  EXPECT_LT(std::sqrt(step2 / n), 0.15);
}

TEST(ClutterField, RowsMatchPointEvaluationAndDriftShiftsTheField) {
  const ClutterField field(KeyFor(2, "cam", Stream::kClutter), 48.0, {0.5, -0.25});
  const double t = 10.0;
  const ClutterFrame frame = field.Prepare(t, 200, 100);
  std::vector<float> row(200);
  const std::vector<std::int16_t> gain(200, 0);
  for (int y : {0, 37, 99}) {
    BackgroundRow(&frame, y, 0.01f, 1.0f, gain.data(), 0.0f, 0.0f, 0, 200, 200, row.data());
    for (int x : {0, 13, 199}) {
      EXPECT_NEAR(row[x], 1.0 + 0.01 * field.At(x, y, t), 1e-6);
      // Drift: the scene moved by (5, -2.5) px in 10 s.
      EXPECT_NEAR(field.At(x, y, t), field.At(x - 5.0, y + 2.5, 0.0), 1e-9);
    }
  }
}

TEST(ClutterField, DependsOnTheKey) {
  const ClutterField a(KeyFor(1, "sat1", Stream::kClutter), 48.0, {0.0, 0.0});
  const ClutterField b(KeyFor(1, "sat2", Stream::kClutter), 48.0, {0.0, 0.0});
  const ClutterField a2(KeyFor(1, "sat1", Stream::kClutter), 48.0, {0.0, 0.0});
  EXPECT_EQ(a.At(100.5, 33.0, 0.0), a2.At(100.5, 33.0, 0.0));
  EXPECT_NE(a.At(100.5, 33.0, 0.0), b.At(100.5, 33.0, 0.0));
}

TEST(BackgroundRow, SpaceOutsideTheEarthSpanHasDarkCurrentOnly) {
  std::vector<float> row(10);
  const std::vector<std::int16_t> gain(10, 4);  // gain 1 + 0.25 * 4 = 2
  BackgroundRow(nullptr, 0, 0.0f, 100.0f, gain.data(), 0.25f, 5.0f, 3, 7, 10, row.data());
  for (int x = 0; x < 10; ++x) EXPECT_EQ(row[x], (x >= 3 && x < 7) ? 205.0f : 5.0f);
  BackgroundRow(nullptr, 0, 0.0f, 100.0f, gain.data(), 0.25f, 5.0f, 0, 0, 10, row.data());
  for (int x = 0; x < 10; ++x) EXPECT_EQ(row[x], 5.0f);
}

}  // namespace
}  // namespace irtrack::render
