// SPDX-License-Identifier: MIT
// The error hierarchy and IRTRACK_CHECK (throws, never aborts, says where).
#include "core/error.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace irtrack {
namespace {

using ::testing::HasSubstr;
using ::testing::MatchesRegex;

TEST(Error, HierarchyLetsTheCliCatchOnce) {
  // apps/irtrack_main.cc catches ConfigError (exit 2) then Error (exit 1).
  EXPECT_THROW(throw ConfigError("c"), Error);
  EXPECT_THROW(throw InputError("i"), Error);
  EXPECT_THROW(throw RuntimeFailure("r"), Error);
  EXPECT_THROW(throw Error("e"), std::runtime_error);
  try {
    throw ConfigError("paper.yaml:3: x: bad");
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "paper.yaml:3: x: bad");
  }
}

TEST(IrtrackCheck, ThrowsLogicErrorWithFileLineAndMessage) {
  const int value = 7;
  try {
    IRTRACK_CHECK(value < 3) << "value was " << value;
    FAIL() << "IRTRACK_CHECK did not throw";
  } catch (const std::logic_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("error_test.cc:"));
    EXPECT_THAT(e.what(), HasSubstr("check failed: value < 3"));
    EXPECT_THAT(e.what(), HasSubstr("value was 7"));
  }
}

TEST(IrtrackCheck, PassingCheckEvaluatesNothingElse) {
  int calls = 0;
  auto side_effect = [&] { return ++calls; };
  IRTRACK_CHECK(true) << side_effect();
  EXPECT_EQ(calls, 0);
  // It is a single statement: safe in an unbraced if/else.
  if (calls == 0)
    IRTRACK_CHECK(calls == 0) << "x";
  else
    FAIL();
}

}  // namespace
}  // namespace irtrack
