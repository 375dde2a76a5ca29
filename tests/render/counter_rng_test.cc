// SPDX-License-Identifier: MIT
#include "render/counter_rng.h"

#include <gtest/gtest.h>

#include <set>

namespace irtrack::render {
namespace {

// Known-answer vectors of Philox4x32-10 from Random123's kat_vectors file
// (counter[4], key[2] -> output[4]).
TEST(Philox4x32, MatchesRandom123KnownAnswers) {
  struct Case {
    PhiloxBlock counter;
    PhiloxKey key;
    PhiloxBlock expected;
  };
  const Case cases[] = {
      {{0, 0, 0, 0}, {0, 0}, {0x6627e8d5, 0xe169c58d, 0xbc57ac4c, 0x9b00dbd8}},
      {{0xffffffff, 0xffffffff, 0xffffffff, 0xffffffff},
       {0xffffffff, 0xffffffff},
       {0x408f276d, 0x41c83b0e, 0xa20bc7c6, 0x6d5451fd}},
      {{0x243f6a88, 0x85a308d3, 0x13198a2e, 0x03707344},
       {0xa4093822, 0x299f31d0},
       {0xd16cfe09, 0x94fdcceb, 0x5001e420, 0x24126ea1}},
  };
  for (const Case& c : cases) EXPECT_EQ(Philox4x32(c.counter, c.key), c.expected);
}

TEST(KeyFor, DiffersBySeedCameraAndStream) {
  std::set<std::pair<std::uint32_t, std::uint32_t>> keys;
  for (std::uint64_t seed : {0ull, 1ull, 20260101ull}) {
    for (const char* camera : {"sat1", "sat2"}) {
      for (Stream stream : {Stream::kPixelNoise, Stream::kPoisson, Stream::kFixedOffset,
                            Stream::kFixedGain, Stream::kDefects, Stream::kClutter}) {
        const PhiloxKey k = KeyFor(seed, camera, stream);
        keys.insert({k.k0, k.k1});
      }
    }
  }
  EXPECT_EQ(keys.size(), 3u * 2u * 6u);
  const PhiloxKey a = KeyFor(7, "sat1", Stream::kPixelNoise);
  const PhiloxKey b = KeyFor(7, "sat1", Stream::kPixelNoise);
  EXPECT_EQ(a.k0, b.k0);
  EXPECT_EQ(a.k1, b.k1);
}

TEST(Uniforms, CoverTheirIntervalsExactly) {
  EXPECT_EQ(UniformOpenClosed(0u), 1.0f / 16777216.0f);
  EXPECT_EQ(UniformOpenClosed(0xffffffffu), 1.0f);
  EXPECT_EQ(UniformClosedOpen(0u), 0.0f);
  EXPECT_LT(UniformClosedOpen(0xffffffffu), 1.0f);
  EXPECT_GT(UniformOpenDouble(0, 0), 0.0);
  EXPECT_LT(UniformOpenDouble(0xffffffffu, 0xffffffffu), 1.0);
}

TEST(FrameCounter, SplitsTheFrameIndexInto64Bits) {
  const PhiloxBlock c = FrameCounter(5, (3LL << 32) + 9, 2);
  EXPECT_EQ(c[0], 5u);
  EXPECT_EQ(c[1], 9u);
  EXPECT_EQ(c[2], 3u);
  EXPECT_EQ(c[3], 2u);
}

}  // namespace
}  // namespace irtrack::render
