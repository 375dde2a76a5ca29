// SPDX-License-Identifier: MIT
#include "render/progress.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <thread>
#include <vector>

namespace irtrack::render {
namespace {

TEST(ProgressBar, DisabledPrintsNothing) {
  ::testing::internal::CaptureStderr();
  {
    ProgressBar bar("render", 10, false);
    for (int i = 1; i <= 10; ++i) bar.Update(i);
  }
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
}

TEST(ProgressBar, EnabledDrawsAndEndsTheLine) {
  ::testing::internal::CaptureStderr();
  {
    ProgressBar bar("render", 4, true);
    for (int i = 1; i <= 4; ++i) bar.Update(i);
    bar.Finish();
    bar.Finish();  // idempotent
  }
  const std::string out = ::testing::internal::GetCapturedStderr();
  EXPECT_THAT(out, ::testing::HasSubstr("render ["));
  EXPECT_THAT(out, ::testing::HasSubstr("100% 4/4"));
  EXPECT_EQ(out.back(), '\n');
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1);
}

TEST(ProgressBar, UpdatesFromSeveralThreads) {
  ::testing::internal::CaptureStderr();
  {
    ProgressBar bar("work", 4000, true);
    std::vector<std::thread> threads;
    for (int t = 0; t < 4; ++t) {
      threads.emplace_back([&bar, t] {
        for (int i = 0; i < 1000; ++i) bar.Update(t * 1000 + i + 1);
      });
    }
    for (std::thread& thread : threads) thread.join();
  }
  EXPECT_THAT(::testing::internal::GetCapturedStderr(), ::testing::HasSubstr("100% 4000/4000"));
}

}  // namespace
}  // namespace irtrack::render
