// SPDX-License-Identifier: MIT
#include "detect/background.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "core/config_reader.h"
#include "core/error.h"
#include "core/prefetch.h"
#include "core/vector_clones.h"
#include "detect/float_block.h"

#if IRTRACK_X86_INTRINSICS
#include <immintrin.h>
#endif

namespace irtrack::detect {

namespace {

// Side of the grid whose median and MAD start the clipping: a 7 x 7 grid
// gives the scale to ~15 %; each clipping pass then shrinks the error of a
// truncation-corrected rms several-fold, so clip_iterations = 2 converges
// to well below the 2 % statistical error of a cell.
constexpr int kStartGrid = 7;
// MAD of a unit Gaussian: Phi^-1(3/4).
constexpr double kMadToSigma = 1.482602218505602;
// Smallest cell that still gives a usable noise estimate.
constexpr int kMinCellPx = 8;
constexpr int kMaxCellPx = 4096;

void CheckRange(const char* name, double value, double min, double max) {
  if (!(std::isfinite(value) && value >= min && value <= max)) {
    throw ConfigError(std::string("detect options: ") + name + " = " + FormatNumber(value) +
                      " is outside [" + FormatNumber(min) + ", " + FormatNumber(max) + "]");
  }
}

// Cell boundaries along one axis: n cells of about cell_px, the remainder
// spread over them so no cell is less than half a cell.
std::vector<int> CellEdges(int size_px, int cell_px) {
  const int n = std::max(1, static_cast<int>(std::lround(static_cast<double>(size_px) / cell_px)));
  std::vector<int> edges(n + 1);
  for (int i = 0; i <= n; ++i) {
    edges[i] = static_cast<int>((static_cast<long long>(i) * size_px) / n);
  }
  return edges;
}

// The k-th smallest of n values, by rank counting for the small buffers of
// the mesh (49 values per cell, 9 per filter window): the rank of each
// candidate is counted against all values in a branch-free loop, a few
// hundred vector compares instead of the ~150 mispredicted branches of a
// selection, about 3x faster. Beyond kMaxRankCount values, and for values
// with NaN (no candidate has the rank), std::nth_element.
constexpr int kMaxRankCount = 64;

float SelectKthBySort(float* values, int n, int k) {
  std::nth_element(values, values + k, values + n);
  return values[k];
}

IRTRACK_VECTOR_CLONES float SelectKthByRank(float* values, int n, int k) {
  if (n > kMaxRankCount) return SelectKthBySort(values, n, k);
  for (int i = 0; i < n; ++i) {
    const float x = values[i];
    int less = 0, less_equal = 0;
    for (int j = 0; j < n; ++j) {
      less += values[j] < x;
      less_equal += values[j] <= x;
    }
    if (less <= k && k < less_equal) return x;
  }
  return SelectKthBySort(values, n, k);
}

#if IRTRACK_X86_INTRINSICS
// Up to 64 values in four registers, +inf in the lanes beyond n; valid
// marks the lanes that hold values.
__attribute__((target("arch=x86-64-v4"), always_inline)) inline void Load64(const float* values,
                                                                             int n, __m512 v[4],
                                                                             __mmask16 valid[4]) {
  const __m512 inf = _mm512_set1_ps(std::numeric_limits<float>::infinity());
  for (int b = 0; b < 4; ++b) {
    const int left = std::clamp(n - 16 * b, 0, 16);
    valid[b] = static_cast<__mmask16>((1u << left) - 1u);
    v[b] = left > 0 ? _mm512_mask_loadu_ps(inf, valid[b], values + 16 * b) : inf;
  }
}

// SelectKthByRank with AVX-512: the (up to 64) values stay in four
// registers, a candidate's rank is four compares and population counts of
// the masks. Lanes beyond n hold +inf: never below a candidate, so the <
// count needs no mask, but equal to a +inf candidate, so the <= count is
// masked.
__attribute__((target("arch=x86-64-v4"))) float SelectKthAvx512(float* values, int n, int k) {
  if (n > kMaxRankCount) return SelectKthBySort(values, n, k);
  __m512 v[4];
  __mmask16 valid[4];
  Load64(values, n, v, valid);
  // Only the registers that hold values are compared (a median of nine, the
  // mesh's median filter, needs one).
  const int blocks = (n + 15) / 16;
  for (int i = 0; i < n; ++i) {
    const __m512 x = _mm512_set1_ps(values[i]);
    int less = 0, less_equal = 0;
    for (int b = 0; b < blocks; ++b) {
      less += __builtin_popcount(static_cast<unsigned>(_mm512_cmp_ps_mask(v[b], x, _CMP_LT_OQ)));
      less_equal += __builtin_popcount(
          static_cast<unsigned>(_mm512_mask_cmp_ps_mask(valid[b], v[b], x, _CMP_LE_OQ)));
    }
    if (less <= k && k < less_equal) return values[i];
  }
  return SelectKthBySort(values, n, k);
}
#endif

}  // namespace

float SelectKth(float* values, int n, int k) {
  using Fn = float (*)(float*, int, int);
#if IRTRACK_X86_INTRINSICS
  static const Fn fn = CpuHasX86_64V4() ? SelectKthAvx512 : SelectKthByRank;
#else
  static const Fn fn = SelectKthByRank;
#endif
  return fn(values, n, k);
}

void MedianFilterGrid(std::vector<float>* values, int nx, int ny, int width,
                      std::vector<float>* scratch) {
  if (width <= 1) return;
  const int half = width / 2;
  std::vector<float> out(values->size());
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      scratch->clear();
      for (int dj = -half; dj <= half; ++dj) {
        for (int di = -half; di <= half; ++di) {
          const int jj = j + dj;
          const int ii = i + di;
          if (jj < 0 || jj >= ny || ii < 0 || ii >= nx) continue;
          scratch->push_back((*values)[jj * nx + ii]);
        }
      }
      const int n = static_cast<int>(scratch->size());
      out[j * nx + i] = SelectKth(scratch->data(), n, n / 2);
    }
  }
  *values = std::move(out);
}

