// SPDX-License-Identifier: MIT
#include "render/noise.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <numbers>

#include "core/vector_clones.h"

#if IRTRACK_X86_INTRINSICS
#include <immintrin.h>
#endif

namespace irtrack::render {

namespace {

constexpr float kSqrt2 = 1.41421356f;
constexpr float kLn2 = 0.693147180559945f;
constexpr float kHalfPi = 1.57079632679490f;
// Above this many expected electrons the exact Poisson inversion would need
// too many terms; Hormann's PTRS (valid for mean >= 10) takes over.
constexpr double kPoissonInversionMaxMean = 10.0;
// Inversion stops here even if the uniform is within 1e-16 of 1 (the tail
// beyond k = 60 at mean 10 is < 1e-25).
constexpr int kPoissonInversionMaxK = 200;

inline float LogInline(float x) {
  const std::uint32_t bits = std::bit_cast<std::uint32_t>(x);
  int exponent = static_cast<int>(bits >> 23) - 127;
  float m = std::bit_cast<float>((bits & 0x007FFFFFu) | 0x3F800000u);  // [1, 2)
  const bool big = m > kSqrt2;
  m = big ? 0.5f * m : m;  // [sqrt2/2, sqrt2]
  exponent = big ? exponent + 1 : exponent;
  const float f = m - 1.0f;
  // log(1 + f) = 2 atanh(s), s = f / (2 + f), |s| <= 0.1716: the series to
  // s^9 leaves |s|^11 / 11 < 3e-10.
  const float s = f / (2.0f + f);
  const float s2 = s * s;
  const float p = s2 * (1.0f / 3.0f + s2 * (1.0f / 5.0f + s2 * (1.0f / 7.0f + s2 * (1.0f / 9.0f))));
  return static_cast<float>(exponent) * kLn2 + 2.0f * s * (1.0f + p);
}

inline void SinCosTurnsInline(float turns, float* sin_out, float* cos_out) {
  const float q = 4.0f * turns;  // quarter turns, [0, 4)
  const int j = static_cast<int>(q + 0.5f);
  const float a = (q - static_cast<float>(j)) * kHalfPi;  // [-pi/4, pi/4]
  const float a2 = a * a;
  const float s =
      a * (1.0f + a2 * (-1.0f / 6.0f +
                        a2 * (1.0f / 120.0f +
                              a2 * (-1.0f / 5040.0f +
                                    a2 * (1.0f / 362880.0f + a2 * (-1.0f / 39916800.0f))))));
  const float c =
      1.0f + a2 * (-0.5f + a2 * (1.0f / 24.0f +
                                 a2 * (-1.0f / 720.0f +
                                       a2 * (1.0f / 40320.0f + a2 * (-1.0f / 3628800.0f)))));
  const int k = j & 3;  // rotate (c, s) by k quarter turns
  *sin_out = k == 0 ? s : (k == 1 ? c : (k == 2 ? -s : -c));
  *cos_out = k == 0 ? c : (k == 1 ? -s : (k == 2 ? -c : s));
}

// Box-Muller: two words -> two standard normals.
inline void BoxMuller(std::uint32_t w0, std::uint32_t w1, float* z0, float* z1) {
  const float r = std::sqrt(-2.0f * LogInline(UniformOpenClosed(w0)));
  float s, c;
  SinCosTurnsInline(UniformClosedOpen(w1), &s, &c);
  *z0 = r * c;
  *z1 = r * s;
}

struct KeySchedule {
  std::array<std::uint32_t, kPhiloxRounds> k0;
  std::array<std::uint32_t, kPhiloxRounds> k1;
};

KeySchedule Schedule(PhiloxKey key) {
  KeySchedule s;
  for (int r = 0; r < kPhiloxRounds; ++r) {
    s.k0[r] = key.k0 + static_cast<std::uint32_t>(r) * kPhiloxW0;
    s.k1[r] = key.k1 + static_cast<std::uint32_t>(r) * kPhiloxW1;
  }
  return s;
}

// Philox blocks for the counters (first + b, c1, c2, 0), b in [0, n), into
// four word arrays. Integer arithmetic: every implementation below returns
// the same words, the vector ones only faster.
struct BlockWords {
  std::uint32_t* w0;
  std::uint32_t* w1;
  std::uint32_t* w2;
  std::uint32_t* w3;
};

void PhiloxWordsGeneric(const KeySchedule& ks, std::uint32_t first, std::uint32_t c1_in,
                        std::uint32_t c2_in, int n, BlockWords out) {
  for (int b = 0; b < n; ++b) {
    std::uint32_t c0 = first + static_cast<std::uint32_t>(b);
    std::uint32_t c1 = c1_in;
    std::uint32_t c2 = c2_in;
    std::uint32_t c3 = 0;
    for (int r = 0; r < kPhiloxRounds; ++r) {
      const std::uint64_t p0 = static_cast<std::uint64_t>(kPhiloxM0) * c0;
      const std::uint64_t p1 = static_cast<std::uint64_t>(kPhiloxM1) * c2;
      const std::uint32_t n0 = static_cast<std::uint32_t>(p1 >> 32) ^ c1 ^ ks.k0[r];
      const std::uint32_t n2 = static_cast<std::uint32_t>(p0 >> 32) ^ c3 ^ ks.k1[r];
      c1 = static_cast<std::uint32_t>(p1);
      c3 = static_cast<std::uint32_t>(p0);
      c0 = n0;
      c2 = n2;
    }
    out.w0[b] = c0;
    out.w1[b] = c1;
    out.w2[b] = c2;
    out.w3[b] = c3;
  }
}

#if IRTRACK_X86_INTRINSICS
// 16 blocks at a time: the 32x32 -> 64-bit products of the even and the odd
// lanes (vpmuludq), recombined into low and high words.
__attribute__((target("avx512f"))) void PhiloxWordsAvx512(const KeySchedule& ks,
                                                          std::uint32_t first, std::uint32_t c1_in,
                                                          std::uint32_t c2_in, int n,
                                                          BlockWords out) {
  const __m512i m0 = _mm512_set1_epi32(static_cast<int>(kPhiloxM0));
  const __m512i m1 = _mm512_set1_epi32(static_cast<int>(kPhiloxM1));
  const __m512i lane = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  constexpr __mmask16 kOdd = 0xAAAA;
  constexpr __mmask8 kAll64 = 0xFF;
  int b = 0;
  for (; b + 16 <= n; b += 16) {
    __m512i c0 = _mm512_add_epi32(_mm512_set1_epi32(static_cast<int>(first + b)), lane);
    __m512i c1 = _mm512_set1_epi32(static_cast<int>(c1_in));
    __m512i c2 = _mm512_set1_epi32(static_cast<int>(c2_in));
    __m512i c3 = _mm512_setzero_si512();
    for (int r = 0; r < kPhiloxRounds; ++r) {
      // The zero-masked forms (all lanes on) avoid GCC 12's spurious
      // -Wmaybe-uninitialized on the unmasked intrinsics.
      const __m512i e0 = _mm512_maskz_mul_epu32(kAll64, c0, m0);
      const __m512i o0 = _mm512_maskz_mul_epu32(kAll64, _mm512_maskz_srli_epi64(kAll64, c0, 32), m0);
      const __m512i e1 = _mm512_maskz_mul_epu32(kAll64, c2, m1);
      const __m512i o1 = _mm512_maskz_mul_epu32(kAll64, _mm512_maskz_srli_epi64(kAll64, c2, 32), m1);
      const __m512i lo0 =
          _mm512_mask_blend_epi32(kOdd, e0, _mm512_maskz_slli_epi64(kAll64, o0, 32));
      const __m512i hi0 =
          _mm512_mask_blend_epi32(kOdd, _mm512_maskz_srli_epi64(kAll64, e0, 32), o0);
      const __m512i lo1 =
          _mm512_mask_blend_epi32(kOdd, e1, _mm512_maskz_slli_epi64(kAll64, o1, 32));
      const __m512i hi1 =
          _mm512_mask_blend_epi32(kOdd, _mm512_maskz_srli_epi64(kAll64, e1, 32), o1);
      const __m512i n0 = _mm512_xor_si512(_mm512_xor_si512(hi1, c1),
                                          _mm512_set1_epi32(static_cast<int>(ks.k0[r])));
      const __m512i n2 = _mm512_xor_si512(_mm512_xor_si512(hi0, c3),
                                          _mm512_set1_epi32(static_cast<int>(ks.k1[r])));
      c1 = lo1;
      c3 = lo0;
      c0 = n0;
      c2 = n2;
    }
    _mm512_storeu_si512(out.w0 + b, c0);
    _mm512_storeu_si512(out.w1 + b, c1);
    _mm512_storeu_si512(out.w2 + b, c2);
    _mm512_storeu_si512(out.w3 + b, c3);
  }
  PhiloxWordsGeneric(ks, first + static_cast<std::uint32_t>(b), c1_in, c2_in, n - b,
                     {out.w0 + b, out.w1 + b, out.w2 + b, out.w3 + b});
}

// 8 blocks at a time, as above.
__attribute__((target("avx2"))) void PhiloxWordsAvx2(const KeySchedule& ks, std::uint32_t first,
                                                     std::uint32_t c1_in, std::uint32_t c2_in,
                                                     int n, BlockWords out) {
  const __m256i m0 = _mm256_set1_epi32(static_cast<int>(kPhiloxM0));
  const __m256i m1 = _mm256_set1_epi32(static_cast<int>(kPhiloxM1));
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  constexpr int kOdd = 0xAA;
  int b = 0;
  for (; b + 8 <= n; b += 8) {
    __m256i c0 = _mm256_add_epi32(_mm256_set1_epi32(static_cast<int>(first + b)), lane);
    __m256i c1 = _mm256_set1_epi32(static_cast<int>(c1_in));
    __m256i c2 = _mm256_set1_epi32(static_cast<int>(c2_in));
    __m256i c3 = _mm256_setzero_si256();
    for (int r = 0; r < kPhiloxRounds; ++r) {
      const __m256i e0 = _mm256_mul_epu32(c0, m0);
      const __m256i o0 = _mm256_mul_epu32(_mm256_srli_epi64(c0, 32), m0);
      const __m256i e1 = _mm256_mul_epu32(c2, m1);
      const __m256i o1 = _mm256_mul_epu32(_mm256_srli_epi64(c2, 32), m1);
      const __m256i lo0 = _mm256_blend_epi32(e0, _mm256_slli_epi64(o0, 32), kOdd);
      const __m256i hi0 = _mm256_blend_epi32(_mm256_srli_epi64(e0, 32), o0, kOdd);
      const __m256i lo1 = _mm256_blend_epi32(e1, _mm256_slli_epi64(o1, 32), kOdd);
      const __m256i hi1 = _mm256_blend_epi32(_mm256_srli_epi64(e1, 32), o1, kOdd);
      const __m256i n0 = _mm256_xor_si256(_mm256_xor_si256(hi1, c1),
                                          _mm256_set1_epi32(static_cast<int>(ks.k0[r])));
      const __m256i n2 = _mm256_xor_si256(_mm256_xor_si256(hi0, c3),
                                          _mm256_set1_epi32(static_cast<int>(ks.k1[r])));
      c1 = lo1;
      c3 = lo0;
      c0 = n0;
      c2 = n2;
    }
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out.w0 + b), c0);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out.w1 + b), c1);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out.w2 + b), c2);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out.w3 + b), c3);
  }
  PhiloxWordsGeneric(ks, first + static_cast<std::uint32_t>(b), c1_in, c2_in, n - b,
                     {out.w0 + b, out.w1 + b, out.w2 + b, out.w3 + b});
}
#endif

