// SPDX-License-Identifier: MIT
#include "render/fixed_pattern.h"

#include <gtest/gtest.h>

#include <set>

namespace irtrack::render {
namespace {

DetectorConfig Detector() {
  DetectorConfig d;
  d.integration_time_s = 0.05;
  d.offset_rms_dn = 2.0;
  d.prnu_rms = 0.01;
  d.hot_pixels = 20;
  d.hot_pixel_dark_current_e_per_s = 2e5;
  d.dead_pixels = 10;
  return d;
}

TEST(MakeFixedPattern, MapsHaveTheConfiguredRms) {
  const FixedPattern fp = MakeFixedPattern(Detector(), 1, "sat1", 640, 480);
  cv::Scalar mean, stddev;
  cv::meanStdDev(fp.OffsetMap(), mean, stddev);
  EXPECT_NEAR(mean[0], 0.0, 0.02);
  EXPECT_NEAR(stddev[0], 2.0, 0.02);
  EXPECT_EQ(fp.OffsetDn(7, 3), fp.OffsetMap()(3, 7));
  cv::meanStdDev(fp.GainMap(), mean, stddev);
  EXPECT_NEAR(mean[0], 1.0, 1e-4);
  EXPECT_NEAR(stddev[0], 0.01, 1e-4);
}

TEST(MakeFixedPattern, DefectsAreDistinctSortedAndIndexedByRow) {
  const FixedPattern fp = MakeFixedPattern(Detector(), 1, "sat1", 640, 480);
  ASSERT_EQ(fp.defects.size(), 30u);
  std::set<std::pair<int, int>> positions;
  int dead = 0;
  for (const Defect& d : fp.defects) {
    positions.insert({d.y, d.x});
    dead += d.dead ? 1 : 0;
    EXPECT_EQ(d.extra_e, d.dead ? 0.0f : 1e4f);
  }
  EXPECT_EQ(positions.size(), 30u);
  EXPECT_EQ(dead, 10);
  for (int y = 0; y < 480; ++y) {
    for (int k = fp.row_begin[y]; k < fp.row_begin[y + 1]; ++k) EXPECT_EQ(fp.defects[k].y, y);
  }
  EXPECT_EQ(fp.row_begin.back(), 30);
}

TEST(MakeFixedPattern, SameForACameraDifferentBetweenCamerasAndSeeds) {
  const FixedPattern a = MakeFixedPattern(Detector(), 1, "sat1", 128, 96);
  const FixedPattern a2 = MakeFixedPattern(Detector(), 1, "sat1", 128, 96);
  const FixedPattern b = MakeFixedPattern(Detector(), 1, "sat2", 128, 96);
  const FixedPattern c = MakeFixedPattern(Detector(), 2, "sat1", 128, 96);
  EXPECT_EQ(cv::norm(a.OffsetMap(), a2.OffsetMap(), cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(a.GainMap(), a2.GainMap(), cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(a.OffsetMap(), b.OffsetMap(), cv::NORM_L2), 1.0);
  EXPECT_GT(cv::norm(a.OffsetMap(), c.OffsetMap(), cv::NORM_L2), 1.0);
  EXPECT_GT(cv::norm(a.GainMap(), b.GainMap(), cv::NORM_L2), 0.01);
}

TEST(MakeFixedPattern, LargePrnuNeverGivesNegativeGain) {
  DetectorConfig d = Detector();
  d.prnu_rms = 0.5;  // the largest accepted
  const FixedPattern fp = MakeFixedPattern(d, 1, "sat1", 256, 256);
  double min_gain = 0.0;
  cv::minMaxLoc(fp.GainMap(), &min_gain);
  EXPECT_GE(min_gain, 0.0);
  EXPECT_LT(min_gain, 1e-3);  // ~2 % of the pixels would be below 0 unclipped
}

TEST(MakeFixedPattern, ZeroRmsGivesFlatMaps) {
  DetectorConfig d = Detector();
  d.offset_rms_dn = 0.0;
  d.prnu_rms = 0.0;
  d.hot_pixels = 0;
  d.dead_pixels = 0;
  const FixedPattern fp = MakeFixedPattern(d, 1, "sat1", 64, 64);
  EXPECT_EQ(cv::countNonZero(fp.OffsetMap()), 0);
  EXPECT_EQ(cv::countNonZero(fp.GainMap() != 1.0f), 0);
  EXPECT_TRUE(fp.defects.empty());
}

}  // namespace
}  // namespace irtrack::render