namespace {

IRTRACK_VECTOR_CLONES void AccumulateRow(const std::uint16_t* in, int width, float* acc) {
  for (int x = 0; x < width; ++x) acc[x] += static_cast<float>(in[x]);
}

// out[k] = scale * (sum of in[k * group .. k * group + group - 1]).
IRTRACK_VECTOR_CLONES void SumGroups(const float* in, int count, int group, float scale,
                                     float* out) {
  if (group == 4) {
    for (int k = 0; k < count; ++k) {
      out[k] = scale * ((in[4 * k] + in[4 * k + 1]) + (in[4 * k + 2] + in[4 * k + 3]));
    }
    return;
  }
  for (int k = 0; k < count; ++k) {
    float sum = 0.0f;
    for (int j = 0; j < group; ++j) sum += in[k * group + j];
    out[k] = scale * sum;
  }
}

// out[x] = row[x + 1] - row[x] for x < n - 1 (exact in float).
IRTRACK_VECTOR_CLONES void PixelDifferences(const std::uint16_t* row, int n, float* out) {
  for (int x = 0; x < n - 1; ++x) {
    out[x] = static_cast<float>(static_cast<int>(row[x + 1]) - static_cast<int>(row[x]));
  }
}

// How far ahead [frame rows] the 2 x 2 bin means prefetch the frame (the
// first pass over a frame that is no longer in the caches; 4 rows gained
// as much, 16 and 32 less, in interleaved runs).
constexpr int kBinPrefetchRows = 8;

// Means of 2 x 2 blocks of two full rows: out[k] for the columns 2k, 2k + 1
// (integer sums, exact).
IRTRACK_VECTOR_CLONES void BinPairs2(const std::uint16_t* r0, const std::uint16_t* r1, int count,
                                     float* out) {
  for (int k = 0; k < count; ++k) {
    const int sum = (static_cast<int>(r0[2 * k]) + static_cast<int>(r0[2 * k + 1])) +
                    (static_cast<int>(r1[2 * k]) + static_cast<int>(r1[2 * k + 1]));
    out[k] = 0.25f * static_cast<float>(sum);
  }
}

// Kappa-sigma clipped mean and (truncation-corrected) standard deviation of
// the samples an accumulator visits, started from a median and MAD, one
// pass at a time (the mesh interleaves the passes of a cell's level and
// noise: each pass ends in a chain of divisions and a square root that the
// other's pass can run beside).
struct ClippedStats {
  double centre = 0.0;  // the mean, once done
  double scale = 0.0;   // the clipping scale: sigma, at least the quantization noise
  double sigma = 0.0;
  bool done = false;    // fewer than 2 samples left within the range

  ClippedStats(double start, double start_scale)
      : centre(start), scale(start_scale), sigma(start_scale) {}