using PhiloxWordsFn = void (*)(const KeySchedule&, std::uint32_t, std::uint32_t, std::uint32_t, int,
                               BlockWords);

PhiloxWordsFn SelectPhiloxWords() {
#if IRTRACK_X86_INTRINSICS
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx512f")) return PhiloxWordsAvx512;
  if (__builtin_cpu_supports("avx2")) return PhiloxWordsAvx2;
#endif
  return PhiloxWordsGeneric;
}

void PhiloxWords(const KeySchedule& ks, std::uint32_t first, std::uint32_t c1, std::uint32_t c2,
                 int n, BlockWords out) {
  static const PhiloxWordsFn fn = SelectPhiloxWords();
  fn(ks, first, c1, c2, n, out);
}

// Box-Muller of word pairs (w0[i], w1[i]) into z0[i], z1[i].
IRTRACK_VECTOR_CLONES
void BoxMullerWords(int n, const std::uint32_t* __restrict w0, const std::uint32_t* __restrict w1,
                    float* __restrict z0, float* __restrict z1) {
  for (int i = 0; i < n; ++i) BoxMuller(w0[i], w1[i], &z0[i], &z1[i]);
}

inline std::uint16_t ToCounts(const SensorChain& chain, float e, std::int16_t offset_q,
                              float offset_step_dn) {
  const float offset_dn = offset_step_dn * static_cast<float>(offset_q);
  float dn = e * chain.inv_gain_dn_per_e + chain.bias_dn + offset_dn + 0.5f;
  dn = std::min(std::max(dn, 0.0f), chain.adc_max_dn);
  return static_cast<std::uint16_t>(static_cast<int>(dn));
}

