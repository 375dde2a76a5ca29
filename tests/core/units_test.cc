// SPDX-License-Identifier: MIT
// Unit conversions and constants against their defining values.
#include "core/units.h"

#include <gtest/gtest.h>

#include <cmath>

namespace irtrack {
namespace {

TEST(Units, DegreesRadiansRoundTrip) {
  EXPECT_DOUBLE_EQ(DegToRad(180.0), kPi);
  EXPECT_DOUBLE_EQ(RadToDeg(kPi / 2.0), 90.0);
  for (double deg = -720.0; deg <= 720.0; deg += 0.37) {
    EXPECT_NEAR(RadToDeg(DegToRad(deg)), deg, 4e-16 * std::max(1.0, std::abs(deg)));
  }
  static_assert(DegToRad(90.0) > 1.57 && DegToRad(90.0) < 1.571, "constexpr conversion");
}

TEST(Units, ConstantsAreTheSiDefiningValues) {
  // SI brochure, 9th ed. (2019): exact defining constants.
  EXPECT_EQ(kSpeedOfLight, 299792458.0);
  EXPECT_EQ(kPlanck, 6.62607015e-34);
  EXPECT_EQ(kBoltzmann, 1.380649e-23);
  EXPECT_EQ(kStandardGravity, 9.80665);  // 3rd CGPM (1901)
  EXPECT_EQ(kPi, std::acos(-1.0));
}

}  // namespace
}  // namespace irtrack