  template <typename Accumulate>
  void Pass(double clip, double std_ratio, Accumulate accumulate) {
    if (done) return;
    ClipSums sums;
    accumulate(static_cast<float>(centre), static_cast<float>(clip * scale), &sums);
    if (sums.count < 2.0) {
      done = true;
      return;
    }
    const double mean_offset = sums.sum / sums.count;
    const double var = std::max(0.0, sums.sum2 / sums.count - mean_offset * mean_offset);
    centre += mean_offset;
    // Each pass's rms is that of a Gaussian truncated at +-clip of the
    // previous scale; dividing by the truncation ratio unbiases it.
    sigma = std::sqrt(var * sums.count / (sums.count - 1.0)) / std_ratio;
    scale = std::max(sigma, kQuantizationNoiseDn);
  }
};

#if IRTRACK_X86_INTRINSICS
#pragma GCC diagnostic push
// GCC 12's permute, min and max intrinsics trip -Wuninitialized on the
// undefined pass-through operand inside its own header.
#pragma GCC diagnostic ignored "-Wuninitialized"
// A bitonic sorting network on AVX-512 registers of 16 floats.
// Lane i meets lane i ^ d and keeps the smaller where take_min has its bit.
__attribute__((target("arch=x86-64-v4"), always_inline)) inline __m512 Exchange(__m512 x, int d,
                                                                                 __mmask16 take_min) {
  const __m512i lanes = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  const __m512 y = _mm512_permutexvar_ps(_mm512_xor_si512(lanes, _mm512_set1_epi32(d)), x);
  return _mm512_mask_mov_ps(_mm512_max_ps(x, y), take_min, _mm512_min_ps(x, y));
}

// The lanes that keep the smaller value in the step of distance d of a
// bitonic sort's blocks of k lanes (ascending where i & k is 0, so all of
// them for k = 16).
constexpr __mmask16 TakeMin(int d, int k) {
  unsigned mask = 0;
  for (int i = 0; i < 16; ++i) {
    if (((i & d) == 0) == ((i & k) == 0)) mask |= 1u << i;
  }
  return static_cast<__mmask16>(mask);
}

__attribute__((target("arch=x86-64-v4"), always_inline)) inline __m512 Reverse(__m512 x) {
  return _mm512_permutexvar_ps(
      _mm512_setr_epi32(15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0), x);
}

// A bitonic register sorted ascending.
__attribute__((target("arch=x86-64-v4"), always_inline)) inline __m512 MergeBitonic16(__m512 x) {
  x = Exchange(x, 8, TakeMin(8, 16));
  x = Exchange(x, 4, TakeMin(4, 16));
  x = Exchange(x, 2, TakeMin(2, 16));
  return Exchange(x, 1, TakeMin(1, 16));
}

__attribute__((target("arch=x86-64-v4"), always_inline)) inline __m512 Sort16(__m512 x) {
  x = Exchange(x, 1, TakeMin(1, 2));
  x = Exchange(x, 2, TakeMin(2, 4));
  x = Exchange(x, 1, TakeMin(1, 4));
  x = Exchange(x, 4, TakeMin(4, 8));
  x = Exchange(x, 2, TakeMin(2, 8));
  x = Exchange(x, 1, TakeMin(1, 8));
  return MergeBitonic16(x);
}

// a = min(a, b), b = max(a, b), lane by lane: a half-cleaner's step
// between two registers.
__attribute__((target("arch=x86-64-v4"), always_inline)) inline void MinMax(__m512* a, __m512* b) {
  const __m512 lo = _mm512_min_ps(*a, *b);
  *b = _mm512_max_ps(*a, *b);
  *a = lo;
}

// Sorted ascending: a (lanes 0-15) and b (16-31), each sorted, merged.
__attribute__((target("arch=x86-64-v4"), always_inline)) inline void Merge32(__m512* a, __m512* b) {
  *b = Reverse(*b);
  MinMax(a, b);
  *a = MergeBitonic16(*a);
  *b = MergeBitonic16(*b);
}

// The register-to-register steps (distances 32 and 16) of a bitonic merge
// of 64 lanes; each register is then bitonic (MergeBitonic16 sorts it) and
// below the next.
__attribute__((target("arch=x86-64-v4"), always_inline)) inline void HalfClean64(__m512 w[4]) {
  MinMax(&w[0], &w[2]);
  MinMax(&w[1], &w[3]);
  MinMax(&w[0], &w[1]);
  MinMax(&w[2], &w[3]);
}

// The median and the median absolute deviation from it of n <= 64 finite
// values: one sort of the values (with +inf in the unused lanes) and one
// merge of their deviations instead of two rank selections. Bit for bit the
// values SelectKth gives (the k-th smallest of a set is one value, however
// it is found; |v - m| is the same IEEE operation).
__attribute__((target("arch=x86-64-v4"))) void MedianAndMadAvx512(const float* values, int n,
                                                                  float* median, float* mad) {
  __m512 v[4];
  __mmask16 valid[4];
  Load64(values, n, v, valid);
  for (__m512& x : v) x = Sort16(x);
  Merge32(&v[0], &v[1]);
  Merge32(&v[2], &v[3]);
  // The two sorted runs of 32, the second reversed: a bitonic 64.
  __m512 w[4] = {v[0], v[1], Reverse(v[3]), Reverse(v[2])};
  HalfClean64(w);
  for (__m512& x : w) x = MergeBitonic16(x);
  const int k = n / 2;
  alignas(64) float lanes[16];
  _mm512_store_ps(lanes, w[k / 16]);
  const float m = lanes[k % 16];
  *median = m;
  // The deviations |v - m| in the sorted order fall to 0 at the median and
  // rise after it (+inf in the unused lanes): a bitonic sequence, which one
  // bitonic merge sorts.
  const __m512 mv = _mm512_set1_ps(m);
  for (__m512& x : w) x = _mm512_abs_ps(_mm512_sub_ps(x, mv));
  HalfClean64(w);  // only the register that holds rank k is sorted
  _mm512_store_ps(lanes, MergeBitonic16(w[k / 16]));
  *mad = lanes[k % 16];
}
#pragma GCC diagnostic pop
#endif

// Median and MAD-sigma of a small buffer (overwritten), of finite values.
void MedianAndScale(std::vector<float>* values, double* median, double* scale) {
  float m, mad;
  MedianAndMad(values->data(), static_cast<int>(values->size()), &m, &mad);
  *median = m;
  *scale = std::max(kMadToSigma * mad, kQuantizationNoiseDn);
}

// The values of row[x0, n) within centre +- half_range, one at a time
// (the tails the vector loops leave).
inline void AccumulateClippedTail(const float* row, int x0, int n, float centre,
                                  float half_range, float* s1, float* s2, long long* count) {
  for (int x = x0; x < n; ++x) {
    const float d = row[x] - centre;
    if (d >= -half_range && d <= half_range) {
      *s1 += d;
      *s2 += d * d;
      ++*count;
    }
  }
}

// Two blocks of 8 values per step, each sum kept in two registers, so the
// additions of a step do not wait for those of the step before; the sums
// run on over all the rows (a cell's rows are read where they lie, not
// copied). Float partial sums of a cell's values (about a thousand offsets
// below a few thousand DN) lose nothing that matters; the count is exact.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"  // the blocks never cross a call (float_block.h)
IRTRACK_VECTOR_CLONES void AccumulateClippedBlocks(const float* const* rows, int n_rows, int n,
                                                   float centre, float half_range, ClipSums* sums) {
  FloatBlock s1a = {}, s1b = {}, s2a = {}, s2b = {};
  MaskBlock ca = {}, cb = {};
  float s1 = 0.0f, s2 = 0.0f;
  long long count = 0;
  for (int r = 0; r < n_rows; ++r) {
    const float* values = rows[r];
    int x = 0;
    for (; x + 2 * kFloatBlock <= n; x += 2 * kFloatBlock) {
      const FloatBlock da = LoadBlock(values + x) - centre;
      const FloatBlock db = LoadBlock(values + x + kFloatBlock) - centre;
      const MaskBlock ka = (da >= -half_range) & (da <= half_range);
      const MaskBlock kb = (db >= -half_range) & (db <= half_range);
      const FloatBlock ea = ka ? da : 0.0f, eb = kb ? db : 0.0f;
      s1a += ea;
      s1b += eb;
      s2a += ea * ea;
      s2b += eb * eb;
      ca -= ka;  // a set lane is -1
      cb -= kb;
    }
    AccumulateClippedTail(values, x, n, centre, half_range, &s1, &s2, &count);
  }
  s1 += SumLanes(s1a + s1b);
  s2 += SumLanes(s2a + s2b);
  const MaskBlock c = ca + cb;
  count += ((c[0] + c[1]) + (c[2] + c[3])) + ((c[4] + c[5]) + (c[6] + c[7]));
  sums->sum += s1;
  sums->sum2 += s2;
  sums->count += static_cast<double>(count);
}
#pragma GCC diagnostic pop

#if IRTRACK_X86_INTRINSICS
// The lanes of d within [-half_range, half_range]: |d| <= half_range, one
// compare (two compares into masks per 16 values bounded the loop).
__attribute__((target("arch=x86-64-v4"), always_inline)) inline __mmask16 InRange(
    __m512 d, __m512 half_range) {
  return _mm512_cmp_ps_mask(_mm512_abs_ps(d), half_range, _CMP_LE_OQ);
}

// The same with AVX-512: the range test is a lane mask that drives masked
// additions and counts, 6 instructions per 16 values against the blocks'
// 18 per 16. The offsets are taken as centre - value (a subtraction with
// the load folded in), subtracted from the sums: the same sums.
__attribute__((target("arch=x86-64-v4"))) void AccumulateClippedAvx512(
    const float* const* rows, int n_rows, int n, float centre, float half_range, ClipSums* sums) {
  const __m512 c = _mm512_set1_ps(centre);
  const __m512 hi = _mm512_set1_ps(half_range);
  const __m512i one = _mm512_set1_epi32(1);
  __m512 s1a = _mm512_setzero_ps(), s1b = _mm512_setzero_ps();
  __m512 s2a = _mm512_setzero_ps(), s2b = _mm512_setzero_ps();
  __m512i na = _mm512_setzero_si512(), nb = _mm512_setzero_si512();
  long long count = 0;
  float s1 = 0.0f, s2 = 0.0f;
  for (int r = 0; r < n_rows; ++r) {
    const float* values = rows[r];
    int x = 0;
    for (; x + 32 <= n; x += 32) {
      const __m512 ea = _mm512_sub_ps(c, _mm512_loadu_ps(values + x));
      const __m512 eb = _mm512_sub_ps(c, _mm512_loadu_ps(values + x + 16));
      const __mmask16 ka = InRange(ea, hi), kb = InRange(eb, hi);
      s1a = _mm512_mask_sub_ps(s1a, ka, s1a, ea);
      s1b = _mm512_mask_sub_ps(s1b, kb, s1b, eb);
      s2a = _mm512_mask3_fmadd_ps(ea, ea, s2a, ka);
      s2b = _mm512_mask3_fmadd_ps(eb, eb, s2b, kb);
      na = _mm512_mask_add_epi32(na, ka, na, one);
      nb = _mm512_mask_add_epi32(nb, kb, nb, one);
    }
    for (; x + 16 <= n; x += 16) {
      const __m512 ea = _mm512_sub_ps(c, _mm512_loadu_ps(values + x));
      const __mmask16 ka = InRange(ea, hi);
      s1a = _mm512_mask_sub_ps(s1a, ka, s1a, ea);
      s2a = _mm512_mask3_fmadd_ps(ea, ea, s2a, ka);
      na = _mm512_mask_add_epi32(na, ka, na, one);
    }
    AccumulateClippedTail(values, x, n, centre, half_range, &s1, &s2, &count);
  }
  // The lanes summed by hand: GCC 12's _mm512_reduce_add_ps trips
  // -Wuninitialized inside its own header.
  alignas(64) float l1[16], l2[16];
  alignas(64) std::int32_t lanes[16];
  _mm512_store_ps(l1, _mm512_add_ps(s1a, s1b));
  _mm512_store_ps(l2, _mm512_add_ps(s2a, s2b));
  _mm512_store_si512(lanes, _mm512_add_epi32(na, nb));
  for (int w = 8; w > 0; w /= 2) {
    for (int i = 0; i < w; ++i) {
      l1[i] += l1[i + w];
      l2[i] += l2[i + w];
    }
  }
  for (int i = 0; i < 16; ++i) count += lanes[i];
  sums->sum += s1 + l1[0];
  sums->sum2 += s2 + l2[0];
  sums->count += static_cast<double>(count);
}
#endif

}  // namespace