IRTRACK_VECTOR_CLONES
int QuantizeNoisy(SensorChain chain, const float* __restrict mean_e, const float* __restrict z,
                  const std::int16_t* __restrict offset_q, float offset_step_dn, int n,
                  std::uint16_t* __restrict out) {
  const float read_var = chain.read_noise_e * chain.read_noise_e;
  int low = 0;
  for (int i = 0; i < n; ++i) {
    const float m = mean_e[i];
    // max(): a mean of -0 or -1e-7 (float rounding of a zero gain) has no noise.
    const float e = std::min(m + std::sqrt(std::max(m, 0.0f) + read_var) * z[i], chain.full_well_e);
    out[i] = ToCounts(chain, e, offset_q[i], offset_step_dn);
    low += m < chain.gaussian_min_e ? 1 : 0;
  }
  return low;
}

IRTRACK_VECTOR_CLONES
void QuantizeNoiseless(SensorChain chain, const float* __restrict mean_e,
                       const std::int16_t* __restrict offset_q, float offset_step_dn, int n,
                       std::uint16_t* __restrict out) {
  for (int i = 0; i < n; ++i) {
    out[i] = ToCounts(chain, std::min(mean_e[i], chain.full_well_e), offset_q[i], offset_step_dn);
  }
}

// log(k!) without lgamma (whose glibc version writes the global signgam).
double LogFactorial(std::uint64_t k) {
  constexpr int kTable = 32;
  static const std::array<double, kTable> table = [] {
    std::array<double, kTable> t{};
    for (int i = 1; i < kTable; ++i) t[i] = t[i - 1] + std::log(static_cast<double>(i));
    return t;
  }();
  if (k < kTable) return table[k];
  // Stirling series; the next term 1/(1680 n^7) is < 1e-14 for n >= 32.
  const double n = static_cast<double>(k);
  const double inv = 1.0 / n;
  const double inv2 = inv * inv;
  return n * std::log(n) - n + 0.5 * std::log(2.0 * std::numbers::pi * n) +
         inv * (1.0 / 12.0 - inv2 * (1.0 / 360.0 - inv2 / 1260.0));
}

}  // namespace

