// SPDX-License-Identifier: MIT
// SplitMix64 finaliser (Steele, Lea, Flood 2014): a bijective 64-bit mix,
// the one hash behind irtrack's seeds (render keys, campaign run seeds,
// Monte Carlo dispersions). Stable across platforms, unlike std::hash or
// the <random> distributions.
#pragma once

#include <cmath>
#include <cstdint>

namespace irtrack {

inline std::uint64_t Mix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// A standard normal draw that is a pure function of (seed, stream):
// Box-Muller on two 53-bit uniforms in (0, 1).
inline double NormalFromSeed(std::uint64_t seed, std::uint64_t stream) {
  const std::uint64_t a = Mix64(Mix64(seed) ^ stream);
  const std::uint64_t b = Mix64(a);
  const double u1 = (static_cast<double>(a >> 11) + 0.5) * 0x1.0p-53;
  const double u2 = (static_cast<double>(b >> 11) + 0.5) * 0x1.0p-53;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * 3.14159265358979323846 * u2);
}

}  // namespace irtrack