void MedianAndMad(float* values, int n, float* median, float* mad) {
  IRTRACK_CHECK(n >= 1) << "MedianAndMad of no values";
#if IRTRACK_X86_INTRINSICS
  if (n <= 64 && CpuHasX86_64V4()) return MedianAndMadAvx512(values, n, median, mad);
#endif
  *median = SelectKth(values, n, n / 2);
  for (int i = 0; i < n; ++i) values[i] = std::fabs(values[i] - *median);
  *mad = SelectKth(values, n, n / 2);
}

void AccumulateClipped(const float* const* rows, int n_rows, int n, float centre,
                       float half_range, ClipSums* sums) {
  using Fn = void (*)(const float* const*, int, int, float, float, ClipSums*);
#if IRTRACK_X86_INTRINSICS
  static const Fn fn = CpuHasX86_64V4() ? AccumulateClippedAvx512 : AccumulateClippedBlocks;
#else
  static const Fn fn = AccumulateClippedBlocks;
#endif
  fn(rows, n_rows, n, centre, half_range, sums);
}

double TruncatedGaussianStdRatio(double k) {
  const double phi = std::exp(-0.5 * k * k) / std::sqrt(2.0 * std::numbers::pi);
  const double mass = std::erf(k / std::numbers::sqrt2);  // 2 Phi(k) - 1
  return std::sqrt(1.0 - 2.0 * k * phi / mass);
}

