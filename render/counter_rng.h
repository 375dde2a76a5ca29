// SPDX-License-Identifier: MIT
// Counter-based random numbers: Philox4x32-10 (Salmon, Moraes, Dror, Shaw,
// "Parallel random numbers: as easy as 1, 2, 3", SC'11), which passes
// TestU01's BigCrush. A draw is a pure function of a 64-bit key and a
// 128-bit counter, so any pixel of any frame can be drawn alone, in any
// order and on any thread, with the same result.
//
// irtrack's keys and counters:
//   key     = mix(scenario seed, camera id, stream)         (KeyFor)
//   counter = (index, frame low 32 bits, frame high 32 bits, draw)
// where `stream` separates the independent uses (pixel noise, Poisson
// draws, fixed patterns, defects, clutter), `index` is a pixel block, pixel
// or node number and `draw` numbers repeated draws (rejection sampling).
// Fixed patterns use frame = 0 in their own stream, so they are the same in
// every frame of a camera and differ between cameras and seeds.
//
// Uniforms take the top 24 bits of a word, so they are exact in float:
// UniformOpenClosed in (0, 1] (safe for log), UniformClosedOpen in [0, 1).
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

#include "core/mix64.h"

namespace irtrack::render {

inline constexpr std::uint32_t kPhiloxM0 = 0xD2511F53u;
inline constexpr std::uint32_t kPhiloxM1 = 0xCD9E8D57u;
inline constexpr std::uint32_t kPhiloxW0 = 0x9E3779B9u;  // golden ratio
inline constexpr std::uint32_t kPhiloxW1 = 0xBB67AE85u;  // sqrt(3) - 1
inline constexpr int kPhiloxRounds = 10;

struct PhiloxKey {
  std::uint32_t k0 = 0;
  std::uint32_t k1 = 0;
};

using PhiloxBlock = std::array<std::uint32_t, 4>;

// One Philox4x32-10 block.
inline PhiloxBlock Philox4x32(PhiloxBlock c, PhiloxKey key) {
  for (int round = 0; round < kPhiloxRounds; ++round) {
    if (round > 0) {
      key.k0 += kPhiloxW0;
      key.k1 += kPhiloxW1;
    }
    const std::uint64_t p0 = static_cast<std::uint64_t>(kPhiloxM0) * c[0];
    const std::uint64_t p1 = static_cast<std::uint64_t>(kPhiloxM1) * c[2];
    const auto hi0 = static_cast<std::uint32_t>(p0 >> 32);
    const auto lo0 = static_cast<std::uint32_t>(p0);
    const auto hi1 = static_cast<std::uint32_t>(p1 >> 32);
    const auto lo1 = static_cast<std::uint32_t>(p1);
    c = {hi1 ^ c[1] ^ key.k0, lo1, hi0 ^ c[3] ^ key.k1, lo0};
  }
  return c;
}

// The independent uses of randomness in the renderer.
enum class Stream : std::uint32_t {
  kPixelNoise = 1,  // shot + read noise normals, one per pixel per frame
  kPoisson = 2,     // exact Poisson draws of low-signal pixels
  kFixedOffset = 3, // fixed-pattern offset map
  kFixedGain = 4,   // fixed-pattern gain (PRNU) map
  kDefects = 5,     // hot and dead pixel positions
  kClutter = 6,     // clutter field nodes
};

using ::irtrack::Mix64;  // core/mix64.h

// FNV-1a 64-bit hash of a camera id (stable across platforms, unlike std::hash).
inline std::uint64_t HashId(std::string_view id) {
  std::uint64_t h = 0xCBF29CE484222325ull;
  for (const char ch : id) {
    h ^= static_cast<unsigned char>(ch);
    h *= 0x100000001B3ull;
  }
  return h;
}

inline PhiloxKey KeyFor(std::uint64_t seed, std::string_view camera_id, Stream stream) {
  const std::uint64_t k =
      Mix64(Mix64(Mix64(seed) ^ HashId(camera_id)) ^ static_cast<std::uint64_t>(stream));
  return {static_cast<std::uint32_t>(k), static_cast<std::uint32_t>(k >> 32)};
}

inline PhiloxBlock FrameCounter(std::uint32_t index, long long frame, std::uint32_t draw = 0) {
  const auto f = static_cast<std::uint64_t>(frame);
  return {index, static_cast<std::uint32_t>(f), static_cast<std::uint32_t>(f >> 32), draw};
}

inline constexpr float kTwoPow24Inv = 1.0f / 16777216.0f;

// (0, 1], exact in float.
inline float UniformOpenClosed(std::uint32_t x) {
  return static_cast<float>((x >> 8) + 1u) * kTwoPow24Inv;
}
// [0, 1), exact in float.
inline float UniformClosedOpen(std::uint32_t x) { return static_cast<float>(x >> 8) * kTwoPow24Inv; }
// (0, 1) in double with 52 random bits from two words (for rejection
// sampling): (k + 1/2) / 2^52, whose largest value 1 - 2^-53 is below 1.
inline double UniformOpenDouble(std::uint32_t hi, std::uint32_t lo) {
  const std::uint64_t bits = ((static_cast<std::uint64_t>(hi) << 20) ^ (lo >> 12)) & ((1ull << 52) - 1);
  return (static_cast<double>(bits) + 0.5) * 0x1.0p-52;
}

}  // namespace irtrack::render
