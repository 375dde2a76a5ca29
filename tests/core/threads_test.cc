// SPDX-License-Identifier: MIT
#include "core/threads.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>

namespace irtrack {
namespace {

TEST(ResolveThreads, ZeroIsEveryCoreAndTooManyIsRefused) {
  EXPECT_GE(ResolveThreads(0), 1);
  EXPECT_EQ(ResolveThreads(3), 3);
  EXPECT_EQ(ResolveThreads(kMaxThreads), kMaxThreads);
  try {
    ResolveThreads(100000);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "--threads: at most 1024, got 100000");
  }
}

// A thread the system refuses: the running workers are stopped and joined,
// and the caller gets an error, not std::terminate.
TEST(StartThreads, AThreadThatCannotStartStopsAndJoinsTheOthers) {
  std::atomic<bool> stop{false};
  std::atomic<int> finished{0};
  auto worker = [&] {
    while (!stop) std::this_thread::yield();
    ++finished;
  };
  int made = 0;
  const ThreadFactory failing_third = [&](const std::function<void()>& f) {
    if (++made == 3) throw std::system_error(std::make_error_code(std::errc::resource_unavailable_try_again));
    return std::thread(f);
  };
  std::vector<std::thread> pool;
  try {
    StartThreads(5, worker, [&] { stop = true; }, &pool, failing_third);
    FAIL() << "expected RuntimeFailure";
  } catch (const RuntimeFailure& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("cannot start worker thread 3 of 5"));
    EXPECT_THAT(e.what(), ::testing::HasSubstr("give fewer --threads"));
  }
  EXPECT_EQ(finished, 2);
  for (const std::thread& t : pool) EXPECT_FALSE(t.joinable());
}

TEST(StartThreads, StartsThemAll) {
  std::atomic<int> ran{0};
  std::vector<std::thread> pool;
  StartThreads(4, [&] { ++ran; }, [] {}, &pool);
  for (std::thread& t : pool) t.join();
  EXPECT_EQ(ran, 4);
}

}  // namespace
}  // namespace irtrack