void BackgroundOptions::Validate() const {
  CheckRange("background.cell_px", cell_px, kMinCellPx, kMaxCellPx);
  CheckRange("background.bin_px", bin_px, 1, cell_px / 4);
  CheckRange("background.sample_step_px", sample_step_px, 1, cell_px / 2);
  CheckRange("background.clip_sigma", clip_sigma, 1.5, 10.0);
  CheckRange("background.clip_iterations", clip_iterations, 0, 10);
  CheckRange("background.median_filter_cells", median_filter_cells, 1, 9);
  if (median_filter_cells % 2 == 0) {
    throw ConfigError("detect options: background.median_filter_cells = " +
                      std::to_string(median_filter_cells) + " must be odd");
  }
}

void BackgroundMesh::Bracket(const std::vector<float>& centres, double x, int* i0, int* i1,
                             float* f) {
  const int n = static_cast<int>(centres.size());
  if (n == 1 || x <= centres.front()) {
    *i0 = *i1 = 0;
    *f = 0.0f;
    return;
  }
  if (x >= centres.back()) {
    *i0 = *i1 = n - 1;
    *f = 0.0f;
    return;
  }
  int i = static_cast<int>(std::upper_bound(centres.begin(), centres.end(), x) - centres.begin());
  *i0 = i - 1;
  *i1 = i;
  *f = static_cast<float>((x - centres[i - 1]) / (centres[i] - centres[i - 1]));
}

