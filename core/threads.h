// SPDX-License-Identifier: MIT
// Worker threads: a cap on --threads, and starting a pool so that a thread
// the system refuses (too many, no memory) is an error with a message, not
// std::terminate on the threads already running (issue 21).
#pragma once

#include <functional>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include "core/error.h"

namespace irtrack {

constexpr int kMaxThreads = 1024;

// 0 (or less): all hardware threads; otherwise `requested`, at most kMaxThreads.
inline int ResolveThreads(long long requested) {
  if (requested > kMaxThreads) {
    throw ConfigError("--threads: at most " + std::to_string(kMaxThreads) + ", got " + std::to_string(requested));
  }
  if (requested > 0) return static_cast<int>(requested);
  return std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
}

using ThreadFactory = std::function<std::thread(const std::function<void()>&)>;

// Appends `count` threads running `worker` to `pool`. If one cannot be
// started: calls `stop` (which makes the running workers return), joins
// every thread of `pool` and throws RuntimeFailure. `make` starts one
// thread (a test substitutes one that fails).
inline void StartThreads(int count, const std::function<void()>& worker, const std::function<void()>& stop,
                         std::vector<std::thread>* pool,
                         const ThreadFactory& make = [](const std::function<void()>& f) { return std::thread(f); }) {
  for (int t = 0; t < count; ++t) {
    try {
      pool->push_back(make(worker));
    } catch (const std::system_error& e) {
      stop();
      for (std::thread& running : *pool) {
        if (running.joinable()) running.join();
      }
      throw RuntimeFailure("cannot start worker thread " + std::to_string(t + 1) + " of " + std::to_string(count) +
                           " (" + e.what() + "): give fewer --threads");
    }
  }
}

}  // namespace irtrack