float FastLog(float x) { return LogInline(x); }

void FastSinCosTurns(float turns, float* sin_out, float* cos_out) {
  SinCosTurnsInline(turns, sin_out, cos_out);
}

void RowNormals(PhiloxKey key, std::uint32_t first_block, long long frame, int nb, float* z) {
  // Chunks of blocks keep the words in L1 between the two passes.
  constexpr int kChunk = 256;
  std::uint32_t w[4][kChunk];
  const KeySchedule ks = Schedule(key);
  const auto f = static_cast<std::uint64_t>(frame);
  for (int b0 = 0; b0 < nb; b0 += kChunk) {
    const int n = std::min(kChunk, nb - b0);
    PhiloxWords(ks, first_block + static_cast<std::uint32_t>(b0), static_cast<std::uint32_t>(f),
                static_cast<std::uint32_t>(f >> 32), n, {w[0], w[1], w[2], w[3]});
    BoxMullerWords(n, w[0], w[1], z + b0, z + nb + b0);
    BoxMullerWords(n, w[2], w[3], z + 2 * nb + b0, z + 3 * nb + b0);
  }
}

float PixelNormal(PhiloxKey key, std::uint32_t first_block, long long frame, int nb, int x) {
  const int b = x % nb;
  const int slot = x / nb;
  const PhiloxBlock w = Philox4x32(FrameCounter(first_block + static_cast<std::uint32_t>(b), frame), key);
  float z[4];
  BoxMuller(w[0], w[1], &z[0], &z[1]);
  BoxMuller(w[2], w[3], &z[2], &z[3]);
  return z[slot];
}