double BackgroundMesh::Interpolate(const std::vector<float>& values, double u_px,
                                   double v_px) const {
  int x0, x1, y0, y1;
  float fx, fy;
  Bracket(node_x_px_, u_px, &x0, &x1, &fx);
  Bracket(node_y_px_, v_px, &y0, &y1, &fy);
  const double top = (1.0 - fx) * values[y0 * cells_x_ + x0] + fx * values[y0 * cells_x_ + x1];
  const double bottom = (1.0 - fx) * values[y1 * cells_x_ + x0] + fx * values[y1 * cells_x_ + x1];
  return (1.0 - fy) * top + fy * bottom;
}

double BackgroundMesh::LevelAt(double u_px, double v_px) const {
  return Interpolate(level_dn_, u_px, v_px);
}

double BackgroundMesh::NoiseAt(double u_px, double v_px) const {
  return Interpolate(noise_dn_, u_px, v_px);
}

namespace {

// Rows [by_begin, by_end) of BinMeans' means (created by the caller;
// `scratch` holds frame.cols floats).
void BinRows(const cv::Mat1w& frame, int bin_px, int by_begin, int by_end, cv::Mat1f* means,
             std::vector<float>* scratch) {
  const int bw = means->cols;
  float* acc = scratch->data();
  const int full = frame.cols / bin_px;  // bins with all bin_px columns
  if (bin_px == 2) {
    // The detector's default: two rows at a time, integer sums.
    for (int by = by_begin; by < by_end; ++by) {
      const int y0 = 2 * by;
      float* out = (*means)[by];
      if (const int ahead = y0 + kBinPrefetchRows; ahead + 1 < frame.rows) {
        PrefetchBytes(frame[ahead], frame.cols * sizeof(std::uint16_t));
        PrefetchBytes(frame[ahead + 1], frame.cols * sizeof(std::uint16_t));
      }
      if (y0 + 1 < frame.rows) {
        BinPairs2(frame[y0], frame[y0 + 1], full, out);
        if (full < bw) out[full] = 0.5f * (float(frame(y0, 2 * full)) + float(frame(y0 + 1, 2 * full)));
      } else {
        for (int bx = 0; bx < full; ++bx) {
          out[bx] = 0.5f * (float(frame(y0, 2 * bx)) + float(frame(y0, 2 * bx + 1)));
        }
        if (full < bw) out[full] = float(frame(y0, 2 * full));
      }
    }
    return;
  }
  for (int by = by_begin; by < by_end; ++by) {
    const int y0 = by * bin_px;
    const int y1 = std::min(frame.rows, y0 + bin_px);
    std::fill(scratch->begin(), scratch->end(), 0.0f);
    for (int y = y0; y < y1; ++y) AccumulateRow(frame[y], frame.cols, acc);
    float* out = (*means)[by];
    const float inv_area = 1.0f / static_cast<float>(bin_px * (y1 - y0));
    SumGroups(acc, full, bin_px, inv_area, out);
    for (int bx = full; bx < bw; ++bx) {
      const int x0 = bx * bin_px;
      const int x1 = std::min(frame.cols, x0 + bin_px);
      float sum = 0.0f;
      for (int x = x0; x < x1; ++x) sum += acc[x];
      out[bx] = sum / static_cast<float>((x1 - x0) * (y1 - y0));
    }
  }
}

// Creates BinMeans' image of the frame (its rows are not yet computed).
void CreateBins(const cv::Mat1w& frame, int bin_px, cv::Mat1f* means,
                std::vector<float>* scratch) {
  means->create((frame.rows + bin_px - 1) / bin_px, (frame.cols + bin_px - 1) / bin_px);
  scratch->assign(frame.cols, 0.0f);
}

}  // namespace

