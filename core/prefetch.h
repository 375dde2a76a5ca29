// SPDX-License-Identifier: MIT
// Software prefetch of a span of memory (GCC and clang builtin).
#pragma once

#include <cstddef>

namespace irtrack {

// Asks the caches for the `bytes` bytes at `p`, one request per 64-byte
// line (a frame row read a few rows ahead of a loop that would otherwise
// wait on it).
inline void PrefetchBytes(const void* p, std::size_t bytes) {
  const char* c = static_cast<const char*>(p);
  for (std::size_t b = 0; b < bytes; b += 64) __builtin_prefetch(c + b, 0, 3);
}

}  // namespace irtrack
