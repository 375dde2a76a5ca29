// SPDX-License-Identifier: MIT
// Detection/Track value types: defaults are harmless and the flag bits are
// distinct (they are OR-ed into detections.csv).
#include "core/detection.h"

#include <gtest/gtest.h>

namespace irtrack {
namespace {

TEST(Detection, DefaultsAreZeroWithUnitCovariance) {
  const Detection d;
  EXPECT_EQ(d.frame_index, 0);
  EXPECT_EQ(d.pixel, Eigen::Vector2d::Zero());
  EXPECT_EQ(d.pixel_covariance, Eigen::Matrix2d::Identity());
  EXPECT_EQ(d.flags, 0u);
  EXPECT_TRUE(Track().detections.empty());
}

TEST(DetectionFlag, BitsAreDistinctPowersOfTwo) {
  const std::uint32_t flags[] = {kFlagSaturated, kFlagNearEdge, kFlagBlended, kFlagFitFailed};
  std::uint32_t seen = 0;
  for (const std::uint32_t f : flags) {
    EXPECT_EQ(f & (f - 1), 0u) << f;  // one bit
    EXPECT_EQ(seen & f, 0u) << f;     // not shared
    seen |= f;
  }
}

}  // namespace
}  // namespace irtrack