void BinMeans(const cv::Mat1w& frame, int bin_px, cv::Mat1f* means, std::vector<float>* scratch) {
  CreateBins(frame, bin_px, means, scratch);
  BinRows(frame, bin_px, 0, means->rows, means, scratch);
}

void EstimateBackgroundAndBins(const cv::Mat1w& frame, const BackgroundOptions& options,
                               cv::Mat1f* bins_out, std::vector<float>* scratch,
                               BackgroundMesh* mesh) {
  IRTRACK_CHECK(mesh != nullptr && bins_out != nullptr && scratch != nullptr);
  if (frame.empty()) throw InputError("background estimation: empty frame");
  const int bin_px = options.bin_px;
  CreateBins(frame, bin_px, bins_out, scratch);
  const cv::Mat1f& bins = *bins_out;
  const int width_px = frame.cols;
  const int height_px = frame.rows;
  const int bw = bins.cols;
  const int bh = bins.rows;
  const int cell_bins = std::max(1, options.cell_px / bin_px);
  if (mesh->edge_x_px_.empty() || mesh->edge_x_px_.back() != width_px ||
      mesh->edge_y_px_.back() != height_px || mesh->bin_px_ != bin_px) {
    mesh->bin_px_ = bin_px;
    mesh->edge_x_bins_ = CellEdges(bw, cell_bins);
    mesh->edge_y_bins_ = CellEdges(bh, cell_bins);
    mesh->cells_x_ = static_cast<int>(mesh->edge_x_bins_.size()) - 1;
    mesh->cells_y_ = static_cast<int>(mesh->edge_y_bins_.size()) - 1;
    mesh->edge_x_px_.resize(mesh->cells_x_ + 1);
    mesh->edge_y_px_.resize(mesh->cells_y_ + 1);
    for (int i = 0; i <= mesh->cells_x_; ++i) {
      mesh->edge_x_px_[i] = std::min(width_px, mesh->edge_x_bins_[i] * bin_px);
    }
    for (int j = 0; j <= mesh->cells_y_; ++j) {
      mesh->edge_y_px_[j] = std::min(height_px, mesh->edge_y_bins_[j] * bin_px);
    }
    mesh->node_x_px_.resize(mesh->cells_x_);
    mesh->node_y_px_.resize(mesh->cells_y_);
    // Centre of a cell spanning pixels [a, b): (a + b - 1) / 2.
    for (int i = 0; i < mesh->cells_x_; ++i) {
      mesh->node_x_px_[i] = 0.5f * (mesh->edge_x_px_[i] + mesh->edge_x_px_[i + 1] - 1);
    }
    for (int j = 0; j < mesh->cells_y_; ++j) {
      mesh->node_y_px_[j] = 0.5f * (mesh->edge_y_px_[j] + mesh->edge_y_px_[j + 1] - 1);
    }
  }
  const int nx = mesh->cells_x_;
  const int ny = mesh->cells_y_;
  mesh->level_dn_.assign(nx * ny, 0.0f);
  mesh->noise_dn_.assign(nx * ny, 0.0f);
  mesh->level_spread_dn_.assign(nx * ny, 0.0f);
  const double clip = options.clip_sigma;
  const double std_ratio = TruncatedGaussianStdRatio(clip);
  std::vector<float>& subset = mesh->scratch_;
  std::vector<float>& differences = mesh->scratch2_;
  std::vector<float>& values = mesh->scratch3_;
  std::vector<const float*>& cell_rows = mesh->cell_rows_;
  constexpr int grid = kStartGrid;  // a constant: its divisions are multiplications
  for (int j = 0; j < ny; ++j) {
    // This row of cells' bins, then its statistics while the frame rows
    // and the bins are still in cache.
    BinRows(frame, bin_px, mesh->edge_y_bins_[j], mesh->edge_y_bins_[j + 1], bins_out, scratch);
    for (int i = 0; i < nx; ++i) {
      const int bx0 = mesh->edge_x_bins_[i], bx1 = mesh->edge_x_bins_[i + 1];
      const int by0 = mesh->edge_y_bins_[j], by1 = mesh->edge_y_bins_[j + 1];
      const int cw = bx1 - bx0, ch = by1 - by0;
      // The next cell's bins are requested now (32 rows of 128 B, apart in
      // memory: the clipping passes over this cell otherwise start each
      // row on a miss; -0.02 to -0.045 ms per frame in interleaved runs).
      if (i + 1 < nx) {
        const int nbx0 = mesh->edge_x_bins_[i + 1], nbx1 = mesh->edge_x_bins_[i + 2];
        for (int y = by0; y < by1; ++y) PrefetchBytes(bins[y] + nbx0, (nbx1 - nbx0) * sizeof(float));
      }
      // Median and MAD of an evenly spread subset start the clipping.
      subset.resize(grid * grid);
      int column[grid];
      for (int b = 0; b < grid; ++b) column[b] = bx0 + (2 * b + 1) * cw / (2 * grid);
      for (int a = 0; a < grid; ++a) {
        const float* row = bins[by0 + (2 * a + 1) * ch / (2 * grid)];
        for (int b = 0; b < grid; ++b) subset[a * grid + b] = row[column[b]];
      }
      double start, start_scale;
      MedianAndScale(&subset, &start, &start_scale);
      ClippedStats level(start, start_scale);
      // The clipping passes sweep the cell's rows of bins where they lie.
      cell_rows.resize(ch);
      for (int y = by0; y < by1; ++y) cell_rows[y - by0] = bins[y] + bx0;
      auto level_pass = [&](float c, float half, ClipSums* sums) {
        AccumulateClipped(cell_rows.data(), ch, cw, c, half, sums);
      };
      // Noise from the differences of horizontally adjacent pixels on every
      // sample_step_px-th row of the cell (1024 per 64 px cell: 2.2 % rms).
      const int x0 = mesh->edge_x_px_[i], x1 = mesh->edge_x_px_[i + 1];
      const int y0 = mesh->edge_y_px_[j], y1 = mesh->edge_y_px_[j + 1];
      const int step = options.sample_step_px;
      int sampled_rows = 0;
      for (int y = y0 + step / 2; y < y1; y += step) ++sampled_rows;
      const bool has_differences = x1 - x0 >= 2 && sampled_rows > 0;
      ClippedStats noise(0.0, 0.0);
      int n_values = 0;
      if (has_differences) {
        // One allocation for the cell's differences (resize only grows; the
        // values are written, not value-initialized, once it has grown).
        const int row_length = x1 - x0 - 1;
        const size_t needed = static_cast<size_t>(sampled_rows) * row_length;
        if (values.size() < needed) values.resize(needed);
        size_t at = 0;
        for (int y = y0 + step / 2; y < y1; y += step) {
          PixelDifferences(frame[y] + x0, x1 - x0, values.data() + at);
          at += row_length;
        }
        // The median and MAD of an evenly spread subset of them start the
        // clipping (taken from the differences: the frame's pixels are read
        // once).
        differences.resize(grid * grid);
        int offset[grid];
        for (int b = 0; b < grid; ++b) offset[b] = (2 * b + 1) * row_length / (2 * grid);
        for (int a = 0; a < grid; ++a) {
          const int m = std::min(sampled_rows - 1, (2 * a + 1) * sampled_rows / (2 * grid));
          const float* row = values.data() + static_cast<size_t>(m) * row_length;
          for (int b = 0; b < grid; ++b) differences[a * grid + b] = row[offset[b]];
        }
        double d_start, d_scale;
        MedianAndScale(&differences, &d_start, &d_scale);
        noise = ClippedStats(d_start, d_scale);
        n_values = static_cast<int>(needed);
      }
      // One row of them: a cell's rows of 63 differences would leave a
      // scalar tail each.
      const float* all = values.data();
      auto noise_pass = [&](float c, float half, ClipSums* sums) {
        AccumulateClipped(&all, 1, n_values, c, half, sums);
      };
      for (int pass = 0; pass <= options.clip_iterations; ++pass) {
        level.Pass(clip, std_ratio, level_pass);
        if (has_differences) noise.Pass(clip, std_ratio, noise_pass);
      }
      const double centre = level.centre, spread = level.sigma;
      // Without differences (a cell one pixel wide, or no sampled row in a
      // frame shorter than sample_step_px / 2), the spread of the bin means.
      const double sigma = has_differences ? noise.sigma / std::numbers::sqrt2 : spread * bin_px;
      mesh->level_dn_[j * nx + i] = static_cast<float>(centre);
      mesh->level_spread_dn_[j * nx + i] = static_cast<float>(spread);
      mesh->noise_dn_[j * nx + i] = static_cast<float>(std::max(sigma, kQuantizationNoiseDn));
    }
  }
  MedianFilterGrid(&mesh->level_dn_, nx, ny, options.median_filter_cells, &subset);
  MedianFilterGrid(&mesh->noise_dn_, nx, ny, options.median_filter_cells, &subset);
  MedianFilterGrid(&mesh->level_spread_dn_, nx, ny, options.median_filter_cells, &subset);
}

void EstimateBackground(const cv::Mat1w& frame, const BackgroundOptions& options,
                        BackgroundMesh* mesh) {
  if (frame.empty()) throw InputError("background estimation: empty frame");
  IRTRACK_CHECK(mesh != nullptr);
  EstimateBackgroundAndBins(frame, options, &mesh->bins_, &mesh->bin_scratch_, mesh);
}

}  // namespace irtrack::detect
