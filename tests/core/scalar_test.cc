// SPDX-License-Identifier: MIT
// ScalarPart: the real part of a double, a Jet, and a Jet of Jets.
#include "core/scalar.h"

#include <ceres/jet.h>
#include <gtest/gtest.h>

namespace irtrack {
namespace {

TEST(ScalarPart, PlainNumbers) {
  EXPECT_EQ(ScalarPart(2.5), 2.5);
  EXPECT_EQ(ScalarPart(3), 3.0);
  EXPECT_EQ(ScalarPart(1.5f), 1.5);
}

TEST(ScalarPart, JetRealPartIgnoresDerivatives) {
  ceres::Jet<double, 2> x(4.25, 1);
  x.v[0] = 7.0;
  EXPECT_EQ(ScalarPart(x), 4.25);
  using Inner = ceres::Jet<double, 1>;
  ceres::Jet<Inner, 1> nested(Inner(-1.5, 0), 0);
  EXPECT_EQ(ScalarPart(nested), -1.5);
}

}  // namespace
}  // namespace irtrack