void QuantizeRow(const SensorChain& chain, const float* mean_e, const float* z,
                 const std::int16_t* offset_q, float offset_step_dn, int n, std::uint16_t* out,
                 int* low_count) {
  if (chain.noise) {
    *low_count = QuantizeNoisy(chain, mean_e, z, offset_q, offset_step_dn, n, out);
  } else {
    QuantizeNoiseless(chain, mean_e, offset_q, offset_step_dn, n, out);
    *low_count = 0;
  }
}

namespace {

// The per-mean constants of both methods, kept across the pixels of a row:
// the dark pixels of space share one mean, so a row of them costs one exp
// (inversion) or one sqrt and log (rejection) instead of one per pixel.
struct InversionCache {
  double mean = -1.0;
  double exp_minus_mean = 0.0;
};

struct RejectionConstants {
  double mean = -1.0;
  double log_mean = 0.0;
  double a = 0.0;
  double b = 0.0;
  double inv_alpha = 0.0;
  double v_r = 0.0;
};

std::uint32_t PoissonDrawRejection(double mean, const PhiloxBlock& first, PhiloxKey key,
                                   std::uint32_t index, long long frame,
                                   RejectionConstants* constants);

// PoissonDraw with the pixel's first block (counter draw 0) given.
struct PoissonCache {
  InversionCache inversion;
  RejectionConstants rejection;
};

std::uint32_t PoissonDrawFrom(double mean, const PhiloxBlock& first, PhiloxKey key,
                              std::uint32_t index, long long frame, PoissonCache* caches) {
  if (!(mean > 0.0)) return 0;
  if (mean < kPoissonInversionMaxMean) {
    // Inversion: the smallest k with F(k) >= U.
    const double u = UniformOpenDouble(first[0], first[1]);
    InversionCache* cache = &caches->inversion;
    if (mean != cache->mean) {
      cache->mean = mean;
      cache->exp_minus_mean = std::exp(-mean);
    }
    double p = cache->exp_minus_mean;
    double cdf = p;
    int k = 0;
    while (u > cdf && k < kPoissonInversionMaxK) {
      ++k;
      p *= mean / k;
      cdf += p;
    }
    return static_cast<std::uint32_t>(k);
  }
  return PoissonDrawRejection(mean, first, key, index, frame, &caches->rejection);
}

}  // namespace

void FixLowSignalPixels(const SensorChain& chain, PhiloxKey poisson_key, std::uint32_t first_pixel,
                        long long frame, const float* mean_e, const float* z,
                        const std::int16_t* offset_q, float offset_step_dn, int n,
                        std::uint16_t* out) {
  // The first block of every pixel of a chunk at once (the vector Philox):
  // a row of space is nearly all low-signal pixels, and one block per pixel
  // drawn one at a time cost more than the rest of the frame.
  constexpr int kChunk = 256;
  std::uint32_t w[4][kChunk];
  const KeySchedule ks = Schedule(poisson_key);
  const auto f = static_cast<std::uint64_t>(frame);
  PoissonCache cache;
  for (int c0 = 0; c0 < n; c0 += kChunk) {
    const int count = std::min(kChunk, n - c0);
    int low = 0;
    for (int i = c0; i < c0 + count; ++i) low += mean_e[i] < chain.gaussian_min_e;
    if (low == 0) continue;
    const std::uint32_t index0 = first_pixel + static_cast<std::uint32_t>(c0);
    PhiloxWords(ks, index0, static_cast<std::uint32_t>(f), static_cast<std::uint32_t>(f >> 32),
                count, {w[0], w[1], w[2], w[3]});
    for (int j = 0; j < count; ++j) {
      const int i = c0 + j;
      const float m = mean_e[i];
      if (!(m < chain.gaussian_min_e)) continue;
      const PhiloxBlock first = {w[0][j], w[1][j], w[2][j], w[3][j]};
      const std::uint32_t k =
          PoissonDrawFrom(m, first, poisson_key, index0 + static_cast<std::uint32_t>(j), frame, &cache);
      const float e = std::min(static_cast<float>(k), chain.full_well_e) + chain.read_noise_e * z[i];
      out[i] = ToCounts(chain, e, offset_q[i], offset_step_dn);
    }
  }
}

std::uint32_t PoissonDraw(double mean, PhiloxKey key, std::uint32_t index, long long frame) {
  PoissonCache cache;
  return PoissonDrawFrom(mean, Philox4x32(FrameCounter(index, frame, 0), key), key, index, frame,
                         &cache);
}

namespace {

// Hormann's PTRS for mean >= kPoissonInversionMaxMean; `first` is the block
// of counter draw 0, the later ones are drawn as needed.
std::uint32_t PoissonDrawRejection(double mean, const PhiloxBlock& first, PhiloxKey key,
                                   std::uint32_t index, long long frame,
                                   RejectionConstants* constants) {
  std::uint32_t draw = 0;
  auto next_block = [&]() {
    return draw++ == 0 ? first : Philox4x32(FrameCounter(index, frame, draw - 1), key);
  };
  // PTRS: W. Hormann, "The transformed rejection method for generating
  // Poisson random variables", Insurance: Mathematics and Economics 12
  // (1993) 39-45. Constants as published there.
  RejectionConstants& c = *constants;
  if (mean != c.mean) {
    c.mean = mean;
    c.log_mean = std::log(mean);
    c.b = 0.931 + 2.53 * std::sqrt(mean);
    c.a = -0.059 + 0.02483 * c.b;
    c.inv_alpha = 1.1239 + 1.1328 / (c.b - 3.4);
    c.v_r = 0.9277 - 3.6224 / (c.b - 2.0);
  }
  const double log_mean = c.log_mean, a = c.a, b = c.b, inv_alpha = c.inv_alpha, v_r = c.v_r;
  while (true) {
    const PhiloxBlock w = next_block();
    const double u = UniformOpenDouble(w[0], w[1]) - 0.5;
    const double v = UniformOpenDouble(w[2], w[3]);
    const double us = 0.5 - std::abs(u);
    const double k = std::floor((2.0 * a / us + b) * u + mean + 0.43);
    if (us >= 0.07 && v <= v_r) return static_cast<std::uint32_t>(k);
    if (k < 0.0 || (us < 0.013 && v > us)) continue;
    if (std::log(v * inv_alpha / (a / (us * us) + b)) <=
        -mean + k * log_mean - LogFactorial(static_cast<std::uint64_t>(k))) {
      return static_cast<std::uint32_t>(k);
    }
  }
}

}  // namespace

}  // namespace irtrack::render
