// SPDX-License-Identifier: MIT
#include "detect/centroid_detector.h"

#include <opencv2/imgproc.hpp>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <new>
#include <type_traits>

#include "core/config_reader.h"
#include "core/error.h"
#include "core/prefetch.h"
#include "core/vector_clones.h"
#include "detect/float_block.h"
#include "detect/plume_fit.h"
#include "detect/psf_model.h"

#if IRTRACK_X86_INTRINSICS
#include <immintrin.h>
#endif

namespace irtrack::detect {

struct CurvatureScratch {
  cv::Mat1f clipped;
  std::vector<int> node_row, node_column, node_by, snapshot_row;
  // Per mesh row of nodes, at every bin column: the bins' clip half-width
  // and the curvature's ceiling (cv::Mat: 64-byte aligned rows for bin rows
  // of a multiple of 16).
  cv::Mat1f half_rows, ceiling_rows;
  cv::Mat1f sorted;  // the sorted columns (low, middle, high), padded (ClipBins)
  std::vector<float> node_half, node_ceiling, node_xx, node_yy, grid_xx, grid_yy, row_xx, row_yy;
  std::vector<double> column_sums, snapshots, zero_row, psmall, pbig, excess;
};

namespace {

// Whether p lies on a 64-byte boundary (the AVX-512 kernels' aligned loads).
inline bool IsAligned64(const void* p) { return reinterpret_cast<std::uintptr_t>(p) % 64 == 0; }

// Variance of a uniform distribution over one pixel [px^2]: the pixel
// integration adds it to the PSF's sigma^2 for second moments.
constexpr double kPixelVariancePx2 = 1.0 / 12.0;
// A fallback (failed fit) centroid is a windowed centroid; its variance is
// taken as twice the background-limited bound for the effective PSF width,
// 4 pi (sigma^2 + 1/12) / snr^2, so a flagged detection is never overweighted.
constexpr double kFallbackVarianceFactor = 2.0 * 4.0 * 3.141592653589793;
// That variance [px^2] per axis, for PSF sigma [px] and the candidate's SNR.
double FallbackVariancePx2(double sigma_px, double snr) {
  return kFallbackVarianceFactor * (sigma_px * sigma_px + kPixelVariancePx2) / (snr * snr);
}
// The rest of a hot pixel's window is fitted when its summed flux exceeds
// this many sigma of its noise (a source beside the hot pixel).
constexpr double kHotPixelRestSnr = 3.0;
// The footprint of an extended source is its component box grown by this
// many PSF sigmas, so the wings enter the intensity centroid.
constexpr double kExtendedMarginSigma = 3.0;

// lap(&ms) sets ms to the wall time [ms] since the previous lap (or the
// construction): the stage times of DetectStageTimes.
class StageClock {
 public:
  void operator()(double* ms) {
    const Clock::time_point now = Clock::now();
    *ms = std::chrono::duration<double, std::milli>(now - last_).count();
    last_ = now;
  }

 private:
  using Clock = std::chrono::steady_clock;
  Clock::time_point last_ = Clock::now();
};

void CheckRange(const char* name, double value, double min, double max) {
  if (!(std::isfinite(value) && value >= min && value <= max)) {
    throw ConfigError(std::string("detect options: ") + name + " = " + FormatNumber(value) +
                      " is outside [" + FormatNumber(min) + ", " + FormatNumber(max) + "]");
  }
}

// Hot loops, compiled for x86-64-v4, AVX2 and the baseline and picked at load
// time (IRTRACK_VECTOR_CLONES, core/vector_clones.h).
// The symmetric filter taps are half = (k[r], k[r+1], ..., k[2r]) (centre
// first); a radius known at compile time lets the compiler keep all taps in
// registers and vectorize over x.
// The column filter runs first, on the frame's 16-bit rows (the pairs of
// symmetric taps added as integers, exact, then converted once); the row
// filter then runs on its output padded with at least R copies of its end
// values on each side (the frame's edge pixels repeated), so the taps need
// no clamps. R = 0: any radius (beyond the unrolled ones).

// f(std::integral_constant<int, R>{}) for the filter's radius: R = 1..6
// (the kernels unrolled for it) or 0 (any other radius). f must be inlined
// (always_inline) so that its kernel is compiled for the caller's clone.
template <typename F>
__attribute__((always_inline)) inline decltype(auto) WithRadius(int radius, F&& f) {
  switch (radius) {
    case 1: return f(std::integral_constant<int, 1>{});
    case 2: return f(std::integral_constant<int, 2>{});
    case 3: return f(std::integral_constant<int, 3>{});
    case 4: return f(std::integral_constant<int, 4>{});
    case 5: return f(std::integral_constant<int, 5>{});
    case 6: return f(std::integral_constant<int, 6>{});
    default: return f(std::integral_constant<int, 0>{});
  }
}

// The column filter at column x of the row whose taps are rows[0, 2 r].
template <int R>
__attribute__((always_inline)) inline float ColumnTaps(const std::uint16_t* const* rows,
                                                       const float* half, int r, int x) {
  if constexpr (R > 0) r = R;
  float acc = half[0] * static_cast<float>(rows[r][x]);
  for (int j = 1; j <= r; ++j) {
    acc += half[j] *
           static_cast<float>(static_cast<int>(rows[r - j][x]) + static_cast<int>(rows[r + j][x]));
  }
  return acc;
}

template <int R>
__attribute__((always_inline)) inline void ColumnFilterU16Fixed(const std::uint16_t* const* rows,
                                                                int width, const float* half,
                                                                int radius,
                                                                float* __restrict out) {
  for (int x = 0; x < width; ++x) out[x] = ColumnTaps<R>(rows, half, radius, x);
}

// The same for two consecutive rows from their 2 radius + 2 taps' rows:
// each frame row is loaded once for both (the same sums, in the same
// order, as two calls).
template <int R>
__attribute__((always_inline)) inline void ColumnFilterU16PairFixed(
    const std::uint16_t* const* rows, int width, const float* half, int radius,
    float* __restrict out0, float* __restrict out1) {
  for (int x = 0; x < width; ++x) {
    out0[x] = ColumnTaps<R>(rows, half, radius, x);
    out1[x] = ColumnTaps<R>(rows + 1, half, radius, x);
  }
}

IRTRACK_VECTOR_CLONES void ColumnFilterU16Pair(const std::uint16_t* const* rows, int width,
                                               const float* half, int radius, float* out0,
                                               float* out1) {
  WithRadius(radius, [&](auto r) __attribute__((always_inline)) {
    ColumnFilterU16PairFixed<decltype(r)::value>(rows, width, half, radius, out0, out1);
  });
}

IRTRACK_VECTOR_CLONES void ColumnFilterU16(const std::uint16_t* const* rows, int width,
                                           const float* half, int radius, float* out) {
  WithRadius(radius, [&](auto r) __attribute__((always_inline)) {
    ColumnFilterU16Fixed<decltype(r)::value>(rows, width, half, radius, out);
  });
}

// Functions on FloatBlocks (detect/float_block.h) are cloned like the
// others; GCC's ABI note on the blocks of the baseline clone is moot (they
// never cross a call).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"
// Sums of each row over the box of half-width `outer` about every column in
// [x_lo, x_hi) (the boxes inside the row), and over its ring, the columns
// at distances (inner, outer]. Blocks of 8 columns are summed in registers
// over all the offsets (a pass per offset through memory cost a store and
// reload each).
IRTRACK_VECTOR_CLONES void BoxRowSums(const float* __restrict in, int x_lo, int x_hi, int inner,
                                      int outer, float* __restrict ring_sum,
                                      float* __restrict box_sum) {
  int x = x_lo;
  for (; x + kFloatBlock <= x_hi; x += kFloatBlock) {
    FloatBlock core = LoadBlock(in + x);
    for (int d = 1; d <= inner; ++d) core += LoadBlock(in + x - d) + LoadBlock(in + x + d);
    FloatBlock ring = {};
    for (int d = inner + 1; d <= outer; ++d) ring += LoadBlock(in + x - d) + LoadBlock(in + x + d);
    StoreBlock(ring_sum + x, ring);
    StoreBlock(box_sum + x, core + ring);
  }
  for (; x < x_hi; ++x) {
    float core = in[x];
    for (int d = 1; d <= inner; ++d) core += in[x - d] + in[x + d];
    float ring = 0.0f;
    for (int d = inner + 1; d <= outer; ++d) ring += in[x - d] + in[x + d];
    ring_sum[x] = ring;
    box_sum[x] = core + ring;
  }
}

#if IRTRACK_X86_INTRINSICS
#pragma GCC diagnostic push
// GCC 12's valignd intrinsic trips -Wmaybe-uninitialized on the undefined
// pass-through operand inside its own header.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
// The offsets d = D..O of BoxRowSums at 16 columns from three aligned
// blocks (p, a, n: columns x - 16, x, x + 16), the shifted columns from
// lane shifts (an unaligned AVX-512 load splits across two cache lines):
// d <= inner adds to the core, beyond to the ring; the same additions, in
// the same order, as BoxRowSums.
template <int D, int O>
__attribute__((target("arch=x86-64-v4"), always_inline)) inline void BoxOffsetsAvx512(
    __m512i p, __m512i a, __m512i n, int inner, __m512* core, __m512* ring) {
  if constexpr (D <= O) {
    const __m512 pair = _mm512_add_ps(_mm512_castsi512_ps(_mm512_alignr_epi32(a, p, 16 - D)),
                                      _mm512_castsi512_ps(_mm512_alignr_epi32(n, a, D)));
    if (D <= inner) {
      *core = _mm512_add_ps(*core, pair);
    } else {
      *ring = _mm512_add_ps(*ring, pair);
    }
    BoxOffsetsAvx512<D + 1, O>(p, a, n, inner, core, ring);
  }
}

// BoxRowSums of a row of `width` columns whose column 0 is 64-byte aligned
// (as are ring_sum and box_sum), for outer = O <= 15: aligned blocks of 16
// columns, the blocks beyond the row's ends taken as zeros (they reach only
// columns outside [x_lo, x_hi), whose lanes are not stored); the columns
// from the first block whose right neighbour is partial by the blocks'
// loop.
template <int O>
__attribute__((target("arch=x86-64-v4"))) void BoxRowSumsAvx512(const float* in, int width,
                                                                int x_lo, int x_hi, int inner,
                                                                float* ring_sum, float* box_sum) {
  int x = x_lo / 16 * 16;
  // A block whose right neighbour is whole or lies beyond the row's end.
  auto vector_block = [&](int b) { return b < x_hi && (b + 32 <= width || b + 16 == width); };
  if (vector_block(x)) {
    __m512i p = x >= 16 ? _mm512_load_si512(in + x - 16) : _mm512_setzero_si512();
    __m512i a = _mm512_load_si512(in + x);
    for (; vector_block(x); x += 16) {
      const __m512i n = x + 16 < width ? _mm512_load_si512(in + x + 16) : _mm512_setzero_si512();
      __m512 core = _mm512_castsi512_ps(a), ring = _mm512_setzero_ps();
      BoxOffsetsAvx512<1, O>(p, a, n, inner, &core, &ring);
      // The lanes of columns in [x_lo, x_hi).
      const int lo = std::max(0, x_lo - x), hi = std::min(16, x_hi - x);
      const __mmask16 keep = static_cast<__mmask16>(((1u << hi) - 1u) & ~((1u << lo) - 1u));
      _mm512_mask_store_ps(ring_sum + x, keep, ring);
      _mm512_mask_store_ps(box_sum + x, keep, _mm512_add_ps(core, ring));
      p = a;
      a = n;
    }
  }
  BoxRowSums(in, std::max(x, x_lo), x_hi, inner, O, ring_sum, box_sum);
}
#pragma GCC diagnostic pop
#endif

// BoxRowSums, by BoxRowSumsAvx512 where the CPU has AVX-512, the rows are
// aligned and outer is one of its instances.
void BoxRowSumsOf(const float* in, [[maybe_unused]] int width, int x_lo, int x_hi, int inner, int outer,
                  float* ring_sum, float* box_sum) {
#if IRTRACK_X86_INTRINSICS
  using Fn = void (*)(const float*, int, int, int, int, float*, float*);
  static constexpr Fn kByOuter[] = {nullptr,
                                    BoxRowSumsAvx512<1>,
                                    BoxRowSumsAvx512<2>,
                                    BoxRowSumsAvx512<3>,
                                    BoxRowSumsAvx512<4>,
                                    BoxRowSumsAvx512<5>,
                                    BoxRowSumsAvx512<6>,
                                    BoxRowSumsAvx512<7>,
                                    BoxRowSumsAvx512<8>};
  if (CpuHasX86_64V4() && outer >= 1 && outer <= 8 && IsAligned64(in) && IsAligned64(ring_sum) &&
      IsAligned64(box_sum)) {
    return kByOuter[outer](in, width, x_lo, x_hi, inner, ring_sum, box_sum);
  }
#endif
  BoxRowSums(in, x_lo, x_hi, inner, outer, ring_sum, box_sum);
}

// out[x] = (sum of the n rows) * scale. The sums of four blocks of 8
// columns stay in registers over all the rows: four independent chains of
// additions, so none waits out the latency of the one before (one
// accumulator per block through memory costs ~4x).
IRTRACK_VECTOR_CLONES void SumRows(const float* const* rows, int n, float scale, int x_lo, int x_hi,
                                   float* __restrict out) {
  constexpr int kStep = 4 * kFloatBlock;
  int x = x_lo;
  for (; x + kStep <= x_hi; x += kStep) {
    const float* first = rows[0] + x;
    constexpr int b = kFloatBlock;
    FloatBlock a0 = LoadBlock(first), a1 = LoadBlock(first + b), a2 = LoadBlock(first + 2 * b),
               a3 = LoadBlock(first + 3 * b);
    for (int r = 1; r < n; ++r) {
      const float* row = rows[r] + x;
      a0 += LoadBlock(row);
      a1 += LoadBlock(row + b);
      a2 += LoadBlock(row + 2 * b);
      a3 += LoadBlock(row + 3 * b);
    }
    StoreBlock(out + x, a0 * scale);
    StoreBlock(out + x + b, a1 * scale);
    StoreBlock(out + x + 2 * b, a2 * scale);
    StoreBlock(out + x + 3 * b, a3 * scale);
  }
  for (; x + kFloatBlock <= x_hi; x += kFloatBlock) {
    FloatBlock a = LoadBlock(rows[0] + x);
    for (int r = 1; r < n; ++r) a += LoadBlock(rows[r] + x);
    StoreBlock(out + x, a * scale);
  }
  for (; x < x_hi; ++x) {
    float acc = rows[0][x];
    for (int r = 1; r < n; ++r) acc += rows[r][x];
    out[x] = acc * scale;
  }
}

#pragma GCC diagnostic pop

// Bins of the ring between the (2 hx + 1) x (2 hy + 1) box and the
// (2 ix + 1) x (2 iy + 1) box inside it.
inline double RingBins(int hx, int hy, int ix, int iy) {
  return double(2 * hx + 1) * (2 * hy + 1) - double(2 * ix + 1) * (2 * iy + 1);
}

// The half-width, at most `outer`, of a box about bin b that stays inside
// the n bins of its axis: the annulus boxes shrink symmetrically near the
// frame's edges.
inline int FittingHalfWidth(int b, int n, int outer) { return std::min({outer, b, n - 1 - b}); }

// Mean over the annulus of bins between the (2 inner + 1)^2 and the
// (2 outer + 1)^2 boxes around each bin, from separable box sums (rows,
// then columns; in float: the sums of ~50 bins lose ~1e-6 of the level).
// Near the edges both boxes shrink symmetrically about the bin (so a linear
// gradient still cancels); the factor by which the smaller annulus raises the
// filter's noise, sqrt(k2 + ks / n_bin) / sqrt(k2 + ks / n_full), depends on
// the two half-widths only: `inflation` row hy (0..outer) holds it for the
// bins of a bin row whose vertical half-width is hy (outer inside).
void AnnulusMeans(const cv::Mat1f& means, int inner, int outer, double bin_area_px, double k2,
                  double ks, cv::Mat1f* row_sums, cv::Mat1f* annulus, cv::Mat1f* inflation,
                  double* full_annulus_px) {
  const int bw = means.cols;
  const int bh = means.rows;
  annulus->create(bh, bw);
  inflation->create(outer + 1, bw);
  const double n_full = RingBins(outer, outer, inner, inner);
  *full_annulus_px = n_full * bin_area_px;
  const double full_var = k2 + ks / *full_annulus_px;
  auto inflation_for = [&](double n) {
    return static_cast<float>(std::sqrt((k2 + ks / (n * bin_area_px)) / full_var));
  };
  // Columns whose boxes fit along x: rows of box sums, then the ring over
  // as many rows as fit along y (fewer near the top and bottom).
  const int x_lo = outer, x_hi = bw - outer;
  if (x_hi > x_lo) {
    // Per bin row: the sum over the ring's columns (ring row slot) and over
    // the whole box's (slot + slots). The annulus of a bin is then the
    // ring columns of the rows within the inner half-width and the whole
    // box of the rows beyond it: 2 hy + 1 rows, all added. The row sums
    // live in a ring of 2 outer + 1 slots (bh if fewer), each computed
    // just before the first output row that needs it.
    const int slots = std::min(2 * outer + 1, bh);
    if (row_sums->rows != 2 * slots || row_sums->cols != bw) {
      row_sums->create(2 * slots, bw);
      *row_sums = 0.0f;
    }
    int summed_through = -1;
    std::vector<const float*> rows(2 * static_cast<size_t>(outer) + 1);
    for (int by = 0; by < bh; ++by) {
      while (summed_through < std::min(bh - 1, by + outer)) {
        ++summed_through;
        const int slot = summed_through % slots;
        BoxRowSumsOf(means[summed_through], bw, x_lo, x_hi, inner, outer, (*row_sums)[slot],
                     (*row_sums)[slots + slot]);
      }
      const int hy = FittingHalfWidth(by, bh, outer);
      const int iy = std::min(inner, hy);
      for (int dy = -hy; dy <= hy; ++dy) {
        rows[dy + hy] = (*row_sums)[(std::abs(dy) <= iy ? 0 : slots) + (by + dy) % slots];
      }
      const double n = RingBins(outer, hy, inner, iy);
      // Over every column, from 0 (aligned loads and stores; the edge
      // columns' sums are not used: their values are replaced below).
      SumRows(rows.data(), 2 * hy + 1, static_cast<float>(1.0 / n), 0, bw, (*annulus)[by]);
    }
  }
  // One value per pair of half-widths ((outer + 1)^2 of them), spread over
  // the rows' bins.
  std::vector<float> by_hx(static_cast<size_t>(outer) + 1);
  for (int hy = 0; hy <= outer; ++hy) {
    for (int hx = 0; hx <= outer; ++hx) {
      const double n = RingBins(hx, hy, std::min(inner, hx), std::min(inner, hy));
      // Inside, the full annulus (exactly 1); a one-bin-wide frame edge
      // (no ring) takes the bin itself, and its noise.
      by_hx[hx] = hx == outer && hy == outer ? 1.0f : inflation_for(n > 0.0 ? n : 1.0);
    }
    float* infl = (*inflation)[hy];
    for (int bx = 0; bx < bw; ++bx) infl[bx] = by_hx[FittingHalfWidth(bx, bw, outer)];
  }
  // The columns near the left and right edges (all of them in a frame
  // narrower than the ring), over the shrunken boxes: from summed-area
  // tables of the two strips of 2 outer + 1 columns their boxes stay in.
  const int strip = std::min(bw, 2 * outer + 1);
  cv::Mat1d left, right;
  cv::integral(means.colRange(0, strip), left, CV_64F);
  cv::integral(means.colRange(bw - strip, bw), right, CV_64F);
  auto box = [&](int bx, int by, int hx, int hy) {
    const bool is_left = bx - hx >= 0 && bx + hx < strip;
    const cv::Mat1d& ii = is_left ? left : right;
    const int c = is_left ? 0 : bw - strip;
    const int x0 = bx - hx - c, x1 = bx + hx + 1 - c, y0 = by - hy, y1 = by + hy + 1;
    return ii(y1, x1) - ii(y0, x1) - ii(y1, x0) + ii(y0, x0);
  };
  for (int by = 0; by < bh; ++by) {
    float* out = (*annulus)[by];
    for (int bx = 0; bx < bw; ++bx) {
      if (bx >= x_lo && bx < x_hi) {
        bx = x_hi - 1;
        continue;
      }
      const int hx = FittingHalfWidth(bx, bw, outer), hy = FittingHalfWidth(by, bh, outer);
      const int ix = std::min(inner, hx), iy = std::min(inner, hy);
      const double n = RingBins(hx, hy, ix, iy);
      // A one-bin-wide frame edge: the bin itself.
      out[bx] = n > 0.0 ? static_cast<float>((box(bx, by, hx, hy) - box(bx, by, ix, iy)) / n)
                        : means(by, bx);
    }
  }
}

// Second moment [px^2] per axis, about a pixel, of the weights with which
// the annulus mean at that pixel averages the frame: the ring of bins
// (half-widths h outside, i inside, along this axis; the other axis's
// half-widths hy, iy), each bin's own pixels, and the bilinear
// interpolation between bin centres (averaged over the pixel phases).
double RingMomentPx2(int h, int i, int hy, int iy, int bin) {
  auto sum_x2 = [](int hx, int hy_) {  // sum of x^2 over a (2hx+1)(2hy+1) box of bins
    return double(2 * hy_ + 1) * hx * (hx + 1) * (2 * hx + 1) / 3.0;
  };
  const double n = RingBins(h, hy, i, iy);
  if (n <= 0.0) return 0.0;
  const double ring_bins2 = (sum_x2(h, hy) - sum_x2(i, iy)) / n;
  double interpolation = 0.0;  // mean of t (1 - t) bin^2 over the pixel phases
  for (int p = 0; p < bin; ++p) {
    const double t = (p + 0.5) / bin - 0.5;
    const double f = t < 0.0 ? t + 1.0 : t;
    interpolation += f * (1.0 - f);
  }
  interpolation *= double(bin) * bin / bin;
  return ring_bins2 * bin * bin + (double(bin) * bin - 1.0) / 12.0 + interpolation;
}

// Removes the background curvature the annulus mean carries: for a locally
// quadratic background b the matched filter sees b plus half its second
// derivatives times the kernel's second moment, the annulus mean b plus half
// of them times the ring's (~25 px^2 per axis for the default ring), so
// clutter peaks and ridges leave a positive residual. The second derivatives
// come from nested boxes of bins:
//   b_xx / 2 = (mean over (2W+1)^2 bins - mean over (2w+1) x (2W+1)) / (m_W - m_w),
// m the per-axis second moment of a box, w = W / 2 (b_yy likewise), on the
// clipped bins (ClipBins: sources, hot and dead pixels do not enter). They
// are evaluated every kCurvatureStrideBins bins (they are smooth on the box
// scale) and interpolated bilinearly. The boxes stay inside the frame (their
// centre is clamped, so near the edges the curvature is the one a few bins
// in).
constexpr int kCurvatureStrideBins = 4;
// How far ahead of the matched filter's newest row the frame is prefetched
// (rows; 1, 2 and 8 gained less in interleaved runs).
constexpr int kFramePrefetchRows = 4;
// Phases [bytes past a multiple of 4 KB] of the rows FilteredSnrRow loads
// (the SNR rows it stores are at 0; MatchedFilterAndThreshold), and the
// span they take beyond a row's width.
constexpr int kPaddedPhaseBytes = 256;
constexpr int kBinRowPhaseBytes = 512;
constexpr int kInflationPhaseBytes = 768;
constexpr int kNoisePhaseBytes = 1280;
constexpr int kRowPhaseSpanBytes = 1536;
// Floats of padding on each side of the padded rows, at least.
constexpr int kAlignedRowPad = 16;
// Floats before and after each of ClipBins' sorted rows (one is read; 16
// keep the rows 64-byte aligned where the bin rows are a multiple of 16).
constexpr int kSortedPad = 16;
// The curvature's input is capped at the mesh level + this many times the
// cell's spread of bin means (noise and clutter): far above any clutter of
// the cell, far below a saturated plume.
constexpr double kCurvatureCeilingSpreads = 6.0;

// The median of three values.
inline float Median3(float a, float b, float c) {
  return std::max(std::min(a, b), std::min(std::max(a, b), c));
}

// sums[x] += min(values[x], centre[x] + half[x], ceiling[x]): a row of the
// curvature's capped input added to the running column sums (in double:
// they run over the whole frame).
IRTRACK_VECTOR_CLONES void AddCappedRow(const float* __restrict values,
                                        const float* __restrict centre,
                                        const float* __restrict half,
                                        const float* __restrict ceiling, int n,
                                        double* __restrict sums) {
  for (int x = 0; x < n; ++x) {
    sums[x] += std::min(values[x], std::min(centre[x] + half[x], ceiling[x]));
  }
}

constexpr int kPrefixChains = 4;

// The prefix sums pa[0] = 0, pa[x + 1] = pa[x] + a1[x] - a0[x] of a1 - a0
// and likewise of b1 - b0. The rows are cut into kPrefixChains pieces whose
// running sums are independent chains of additions (one chain per row waits
// out an addition's latency at every element), then each piece is offset by
// the totals before it (that pass is vector code).
IRTRACK_VECTOR_CLONES void PrefixSumsOfDifferences(const double* a1, const double* a0,
                                                   const double* b1, const double* b0, int n,
                                                   double* pa, double* pb) {
  const int len = (n + kPrefixChains - 1) / kPrefixChains;
  double ra[kPrefixChains] = {}, rb[kPrefixChains] = {};
  pa[0] = pb[0] = 0.0;
  for (int k = 0; k < len; ++k) {
    for (int c = 0; c < kPrefixChains; ++c) {
      const int x = c * len + k;
      if (x >= n) continue;  // the last piece may be shorter
      ra[c] += a1[x] - a0[x];
      rb[c] += b1[x] - b0[x];
      pa[x + 1] = ra[c];
      pb[x + 1] = rb[c];
    }
  }
  double oa = 0.0, ob = 0.0;
  for (int c = 1; c < kPrefixChains; ++c) {
    oa += ra[c - 1];
    ob += rb[c - 1];
    for (int x = c * len; x < std::min(n, (c + 1) * len); ++x) {
      pa[x + 1] += oa;
      pb[x + 1] += ob;
    }
  }
}

// out[4 i + q] = nodes[i] + (q / 4) (nodes[i + 1] - nodes[i]) for i < intervals.
IRTRACK_VECTOR_CLONES void UpsampleStride4(const float* __restrict nodes, int intervals,
                                           float* __restrict out) {
  for (int i = 0; i < intervals; ++i) {
    const float a = nodes[i], d = nodes[i + 1] - nodes[i];
    out[4 * i] = a;
    out[4 * i + 1] = a + 0.25f * d;
    out[4 * i + 2] = a + 0.5f * d;
    out[4 * i + 3] = a + 0.75f * d;
  }
}

// a -= k (cxx + cyy).
IRTRACK_VECTOR_CLONES void SubtractCurvature(const float* __restrict cxx,
                                             const float* __restrict cyy, int n, float k,
                                             float* __restrict a) {
  for (int x = 0; x < n; ++x) a[x] -= k * (cxx[x] + cyy[x]);
}

// out = (1 - f) a + f b (rows of nodes, of pixels).
IRTRACK_VECTOR_CLONES void LerpRows(const float* a, const float* b, float f, int n, float* out) {
  const float g = 1.0f - f;
  for (int x = 0; x < n; ++x) out[x] = g * a[x] + f * b[x];
}

// The three sorted values of each column of three rows.
IRTRACK_VECTOR_CLONES void SortColumns3(const float* __restrict r0, const float* __restrict r1,
                                        const float* __restrict r2, int n, float* __restrict lo,
                                        float* __restrict mid, float* __restrict hi) {
  for (int x = 0; x < n; ++x) {
    const float a = r0[x], b = r1[x], c = r2[x];
    const float l = std::min(a, b), h = std::max(a, b);
    lo[x] = std::min(l, c);
    const float m = std::max(l, c);
    mid[x] = std::min(m, h);
    hi[x] = std::max(m, h);
  }
}

// out[x] = clamp(row[x], m - half[x], m + half[x]), m the median of the nine
// values of the sorted columns l, x, r (exact for any nine values: the
// median of max(lows), median(mids) and min(highs)).
__attribute__((always_inline)) inline void ClipToMedianOfColumns(
    const float* row, const float* lo, const float* mid, const float* hi, const float* half,
    int l, int x, int r, float* out) {
  const float a = std::max(std::max(lo[l], lo[x]), lo[r]);
  const float c = std::min(std::min(hi[l], hi[x]), hi[r]);
  const float m = Median3(a, Median3(mid[l], mid[x], mid[r]), c);
  out[x] = std::clamp(row[x], m - half[x], m + half[x]);
}

// That for the 3 x 3 values around each x in [0, n): the sorted columns
// -1 and n are read (the caller's padding). From x = 0, so that the loads
// at x and the stores are aligned with the rows.
IRTRACK_VECTOR_CLONES void ClipToMedian9(const float* row, const float* lo, const float* mid,
                                         const float* hi, const float* half, int n, float* out) {
  for (int x = 0; x < n; ++x) ClipToMedianOfColumns(row, lo, mid, hi, half, x - 1, x, x + 1, out);
}

// The bins the local background and its curvature are computed from, each
// clipped to the median of its 3 x 3 neighbourhood +- clip_sigma times the
// noise of a bin mean (the mesh noise at the nearest node / bin): a dead or
// hot pixel or a point source in a bin (PSF sigma below ~1.5 bins) does not
// reach the annulus means around it (a dead pixel in the ring would lower
// the background of ~100 pixels by ~1 sigma and put a ring of false
// detections around it), while the smooth clutter passes untouched.
void ClipBins(const cv::Mat1f& bins, const BackgroundMesh& mesh, double clip_sigma, int bin,
              CurvatureScratch* scratch) {
  CurvatureScratch& cs = *scratch;
  const int bw = bins.cols, bh = bins.rows;
  cs.clipped.create(bh, bw);
  // Each sorted row starts kSortedPad floats into its padded row, which
  // holds the edge column repeated on each side (ClipToMedian9 reads x - 1
  // and x + 1 at every column).
  cs.sorted.create(3, bw + 2 * kSortedPad);
  const std::vector<float>& nx_px = mesh.node_x_px();
  const std::vector<float>& ny_px = mesh.node_y_px();
  const int cells_x = mesh.cells_x(), cells_y = mesh.cells_y();
  // Per mesh row of nodes, at every bin column (nearest node): the clip
  // half-width and the ceiling of the curvature's input (CorrectCurvature).
  cs.half_rows.create(cells_y, bw);
  cs.ceiling_rows.create(cells_y, bw);
  cs.node_column.resize(bw);
  for (int bx = 0, ni = 0; bx < bw; ++bx) {
    const double u_px = (bx + 0.5) * bin - 0.5;
    while (ni + 1 < cells_x && std::fabs(nx_px[ni + 1] - u_px) < std::fabs(nx_px[ni] - u_px)) ++ni;
    cs.node_column[bx] = ni;
  }
  cs.node_half.resize(cells_x);
  cs.node_ceiling.resize(cells_x);
  for (int nj = 0; nj < cells_y; ++nj) {
    // The row's values per node, then spread over the bins.
    for (int ni = 0; ni < cells_x; ++ni) {
      const int k = nj * cells_x + ni;
      cs.node_half[ni] = static_cast<float>(clip_sigma * mesh.noise_dn()[k] / bin);
      cs.node_ceiling[ni] = static_cast<float>(mesh.level_dn()[k] +
                                               kCurvatureCeilingSpreads * mesh.level_spread_dn()[k]);
    }
    float* half = cs.half_rows[nj];
    float* ceiling = cs.ceiling_rows[nj];
    for (int bx = 0; bx < bw; ++bx) {
      half[bx] = cs.node_half[cs.node_column[bx]];
      ceiling[bx] = cs.node_ceiling[cs.node_column[bx]];
    }
  }
  cs.node_row.resize(bh);
  int nj = 0;
  for (int by = 0; by < bh; ++by) {
    const double v_px = (by + 0.5) * bin - 0.5;
    while (nj + 1 < cells_y && std::fabs(ny_px[nj + 1] - v_px) < std::fabs(ny_px[nj] - v_px)) ++nj;
    cs.node_row[by] = nj;
  }
  for (int by = 0; by < bh; ++by) {
    const float* half = cs.half_rows[cs.node_row[by]];
    const float* r0 = bins[std::max(0, by - 1)];
    const float* r1 = bins[by];
    const float* r2 = bins[std::min(bh - 1, by + 1)];
    float* lo = cs.sorted[0] + kSortedPad;
    float* mid = cs.sorted[1] + kSortedPad;
    float* hi = cs.sorted[2] + kSortedPad;
    SortColumns3(r0, r1, r2, bw, lo, mid, hi);
    // The first and last columns take the median of their 2 x 3
    // neighbourhood's 3 x 3 with the edge column repeated.
    for (float* sorted : {lo, mid, hi}) {
      sorted[-1] = sorted[0];
      sorted[bw] = sorted[bw - 1];
    }
    ClipToMedian9(r1, lo, mid, hi, half, bw, cs.clipped[by]);
  }
}

void CorrectCurvature(const cv::Mat1f& bins, int inner, int outer, int bin, int box_bins,
                      double kernel_moment_px2, CurvatureScratch* scratch, cv::Mat1f* annulus) {
  const int bw = annulus->cols, bh = annulus->rows;
  const int big = std::min({box_bins, (bw - 1) / 2, (bh - 1) / 2});
  const int small = big / 2;
  if (big < 2 || small < 1) return;
  CurvatureScratch& cs = *scratch;
  auto moment_px2 = [&](int h) { return double(bin) * bin * h * (h + 1) / 3.0; };
  const double inv_dm = 1.0 / (moment_px2(big) - moment_px2(small));
  const int stride = kCurvatureStrideBins;
  const int nx = (bw - 1 + stride - 1) / stride + 1, ny = (bh - 1 + stride - 1) / stride + 1;
  auto node = [&](int i, int n) { return std::min(i * stride, n - 1); };
  cs.grid_xx.resize(static_cast<size_t>(nx) * ny);
  cs.grid_yy.resize(cs.grid_xx.size());
  cs.psmall.resize(bw + 1);
  cs.pbig.resize(bw + 1);
  const double inv_full = 1.0 / (double(2 * big + 1) * (2 * big + 1));
  const double inv_narrow = 1.0 / (double(2 * small + 1) * (2 * big + 1));
  // The boxes' column sums over rows [by - h, by + h] are differences of
  // the running column sums S(r) of rows 0..r, S(by + h) - S(by - h - 1):
  // one pass over the rows instead of 2 big + 1 rows per node row. The S
  // rows the node rows need (bin row by, clamped inside the frame, per
  // node row) are kept in a ring of 2 big + 2 slots: a slot is reused only
  // after the last node row that reads it.
  const int ring = 2 * big + 2;
  cs.node_by.resize(ny);
  cs.snapshot_row.assign(bh, 0);
  for (int j = 0; j < ny; ++j) {
    const int by = std::clamp(node(j, bh), big, bh - 1 - big);
    cs.node_by[j] = by;
    for (const int r : {by - big - 1, by - small - 1, by + small, by + big}) {
      if (r >= 0) cs.snapshot_row[r] = 1;
    }
  }
  cs.column_sums.assign(bw, 0.0);
  cs.snapshots.resize(static_cast<size_t>(ring) * bw);
  cs.zero_row.assign(bw, 0.0);  // S(-1)
  auto snapshot = [&](int r) -> const double* {
    return r < 0 ? cs.zero_row.data() : cs.snapshots.data() + static_cast<size_t>(r % ring) * bw;
  };
  // The curvature's input: the clipped bins, also capped at the annulus
  // mean + clip_sigma noise (the annulus of a compact source's own bins
  // excludes it, so a source wider than a bin does not enter either) and at
  // the mesh level + kCurvatureCeilingSpreads times the cell's spread (the
  // core of a saturated plume, whose annulus it fills).
  int next = 0;  // the next node row
  for (int y = 0; y < bh && next < ny; ++y) {
    const int nj = cs.node_row[y];
    AddCappedRow(bins[y], (*annulus)[y], cs.half_rows[nj], cs.ceiling_rows[nj], bw,
                 cs.column_sums.data());
    if (cs.snapshot_row[y]) {
      std::copy(cs.column_sums.begin(), cs.column_sums.end(),
                cs.snapshots.begin() + static_cast<std::ptrdiff_t>(y % ring) * bw);
    }
    for (; next < ny && cs.node_by[next] + big == y; ++next) {
      const int by = cs.node_by[next];
      PrefixSumsOfDifferences(snapshot(by + small), snapshot(by - small - 1), snapshot(by + big),
                              snapshot(by - big - 1), bw, cs.psmall.data(), cs.pbig.data());
      for (int i = 0; i < nx; ++i) {
        const int bx = std::clamp(node(i, bw), big, bw - 1 - big);
        const double full = (cs.pbig[bx + big + 1] - cs.pbig[bx - big]) * inv_full;
        const double narrow_x = (cs.pbig[bx + small + 1] - cs.pbig[bx - small]) * inv_narrow;
        const double narrow_y = (cs.psmall[bx + big + 1] - cs.psmall[bx - big]) * inv_narrow;
        cs.grid_xx[next * nx + i] = static_cast<float>((full - narrow_x) * inv_dm);
        cs.grid_yy[next * nx + i] = static_cast<float>((full - narrow_y) * inv_dm);
      }
    }
  }
  std::vector<float>* grid_xx = &cs.grid_xx;
  std::vector<float>* grid_yy = &cs.grid_yy;
  std::vector<float>* row_xx = &cs.row_xx;
  std::vector<float>* row_yy = &cs.row_yy;
  // The ring's moment less the kernel's, per axis: one value inside, the
  // shrunken ring's near the edges (AnnulusMeans). It depends on the
  // ring's half-widths only, (outer + 1)^2 values: tabulated.
  const int sides = outer + 1;
  cs.excess.resize(static_cast<size_t>(sides) * sides);
  for (int h = 0; h <= outer; ++h) {
    for (int ho = 0; ho <= outer; ++ho) {
      cs.excess[static_cast<size_t>(h) * sides + ho] =
          RingMomentPx2(h, std::min(inner, h), ho, std::min(inner, ho), bin) - kernel_moment_px2;
    }
  }
  auto excess = [&](int b, int n, int other_b, int other_n) {
    const int h = FittingHalfWidth(b, n, outer);
    const int ho = FittingHalfWidth(other_b, other_n, outer);
    return cs.excess[static_cast<size_t>(h) * sides + ho];
  };
  const float interior = static_cast<float>(cs.excess[static_cast<size_t>(outer) * sides + outer]);
  row_xx->resize(static_cast<size_t>(nx) * stride + 1);
  row_yy->resize(row_xx->size());
  std::vector<float>& node_xx = cs.node_xx;
  std::vector<float>& node_yy = cs.node_yy;
  node_xx.resize(nx);
  node_yy.resize(nx);
  for (int by = 0; by < bh; ++by) {
    const int j = std::min(by / stride, std::max(0, ny - 2));
    const int j1 = std::min(j + 1, ny - 1);
    const float fy = j1 == j ? 0.0f
                             : static_cast<float>(by - node(j, bh)) / (node(j1, bh) - node(j, bh));
    // The curvatures of this bin row at every bin, linear between nodes.
    float* cxx = row_xx->data();
    float* cyy = row_yy->data();
    LerpRows(grid_xx->data() + static_cast<size_t>(j) * nx, grid_xx->data() + static_cast<size_t>(j1) * nx,
             fy, nx, node_xx.data());
    LerpRows(grid_yy->data() + static_cast<size_t>(j) * nx, grid_yy->data() + static_cast<size_t>(j1) * nx,
             fy, nx, node_yy.data());
    const int full = std::min(nx - 1, (bw - 1) / stride);  // intervals of stride bins
    UpsampleStride4(node_xx.data(), full, cxx);
    UpsampleStride4(node_yy.data(), full, cyy);
    for (int i = full; i < nx; ++i) {
      if (i + 1 == nx) {
        cxx[node(i, bw)] = node_xx[i];
        cyy[node(i, bw)] = node_yy[i];
        break;
      }
      const int x0 = node(i, bw), x1 = node(i + 1, bw);
      for (int x = x0; x < x1; ++x) {
        const float f = static_cast<float>(x - x0) / static_cast<float>(x1 - x0);
        cxx[x] = node_xx[i] + f * (node_xx[i + 1] - node_xx[i]);
        cyy[x] = node_yy[i] + f * (node_yy[i + 1] - node_yy[i]);
      }
    }
    float* a = (*annulus)[by];
    const bool edge_row = by < outer || by + outer >= bh;
    if (!edge_row && bw > 2 * outer) {
      SubtractCurvature(cxx + outer, cyy + outer, bw - 2 * outer, interior, a + outer);
    }
    for (int bx = 0; bx < bw; ++bx) {
      if (!edge_row && bx >= outer && bx < bw - outer) {
        bx = bw - outer - 1;
        continue;
      }
      a[bx] -= static_cast<float>(excess(bx, bw, by, bh) * cxx[bx] + excess(by, bh, bx, bw) * cyy[bx]);
    }
  }
}

// Linear interpolation along one row of values given at x = x0 + k * step
// (constant beyond the first and last): the node index and weight of each x
// are computed once per frame, the row is then a gather and a lerp.
void InterpolationWeights(int count, double x0, double step, int width, std::vector<int>* index,
                          std::vector<float>* weight) {
  index->resize(width);
  weight->resize(width);
  for (int x = 0; x < width; ++x) {
    const double t = std::clamp((x - x0) / step, 0.0, double(count - 1));
    const int k = std::min(count - 2, static_cast<int>(t));
    (*index)[x] = std::max(0, k);
    (*weight)[x] = count < 2 ? 0.0f : static_cast<float>(t - std::max(0, k));
  }
}

IRTRACK_VECTOR_CLONES void InterpolateWithWeights(const float* values, const int* index,
                                                  const float* weight, int width, float* row,
                                                  int count) {
  if (count < 2) {
    for (int x = 0; x < width; ++x) row[x] = values[0];
    return;
  }
  for (int x = 0; x < width; ++x) {
    const float a = values[index[x]];
    const float b = values[index[x] + 1];
    row[x] = a + weight[x] * (b - a);
  }
}

// mask = snr > threshold * calibration; returns whether any is set.
IRTRACK_VECTOR_CLONES bool ThresholdSnr(const float* snr, const float* calibration, int width,
                                        float threshold, unsigned char* mask) {
  unsigned char any = 0;
  for (int x = 0; x < width; ++x) {
    const unsigned char hit = snr[x] > threshold * calibration[x] ? 255 : 0;
    mask[x] = hit;
    any |= hit;
  }
  return any != 0;
}

// Values of a mesh map along one image row, linear between node columns.
IRTRACK_VECTOR_CLONES void InterpolateRow(const BackgroundMesh& mesh,
                                          const std::vector<float>& values, int y, int width,
                                          float* row) {
  int y0, y1;
  float fy;
  BackgroundMesh::Bracket(mesh.node_y_px(), y, &y0, &y1, &fy);
  const int nx = mesh.cells_x();
  const std::vector<float>& cx = mesh.node_x_px();
  auto node = [&](int i) {
    return (1.0f - fy) * values[y0 * nx + i] + fy * values[y1 * nx + i];
  };
  const int first = std::clamp(static_cast<int>(std::ceil(cx.front())), 0, width);
  const float v_first = node(0);
  for (int x = 0; x < first; ++x) row[x] = v_first;
  for (int i = 0; i + 1 < nx; ++i) {
    const int xa = std::clamp(static_cast<int>(std::ceil(cx[i])), 0, width);
    const int xb = std::clamp(static_cast<int>(std::ceil(cx[i + 1])), 0, width);
    const float va = node(i);
    const float slope = (node(i + 1) - va) / (cx[i + 1] - cx[i]);
    for (int x = xa; x < xb; ++x) row[x] = va + slope * (x - cx[i]);
  }
  const int last = std::clamp(static_cast<int>(std::ceil(cx.back())), 0, width);
  const float v_last = node(nx - 1);
  for (int x = last; x < width; ++x) row[x] = v_last;
}

// Pixels 2k + 1 and 2k + 2 for k in [k_begin, k_end): between centres k
// and k + 1.
__attribute__((always_inline)) inline void UpsamplePairs2(const float* __restrict values,
                                                          int k_begin, int k_end,
                                                          float* __restrict row) {
  float* __restrict out = row + 1;
  for (int k = k_begin; k < k_end; ++k) {
    const float a = values[k], b = values[k + 1];
    out[2 * k] = 0.75f * a + 0.25f * b;
    out[2 * k + 1] = 0.25f * a + 0.75f * b;
  }
}

#if IRTRACK_X86_INTRINSICS
#pragma GCC diagnostic push
// GCC 12's permute intrinsic trips -Wmaybe-uninitialized on the undefined
// pass-through operand inside its own header.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
// Pixels [16, 16 + 16 blocks) of UpsampleBins2 with AVX-512, each block of
// 16 pixels stored aligned (row 64-byte aligned) from one load of 16
// centres, the ten it lies between permuted into place: the portable
// loop's pairs start at pixel 1, so all its stores split across cache
// lines. The same operations per pixel (fused as GCC fuses them in
// UpsamplePairs2's vector loop; its scalar remainder may differ by an ulp).
// Returns the number of blocks done.
__attribute__((target("arch=x86-64-v4"))) int UpsampleBins2Avx512(const float* values, int count,
                                                                  int pairs, float* row) {
  // Pixel x + i, x = 16 b: centres k = x / 2 - 1 + ceil(i / 2) and k + 1.
  const __m512i first = _mm512_setr_epi32(0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 6, 6, 7, 7, 8);
  const __m512i second = _mm512_add_epi32(first, _mm512_set1_epi32(1));
  const __m512 wa = _mm512_setr_ps(0.25f, 0.75f, 0.25f, 0.75f, 0.25f, 0.75f, 0.25f, 0.75f, 0.25f,
                                   0.75f, 0.25f, 0.75f, 0.25f, 0.75f, 0.25f, 0.75f);
  const __m512 wb = _mm512_setr_ps(0.75f, 0.25f, 0.75f, 0.25f, 0.75f, 0.25f, 0.75f, 0.25f, 0.75f,
                                   0.25f, 0.75f, 0.25f, 0.75f, 0.25f, 0.75f, 0.25f);
  int blocks = 0;
  // Block b needs centres x / 2 - 1 .. x / 2 + 14 < count and its last
  // pixel x + 15 <= 2 pairs.
  for (int x = 16; x / 2 + 14 < count && x + 15 <= 2 * pairs; x += 16, ++blocks) {
    const __m512 centres = _mm512_loadu_ps(values + x / 2 - 1);
    const __m512 a = _mm512_permutexvar_ps(first, centres);
    const __m512 b = _mm512_permutexvar_ps(second, centres);
    _mm512_store_ps(row + x, _mm512_fmadd_ps(wa, a, _mm512_mul_ps(wb, b)));
  }
  return blocks;
}
#pragma GCC diagnostic pop
#endif

// Linear interpolation of values given at the centres of 2-px bins
// (x = 2k + 0.5) to every pixel of a row, constant beyond the first and
// last centres: the weights are 3/4 and 1/4 in turn, so no gather is
// needed. Equal to InterpolateWithWeights for bin 2.
// The portable loop, without the pairs [k_skip_begin, k_skip_end).
IRTRACK_VECTOR_CLONES void UpsampleBins2Portable(const float* __restrict values, int count,
                                                 int width, float* __restrict row, int k_skip_begin,
                                                 int k_skip_end) {
  if (count < 2) {
    for (int x = 0; x < width; ++x) row[x] = values[0];
    return;
  }
  row[0] = values[0];
  const int pairs = std::min(count - 1, (width - 1) / 2);
  UpsamplePairs2(values, 0, std::min(pairs, k_skip_begin), row);
  UpsamplePairs2(values, std::max(0, k_skip_end), pairs, row);
  for (int x = 2 * pairs + 1; x < width; ++x) {
    // Beyond the last centre (or the odd last pixel before it).
    const double t = (x - 0.5) / 2.0;
    const int k = std::min(count - 2, static_cast<int>(t));
    const float f = static_cast<float>(std::min(1.0, t - k));
    row[x] = values[k] + f * (values[k + 1] - values[k]);
  }
}

// UpsampleBins2Portable, by UpsampleBins2Avx512 where it can.
void UpsampleBins2(const float* values, int count, int width, float* row) {
#if IRTRACK_X86_INTRINSICS
  if (CpuHasX86_64V4() && count >= 2 && IsAligned64(row)) {
    // Pixels [16, 16 + 16 blocks) hold pairs k in [8, 7 + 8 blocks) and
    // one pixel of pairs 7 and 7 + 8 blocks: the portable loop does those.
    const int pairs = std::min(count - 1, (width - 1) / 2);
    const int blocks = UpsampleBins2Avx512(values, count, pairs, row);
    return UpsampleBins2Portable(values, count, width, row, 8, 7 + 8 * blocks);
  }
#endif
  UpsampleBins2Portable(values, count, width, row, 0, 0);
}

// row[x] = numerator / row[x].
IRTRACK_VECTOR_CLONES void ReciprocalRow(float* row, int n, float numerator) {
  for (int x = 0; x < n; ++x) row[x] = numerator / row[x];
}

// One row of the filtered SNR, fused: the row filter on the column filter's
// output (padded by R), the local background and the inverse noise
// (1 / (norm * noise), interpolated in x at the mesh's node rows) linear in
// y between two pre-interpolated rows, the noise inflated near the edges
// (inverse_inflation = 1 / inflation), and
//   snr = (filtered - scale * background) * inverse_noise * inverse_inflation.
// No division per pixel (it bounded the row at one per 5 cycles); the
// inverse noise is linear in y instead of the noise, which differs by
// f (1 - f) (dn / n)^2 between node rows: ~1e-4 for a 2 % step of the mesh.
// Returns the row's largest SNR (a row below the threshold cannot hold a hit).
struct SnrRowInputs {
  const float *b0, *b1;  // background rows, weights 1 - fb and fb
  float fb;
  const float *q0, *q1;  // inverse noise rows, weights 1 - fq and fq
  float fq;
  const float* inverse_inflation;
  float scale;  // sum of the 2-D kernel
};

// The row filter at x of a padded row.
template <int R>
__attribute__((always_inline)) inline float RowTaps(const float* row, const float* half, int r,
                                                    int x) {
  if constexpr (R > 0) r = R;
  float filtered = half[0] * row[x];
  for (int j = 1; j <= r; ++j) filtered += half[j] * (row[x - j] + row[x + j]);
  return filtered;
}

// A pixel's SNR from its filtered value and the rows' values at it, the
// background's weights gb, fb and the inverse noise's gq, fq.
__attribute__((always_inline)) inline float PixelSnr(float filtered, float bin0, float bin1,
                                                     float node0, float node1, float inflation,
                                                     float gb, float fb, float gq, float fq,
                                                     float scale) {
  const float background = gb * bin0 + fb * bin1;
  const float inverse_noise = (gq * node0 + fq * node1) * inflation;
  return (filtered - scale * background) * inverse_noise;
}

template <int R>
__attribute__((always_inline)) inline float FilteredSnrRowFixed(const float* __restrict padded,
                                                                const float* half, int radius,
                                                                const SnrRowInputs& in, int width,
                                                                float* __restrict snr) {
  const int r = R > 0 ? R : radius;
  const float gb = 1.0f - in.fb, gq = 1.0f - in.fq;
  const float *b0 = in.b0, *b1 = in.b1, *q0 = in.q0, *q1 = in.q1, *inflation = in.inverse_inflation;
  const float* row = padded + r;
  float highest = -std::numeric_limits<float>::infinity();
#pragma omp simd reduction(max : highest)
  for (int x = 0; x < width; ++x) {
    const float v = PixelSnr(RowTaps<R>(row, half, r, x), b0[x], b1[x], q0[x], q1[x],
                             inflation[x], gb, in.fb, gq, in.fq, in.scale);
    snr[x] = v;
    highest = std::max(highest, v);
  }
  return highest;
}

// The same for two rows that share the background, noise and inflation
// rows (weights fb0, fq0 and fb1, fq1): those rows are loaded once for both
// (the same operations per pixel as two calls). The rows' largest SNRs go
// to highest[0], highest[1].
template <int R>
__attribute__((always_inline)) inline void FilteredSnrRowPairFixed(
    const float* __restrict padded0, const float* __restrict padded1, const float* half,
    int radius, const SnrRowInputs& in, float fb1, float fq1, int width, float* __restrict snr0,
    float* __restrict snr1, float* highest) {
  const int r = R > 0 ? R : radius;
  const float gb0 = 1.0f - in.fb, gq0 = 1.0f - in.fq, gb1 = 1.0f - fb1, gq1 = 1.0f - fq1;
  const float *b0 = in.b0, *b1 = in.b1, *q0 = in.q0, *q1 = in.q1, *inflation = in.inverse_inflation;
  const float* row0 = padded0 + r;
  const float* row1 = padded1 + r;
  float h0 = -std::numeric_limits<float>::infinity(), h1 = h0;
#pragma omp simd reduction(max : h0, h1)
  for (int x = 0; x < width; ++x) {
    const float bin0 = b0[x], bin1 = b1[x], node0 = q0[x], node1 = q1[x], inf = inflation[x];
    const float v0 = PixelSnr(RowTaps<R>(row0, half, r, x), bin0, bin1, node0, node1, inf, gb0,
                              in.fb, gq0, in.fq, in.scale);
    const float v1 = PixelSnr(RowTaps<R>(row1, half, r, x), bin0, bin1, node0, node1, inf, gb1,
                              fb1, gq1, fq1, in.scale);
    snr0[x] = v0;
    snr1[x] = v1;
    h0 = std::max(h0, v0);
    h1 = std::max(h1, v1);
  }
  highest[0] = h0;
  highest[1] = h1;
}

IRTRACK_VECTOR_CLONES void FilteredSnrRowPair(const float* padded0, const float* padded1,
                                              const float* half, int radius,
                                              const SnrRowInputs& in, float fb1, float fq1,
                                              int width, float* snr0, float* snr1,
                                              float* highest) {
  WithRadius(radius, [&](auto r) __attribute__((always_inline)) {
    FilteredSnrRowPairFixed<decltype(r)::value>(padded0, padded1, half, radius, in, fb1, fq1,
                                                width, snr0, snr1, highest);
  });
}

#if IRTRACK_X86_INTRINSICS
#pragma GCC diagnostic push
// GCC 12's valignd intrinsic trips -Wmaybe-uninitialized on the undefined
// pass-through operand inside its own header.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
// The row filter's taps j = J..R at 16 pixels from three aligned blocks of
// the padded row (p, a, n: pixels x - 16, x, x + 16): the shifted pixels
// x -+ j come from lane shifts of them (valignd), not from loads at x -+ j,
// each of which splits across two cache lines (an AVX-512 load that is not
// 64-byte aligned takes two load slots: the unaligned taps bounded the
// loop). The same operations as RowTaps.
template <int J, int R>
__attribute__((target("arch=x86-64-v4"), always_inline)) inline __m512 RowTapsAvx512(
    __m512 p, __m512 a, __m512 n, const float* half, __m512 filtered) {
  if constexpr (J > R) {
    return filtered;
  } else {
    const __m512i pi = _mm512_castps_si512(p), ai = _mm512_castps_si512(a),
                  ni = _mm512_castps_si512(n);
    const __m512 left = _mm512_castsi512_ps(_mm512_alignr_epi32(ai, pi, 16 - J));
    const __m512 right = _mm512_castsi512_ps(_mm512_alignr_epi32(ni, ai, J));
    filtered = _mm512_fmadd_ps(_mm512_set1_ps(half[J]), _mm512_add_ps(left, right), filtered);
    return RowTapsAvx512<J + 1, R>(p, a, n, half, filtered);
  }
}

// FilteredSnrRowPairFixed for R <= 15 (a lane shift spans at most 15
// lanes) with AVX-512, for rows whose pixel 0 (padded + R) is 64-byte
// aligned and padded with at least max(R, 16) floats on each side (the
// arena's rows); the last width % 16 pixels by FilteredSnrRowPairFixed.
// The same operations per pixel, to rounding: which product of a pair the
// compiler fuses into a multiply-add in the portable loop may differ from
// the one fused here (for some radii it does).
template <int R>
__attribute__((target("arch=x86-64-v4"))) void FilteredSnrRowPairAvx512(
    const float* padded0, const float* padded1, const float* half, const SnrRowInputs& in,
    float fb1, float fq1, int width, float* snr0, float* snr1, float* highest) {
  static_assert(R >= 1 && R <= 15);
  const float* row0 = padded0 + R;
  const float* row1 = padded1 + R;
  const __m512 h0 = _mm512_set1_ps(half[0]);
  const __m512 gb0 = _mm512_set1_ps(1.0f - in.fb), fb0v = _mm512_set1_ps(in.fb);
  const __m512 gq0 = _mm512_set1_ps(1.0f - in.fq), fq0v = _mm512_set1_ps(in.fq);
  const __m512 gb1 = _mm512_set1_ps(1.0f - fb1), fb1v = _mm512_set1_ps(fb1);
  const __m512 gq1 = _mm512_set1_ps(1.0f - fq1), fq1v = _mm512_set1_ps(fq1);
  const __m512 scale = _mm512_set1_ps(in.scale);
  __m512 m0 = _mm512_set1_ps(-std::numeric_limits<float>::infinity()), m1 = m0;
  __m512 p0 = _mm512_load_ps(row0 - 16), a0 = _mm512_load_ps(row0);
  __m512 p1 = _mm512_load_ps(row1 - 16), a1 = _mm512_load_ps(row1);
  int x = 0;
  for (; x + 16 <= width; x += 16) {
    const __m512 n0 = _mm512_load_ps(row0 + x + 16), n1 = _mm512_load_ps(row1 + x + 16);
    const __m512 f0 = RowTapsAvx512<1, R>(p0, a0, n0, half, _mm512_mul_ps(h0, a0));
    const __m512 f1 = RowTapsAvx512<1, R>(p1, a1, n1, half, _mm512_mul_ps(h0, a1));
    const __m512 bin0 = _mm512_loadu_ps(in.b0 + x), bin1 = _mm512_loadu_ps(in.b1 + x);
    const __m512 node0 = _mm512_loadu_ps(in.q0 + x), node1 = _mm512_loadu_ps(in.q1 + x);
    const __m512 inf = _mm512_loadu_ps(in.inverse_inflation + x);
    const __m512 v0 = _mm512_mul_ps(
        _mm512_fnmadd_ps(scale, _mm512_fmadd_ps(gb0, bin0, _mm512_mul_ps(fb0v, bin1)), f0),
        _mm512_mul_ps(_mm512_fmadd_ps(gq0, node0, _mm512_mul_ps(fq0v, node1)), inf));
    const __m512 v1 = _mm512_mul_ps(
        _mm512_fnmadd_ps(scale, _mm512_fmadd_ps(gb1, bin0, _mm512_mul_ps(fb1v, bin1)), f1),
        _mm512_mul_ps(_mm512_fmadd_ps(gq1, node0, _mm512_mul_ps(fq1v, node1)), inf));
    _mm512_storeu_ps(snr0 + x, v0);
    _mm512_storeu_ps(snr1 + x, v1);
    m0 = _mm512_max_ps(m0, v0);
    m1 = _mm512_max_ps(m1, v1);
    p0 = a0;
    a0 = n0;
    p1 = a1;
    a1 = n1;
  }
  alignas(64) float l0[16], l1[16];
  _mm512_store_ps(l0, m0);
  _mm512_store_ps(l1, m1);
  highest[0] = l0[0];
  highest[1] = l1[0];
  for (int i = 1; i < 16; ++i) {
    highest[0] = std::max(highest[0], l0[i]);
    highest[1] = std::max(highest[1], l1[i]);
  }
  if (x < width) {
    const SnrRowInputs tail{in.b0 + x, in.b1 + x, in.fb, in.q0 + x, in.q1 + x, in.fq,
                            in.inverse_inflation + x, in.scale};
    float tail_highest[2];
    FilteredSnrRowPairFixed<R>(padded0 + x, padded1 + x, half, R, tail, fb1, fq1, width - x,
                               snr0 + x, snr1 + x, tail_highest);
    highest[0] = std::max(highest[0], tail_highest[0]);
    highest[1] = std::max(highest[1], tail_highest[1]);
  }
}
#pragma GCC diagnostic pop
#endif

// FilteredSnrRowPair, by FilteredSnrRowPairAvx512 where the CPU has
// AVX-512, the radius is one of its instances and the rows are aligned.
void SnrRowPair(const float* padded0, const float* padded1, const float* half, int radius,
                const SnrRowInputs& in, float fb1, float fq1, int width, float* snr0, float* snr1,
                float* highest) {
#if IRTRACK_X86_INTRINSICS
  if (CpuHasX86_64V4() && radius >= 1 && radius <= 6 && IsAligned64(padded0 + radius) &&
      IsAligned64(padded1 + radius)) {
    return WithRadius(radius, [&](auto r) {
      if constexpr (decltype(r)::value > 0) {
        FilteredSnrRowPairAvx512<decltype(r)::value>(padded0, padded1, half, in, fb1, fq1, width,
                                                     snr0, snr1, highest);
      }
    });
  }
#endif
  FilteredSnrRowPair(padded0, padded1, half, radius, in, fb1, fq1, width, snr0, snr1, highest);
}

IRTRACK_VECTOR_CLONES float FilteredSnrRow(const float* padded, const float* half, int radius,
                                           const SnrRowInputs& in, int width, float* snr) {
  return WithRadius(radius, [&](auto r) __attribute__((always_inline)) {
    return FilteredSnrRowFixed<decltype(r)::value>(padded, half, radius, in, width, snr);
  });
}

// acc[x] |= row[x].
IRTRACK_VECTOR_CLONES void OrRow(const unsigned char* __restrict row, int n,
                                 unsigned char* __restrict acc) {
  for (int x = 0; x < n; ++x) acc[x] |= row[x];
}

}  // namespace

void DetectOptions::Validate() const {
  background.Validate();
  CheckRange("matched_filter_radius_sigma", matched_filter_radius_sigma, 1.0, 6.0);
  CheckRange("threshold_snr", threshold_snr, 2.0, 1e6);
  CheckRange("min_snr", min_snr, 0.0, 1e6);
  CheckRange("deblend_min_dip_snr", deblend_min_dip_snr, 0.0, 1e6);
  CheckRange("deblend_min_dip_fraction", deblend_min_dip_fraction, 0.0, 1.0);
  CheckRange("local_background_bin_px", local_background_bin_px, 1, 32);
  CheckRange("local_background_ring_bins", local_background_ring_bins, 1, 32);
  CheckRange("fit_half_width_sigma", fit_half_width_sigma, 1.5, 10.0);
  CheckRange("min_fit_half_width_px", min_fit_half_width_px, 1, 20);
  CheckRange("fit.max_iterations", fit.max_iterations, 1, 1000);
  CheckRange("fit.reweight_passes", fit.reweight_passes, 1, 10);
  CheckRange("fit.min_sigma_ratio", fit.min_sigma_ratio, 0.05, 1.0);
  CheckRange("fit.max_sigma_ratio", fit.max_sigma_ratio, 1.0, 20.0);
  CheckRange("extended_chi2_per_dof", extended_chi2_per_dof, 1.0, 1e9);
  CheckRange("extended_width_ratio", extended_width_ratio, 1.0, 100.0);
  CheckRange("footprint_sigma_floor_px", footprint_sigma_floor_px, 0.0, 100.0);
  plume.Validate();
  CheckRange("sharp_reject_sigma", sharp_reject_sigma, 0.0, 1e6);
  CheckRange("max_sources_per_frame", max_sources_per_frame, 1, 100000);
  CheckRange("max_component_extent_px", max_component_extent_px, 4, 100000);
  CheckRange("limb_exclusion_px", limb_exclusion_px, 0, kMaxLimbExclusionPx);
  CheckRange("curvature_box_bins", curvature_box_bins, 0, 64);
  CheckRange("shape_chi2_sigma", shape_chi2_sigma, 0.0, 1e6);
}

CentroidDetector::~CentroidDetector() = default;
CentroidDetector::CentroidDetector(CentroidDetector&&) noexcept = default;
CentroidDetector& CentroidDetector::operator=(CentroidDetector&&) noexcept = default;

CentroidDetector::CentroidDetector(const DetectOptions& options)
    : options_(options), curvature_(std::make_unique<CurvatureScratch>()) {
  options_.Validate();
}

void CentroidDetector::MatchedFilterAndThreshold(const cv::Mat1w& frame, double sigma_px) {
  StageClock lap;
  const int width = frame.cols;
  const int height = frame.rows;
  const int radius =
      std::max(1, static_cast<int>(std::ceil(options_.matched_filter_radius_sigma * sigma_px)));
  const int taps = 2 * radius + 1;
  kernel_.resize(taps);
  double sum = 0.0, sum2 = 0.0;
  for (int j = 0; j < taps; ++j) {
    kernel_[j] = static_cast<float>(IntegratedGaussian1D(j - radius, 0.0, sigma_px).value);
    sum += kernel_[j];
    sum2 += static_cast<double>(kernel_[j]) * kernel_[j];
  }
  // Local background: the mean over an annulus of bins around each bin,
  // interpolated bilinearly between bin centres. The inner box clears the
  // kernel's support from any of the four bins a pixel interpolates from, so
  // the source's own flux stays out of its background.
  const int bin = options_.local_background_bin_px;
  const int inner = (radius + bin + bin / 2) / bin;  // half-width in bins
  const int outer = inner + options_.local_background_ring_bins;
  if (bin != options_.background.bin_px) BinMeans(frame, bin, &bin_means_, &bin_scratch_);
  // Zero-sum kernel k(x) k(y) - sum(k)^2 * (annulus mean): its noise, for
  // white noise of unit variance, is sqrt(sum k^2 ^2 + sum(k)^4 / annulus).
  const double kernel_sum = sum * sum;
  double annulus_px = 0.0;
  ClipBins(bin_means_, mesh_, options_.background.clip_sigma, bin, curvature_.get());
  AnnulusMeans(curvature_->clipped, inner, outer, double(bin) * bin, sum2 * sum2,
               kernel_sum * kernel_sum, &annulus_row_sums_, &annulus_, &inflation_, &annulus_px);
  if (options_.curvature_box_bins > 0) {
    double m2 = 0.0;  // the 1-D kernel's second moment [px^2]
    for (int j = 0; j < taps; ++j) m2 += kernel_[j] * double(j - radius) * (j - radius);
    CorrectCurvature(curvature_->clipped, inner, outer, bin, options_.curvature_box_bins,
                     m2 / sum, curvature_.get(), &annulus_);
  }
  const double norm = std::sqrt(sum2 * sum2 + kernel_sum * kernel_sum / annulus_px);
  annulus_px_ = annulus_px;
  bin_px_ = bin;
  annulus_inner_bins_ = inner;
  annulus_outer_bins_ = outer;

  lap(&stage_times_.local_background_ms);
  calibration_row_.resize(width);
  // The rows of the pass below, each at a multiple of 4 KB plus a phase of
  // its own. A load whose address agrees in its low 12 bits with a store
  // still in flight waits for that store (4K aliasing); FilteredSnrRow
  // stores its SNR row at phase 0 and loads six other rows, whose phases
  // were whatever the allocator gave. Measured in interleaved runs, the
  // padded row 32 B behind the SNR row's phase cost the pass 0.18 ms per
  // frame against 256 B ahead of it. So every row it loads lies a few
  // hundred bytes ahead of the SNR rows' phase (a load never trails a
  // recent store in the low 12 bits).
  const int noise_rows = mesh_.cells_y();
  // The padding: the row filter's radius, and at least the 16 floats the
  // AVX-512 pair kernel reads on each side (FilteredSnrRowPairAvx512).
  const int row_pad = std::max(radius, kAlignedRowPad);
  const size_t row_bytes = std::max(
      static_cast<size_t>(width) * sizeof(float) + kRowPhaseSpanBytes,
      (static_cast<size_t>(width) + 2 * row_pad) * sizeof(float) + kPaddedPhaseBytes + 128);
  const size_t block = (row_bytes + 4095) / 4096 * 4096 / sizeof(float);  // floats
  enum : int {
    kPaddedBlock = 0,
    kPaddedBlock2 = 1,
    kBinRowBlocks = 2,
    kInflationBlocks = 6,
    kNoiseBlocks = 8
  };
  const size_t blocks = kNoiseBlocks + static_cast<size_t>(noise_rows) + height + 1;
  if (row_arena_floats_ < blocks * block) {
    // The old arena stays until the new one exists.
    std::unique_ptr<float[], FreeDeleter> arena(
        static_cast<float*>(std::aligned_alloc(4096, blocks * block * sizeof(float))));
    if (!arena) throw std::bad_alloc();
    row_arena_ = std::move(arena);
    row_arena_floats_ = blocks * block;
  }
  auto row_at = [&](size_t b, int phase_bytes) {
    return row_arena_.get() + b * block + static_cast<size_t>(phase_bytes) / sizeof(float);
  };
  // The padded row's phase puts padded[radius] (the row filter's centre
  // tap at x = 0) at kPaddedPhaseBytes (for radii up to 64 px; beyond, the
  // row starts at the block and its centre tap lies further ahead); the
  // second padded row's (rows in pairs) 128 B further.
  float* const padded_row =
      row_at(kPaddedBlock, std::max(0, kPaddedPhaseBytes - radius * static_cast<int>(sizeof(float))));
  float* const padded_row2 = row_at(
      kPaddedBlock2, std::max(0, kPaddedPhaseBytes + 128 - radius * static_cast<int>(sizeof(float))));
  float* const bin_rows[4] = {row_at(kBinRowBlocks, kBinRowPhaseBytes),
                              row_at(kBinRowBlocks + 1, kBinRowPhaseBytes + 128),
                              row_at(kBinRowBlocks + 2, kInflationPhaseBytes),
                              row_at(kBinRowBlocks + 3, kInflationPhaseBytes + 128)};
  float* const interior_inverse_inflation = row_at(kInflationBlocks, kInflationPhaseBytes + 256);
  float* const inflation_row = row_at(kInflationBlocks + 1, kInflationPhaseBytes + 384);
  auto inverse_noise_row = [&](int j) { return row_at(kNoiseBlocks + j, kNoisePhaseBytes); };
  if (mask_.rows != height || mask_.cols != width) {
    mask_.create(height, width);
    mask_.setTo(0);
    mask_dirty_.assign(height, 0);
  }
  // The SNR rows the later steps read are kept in slots of a pool: the rows
  // that may hold a hit to the end, the calibration's sample rows until their
  // row of mesh cells is calibrated (then their slots serve the next rows,
  // still in cache); the others are overwritten by the next row.
  free_slots_.clear();
  for (int k = height; k >= 0; --k) free_slots_.push_back(row_at(kNoiseBlocks + noise_rows + k, 0));
  snr_rows_.assign(height, nullptr);
  row_max_snr_.assign(height, -std::numeric_limits<float>::infinity());
  row_hit_.assign(height, 0);
  MarkSampleRows(height);
  calibration_.assign(static_cast<size_t>(mesh_.cells_x()) * mesh_.cells_y(), 1.0f);
  int calibrated_rows = 0;  // rows of mesh cells done
  const std::vector<int>& cell_edge_y = mesh_.edge_y_px();

  const float scale = static_cast<float>(kernel_sum);
  const float inv_norm = static_cast<float>(1.0 / norm);
  const double bin_centre0 = 0.5 * (bin - 1);  // centre of bin 0 [px]
  // Mesh noise rows interpolated along x, once per frame, inverted (and
  // divided by the filter's norm).
  for (int j = 0; j < noise_rows; ++j) {
    float* row = inverse_noise_row(j);
    InterpolateRow(mesh_, mesh_.noise_dn(), static_cast<int>(mesh_.node_y_px()[j]), width, row);
    ReciprocalRow(row, width, inv_norm);
  }
  // Local background and noise inflation along x from a row of bins; bin 2
  // (the default) needs no gather.
  InterpolationWeights(annulus_.cols, bin_centre0, bin, width, &bin_index_, &bin_weight_);
  auto bins_to_row = [&](const float* values, float* row) {
    if (bin == 2) {
      UpsampleBins2(values, annulus_.cols, width, row);
    } else {
      InterpolateWithWeights(values, bin_index_.data(), bin_weight_.data(), width, row,
                             annulus_.cols);
    }
  };
  // Away from the top and bottom edges the inflation depends on x only
  // (AnnulusMeans): one row serves every interior pixel row.
  const int interior_lo = outer, interior_hi = annulus_.rows - 1 - outer;  // bin rows
  if (interior_lo <= interior_hi) {
    bins_to_row(inflation_[outer], interior_inverse_inflation);
    ReciprocalRow(interior_inverse_inflation, width, 1.0f);
  }
  // Two bin rows of the local background (and of the edge inflation)
  // interpolated along x, cached.
  int cached[2] = {-1, -1};
  int cached_inflation[2] = {-1, -1};
  auto cached_bin_row = [&](int by) -> const float* {
    float* row = bin_rows[by % 2];
    if (cached[by % 2] != by) {
      bins_to_row(annulus_[by], row);
      cached[by % 2] = by;
    }
    return row;
  };
  auto cached_inflation_row = [&](int by) -> const float* {
    float* row = bin_rows[by % 2 + 2];
    if (cached_inflation[by % 2] != by) {
      bins_to_row(inflation_[FittingHalfWidth(by, annulus_.rows, outer)], row);
      cached_inflation[by % 2] = by;
    }
    return row;
  };
  const float thr = static_cast<float>(options_.threshold_snr);
  frame_rows_.resize(taps + 1);
  // Where row y interpolates the background and the noise from: linear in
  // y between rows of nodes that were interpolated in x once (two cached
  // bin rows, all mesh rows), the inflation inside or near an edge.
  struct RowWeights {
    int by0, by1, my0, my1;
    float fy, mfy;
    bool interior;
  };
  auto weights_of = [&](int y) {
    RowWeights w;
    const double fy_bins = (y - bin_centre0) / bin;
    w.by0 = std::clamp(static_cast<int>(std::floor(fy_bins)), 0, annulus_.rows - 1);
    w.by1 = std::min(annulus_.rows - 1, w.by0 + 1);
    w.fy = static_cast<float>(std::clamp(fy_bins - w.by0, 0.0, 1.0));
    BackgroundMesh::Bracket(mesh_.node_y_px(), y, &w.my0, &w.my1, &w.mfy);
    w.interior = w.by0 >= interior_lo && w.by1 <= interior_hi;
    return w;
  };
  auto inputs_of = [&](const RowWeights& w) {
    const float* inverse_inflation = interior_inverse_inflation;
    if (!w.interior) {
      LerpRows(cached_inflation_row(w.by0), cached_inflation_row(w.by1), w.fy, width,
               inflation_row);
      ReciprocalRow(inflation_row, width, 1.0f);
      inverse_inflation = inflation_row;
    }
    const float* b0 = cached_bin_row(w.by0);
    const float* b1 = cached_bin_row(w.by1);
    return SnrRowInputs{b0, b1, w.fy, inverse_noise_row(w.my0), inverse_noise_row(w.my1), w.mfy,
                        inverse_inflation, scale};
  };
  // The column filter's output padded with its end values for the row
  // filter (FilteredSnrRow).
  auto pad = [&](float* padded) {
    float* row = padded + radius;
    for (int j = 1; j <= row_pad; ++j) {
      row[-j] = row[0];
      row[width - 1 + j] = row[width - 1];
    }
  };
  // A row's SNR done: kept in its slot if it is a sample row or may hold a
  // hit (the calibration scales the threshold by >= 1: a row whose largest
  // SNR is below threshold_snr holds none), else the slot is free again.
  // A row of mesh cells complete: its calibration, then the slots of its
  // sample rows that hold no hit are free.
  auto finish_row = [&](int y, float highest, float* slot) {
    row_max_snr_[y] = highest;
    if (sample_row_[y] || highest > thr) {
      snr_rows_[y] = slot;
    } else {
      free_slots_.push_back(slot);
    }
    if (y + 1 == cell_edge_y[calibrated_rows + 1]) {
      CalibrateCellRow(calibrated_rows);
      for (int q = cell_edge_y[calibrated_rows]; q <= y; ++q) {
        if (snr_rows_[q] != nullptr && !(row_max_snr_[q] > thr)) {
          free_slots_.push_back(snr_rows_[q]);
          snr_rows_[q] = nullptr;
        }
      }
      ++calibrated_rows;
    }
  };
  auto take_slot = [&] {
    float* slot = free_slots_.back();
    free_slots_.pop_back();
    return slot;
  };
  for (int y = 0; y < height;) {
    // The column filter on the frame's rows (the taps' rows, clamped at the
    // top and bottom): the frame's pixels are converted in the column
    // filter, and no ring of filtered rows passes through the caches. Two
    // rows at a time where they share their background, noise and
    // inflation rows (rows 2k + 1 and 2k + 2 share their bin rows): each
    // frame row and each of those rows is loaded once for both.
    const RowWeights w = weights_of(y);
    RowWeights w1{};
    const bool pair = y + 1 < height && [&] {
      w1 = weights_of(y + 1);
      return w1.by0 == w.by0 && w1.by1 == w.by1 && w1.my0 == w.my0 && w1.my1 == w.my1 &&
             w.interior && w1.interior;
    }();
    const int rows = pair ? 2 : 1;
    for (int j = 0; j < taps + rows - 1; ++j) {
      frame_rows_[j] = frame[std::clamp(y + j - radius, 0, height - 1)];
    }
    // The frame rows kFramePrefetchRows below the newest tap are requested
    // now: the column filter otherwise waits on the newest row's loads
    // (the frame is no longer in L2 since the background pass).
    for (int k = 0; k < rows; ++k) {
      if (const int ahead = y + k + radius + kFramePrefetchRows; ahead < height) {
        PrefetchBytes(frame[ahead], width * sizeof(std::uint16_t));
      }
    }
    const SnrRowInputs inputs = inputs_of(w);
    if (pair) {
      ColumnFilterU16Pair(frame_rows_.data(), width, kernel_.data() + radius, radius,
                          padded_row + radius, padded_row2 + radius);
      pad(padded_row);
      pad(padded_row2);
      float* slot0 = take_slot();
      float* slot1 = take_slot();
      float highest[2];
      SnrRowPair(padded_row, padded_row2, kernel_.data() + radius, radius, inputs, w1.fy,
                 w1.mfy, width, slot0, slot1, highest);
      finish_row(y, highest[0], slot0);
      finish_row(y + 1, highest[1], slot1);
    } else {
      ColumnFilterU16(frame_rows_.data(), width, kernel_.data() + radius, radius,
                      padded_row + radius);
      pad(padded_row);
      float* slot = take_slot();
      finish_row(y, FilteredSnrRow(padded_row, kernel_.data() + radius, radius, inputs, width, slot),
                 slot);
    }
    y += rows;
  }

  lap(&stage_times_.filter_rows_ms);
  // The calibration (CalibrateCellRow) median-filtered over the mesh.
  if (options_.calibrate_snr) {
    MedianFilterGrid(&calibration_, mesh_.cells_x(), mesh_.cells_y(),
                     options_.background.median_filter_cells, &median_scratch_);
  }
  for (int y = 0; y < height; ++y) {
    if (row_max_snr_[y] > thr) {
      InterpolateRow(mesh_, calibration_, y, width, calibration_row_.data());
      row_hit_[y] = ThresholdSnr(snr_rows_[y], calibration_row_.data(), width, thr, mask_[y]);
      mask_dirty_[y] = row_hit_[y];
    } else if (mask_dirty_[y]) {
      std::memset(mask_[y], 0, width);
      mask_dirty_[y] = 0;
    }
  }
  lap(&stage_times_.calibration_ms);
}

void CentroidDetector::MarkSampleRows(int height) {
  sample_row_.assign(height, 0);
  if (!options_.calibrate_snr) return;
  const int step = options_.background.sample_step_px;
  const std::vector<int>& ey = mesh_.edge_y_px();
  for (int j = 0; j + 1 < static_cast<int>(ey.size()); ++j) {
    for (int y = ey[j] + step / 2; y < ey[j + 1]; y += step) sample_row_[y] = 1;
  }
}

void CentroidDetector::CalibrateCellRow(int j) {
  if (!options_.calibrate_snr) return;
  const int nx = mesh_.cells_x();
  const int step = options_.background.sample_step_px;
  const std::vector<int>& ex = mesh_.edge_x_px();
  const std::vector<int>& ey = mesh_.edge_y_px();
  const double clip = options_.background.clip_sigma;
  const double ratio = TruncatedGaussianStdRatio(clip);
  std::vector<const float*>& cell_rows = calibration_rows_;
  for (int i = 0; i < nx; ++i) {
    // The cell's sampled SNR rows, read where they lie, in clipped passes.
    cell_rows.clear();
    for (int y = ey[j] + step / 2; y < ey[j + 1]; y += step) cell_rows.push_back(snr_rows_[y] + ex[i]);
    const int n_rows = static_cast<int>(cell_rows.size());
    // Start at the model's unit spread, then clip (sources fall out).
    double scale = 1.0, mean = 0.0;
    for (int pass = 0; pass <= options_.background.clip_iterations; ++pass) {
      ClipSums sums;
      const float centre = static_cast<float>(mean);
      AccumulateClipped(cell_rows.data(), n_rows, ex[i + 1] - ex[i], centre,
                        static_cast<float>(clip * scale), &sums);
      if (sums.count < 2.0) break;
      const double offset = sums.sum / sums.count;
      mean = centre + offset;
      scale = std::sqrt(std::max(0.0, sums.sum2 / sums.count - offset * offset)) / ratio;
    }
    calibration_[static_cast<size_t>(j) * nx + i] = static_cast<float>(std::max(1.0, scale));
  }
}

void CentroidDetector::FindPeaks() {
  peaks_.clear();
  const int height = mask_.rows;
  const int width = mask_.cols;
  const float threshold = static_cast<float>(options_.threshold_snr);
  // The rows that hold a hit and the columns that hold a hit in any of
  // them, stacked with one empty row (column) between bands of consecutive
  // rows (columns), labelled in one call: no component joins two bands
  // across an empty line, and 8-neighbours stay neighbours. A frame has a
  // few dozen short bands of rows and a few hundred hit columns: the
  // labelling sees ~1/8 of the hit rows' pixels (each call of its own per
  // band would cost more than its pixels).
  compact_rows_.clear();
  column_hit_.assign(width, 0);
  for (int y = 0; y < height; ++y) {
    if (!row_hit_[y]) continue;
    if (!compact_rows_.empty() && compact_rows_.back() != y - 1) compact_rows_.push_back(-1);
    compact_rows_.push_back(y);
    OrRow(mask_[y], width, column_hit_.data());
  }
  if (compact_rows_.empty()) return;
  compact_cols_.clear();
  for (int x = 0; x < width; ++x) {
    if (!column_hit_[x]) continue;
    if (!compact_cols_.empty() && compact_cols_.back() != x - 1) compact_cols_.push_back(-1);
    compact_cols_.push_back(x);
  }
  if (compact_cols_.empty()) return;  // the hit rows' hits were all excluded
  const int rows = static_cast<int>(compact_rows_.size());
  const int cols = static_cast<int>(compact_cols_.size());
  // The mask and the labels are the top left of buffers the frame's size
  // (a separator stands for at least one empty line between bands, so the
  // stack is never larger), allocated once per frame size.
  if (compact_mask_buffer_.rows < height || compact_mask_buffer_.cols < width) {
    compact_mask_buffer_.create(height, width);
    labels_buffer_.create(height, width);
  }
  cv::Mat1b compact = compact_mask_buffer_(cv::Rect(0, 0, cols, rows));
  labels_ = labels_buffer_(cv::Rect(0, 0, cols, rows));
  for (int r = 0; r < rows; ++r) {
    unsigned char* out = compact[r];
    if (compact_rows_[r] < 0) {
      std::memset(out, 0, cols);
      continue;
    }
    const unsigned char* m = mask_[compact_rows_[r]];
    for (int c = 0; c < cols; ++c) out[c] = compact_cols_[c] < 0 ? 0 : m[compact_cols_[c]];
  }
  // Labels only: OpenCV's statistics pass costs 8x the labelling itself
  // (0.76 against 0.095 ms on 84 x 1280 rows); the boxes come from one scan
  // of the few set pixels.
  const int n = cv::connectedComponents(compact, labels_, 8, CV_32S);
  boxes_.assign(static_cast<size_t>(n), cv::Rect());
  for (int r = 0; r < rows; ++r) {
    const unsigned char* m = compact[r];
    const int* lab = labels_.ptr<int>(r);
    for (int x = 0; x < cols; ++x) {
      if (!m[x]) continue;
      cv::Rect& b = boxes_[static_cast<size_t>(lab[x])];
      if (b.width == 0) {
        b = cv::Rect(x, r, 1, 1);
      } else {
        const int x0 = std::min(b.x, x), x1 = std::max(b.x + b.width, x + 1);
        b.x = x0;
        b.width = x1 - x0;
        b.height = r + 1 - b.y;  // rows are scanned in order
      }
    }
  }
  {
    // Local maxima of each component (plateaus: the first pixel in raster
    // order wins, so the result is deterministic). A component's box holds
    // no separator (a separator line is empty throughout), so its compact
    // columns are consecutive frame columns, offset by x_offset.
    std::vector<Peak> local;
    for (int label = 1; label < n; ++label) {
      const int bx = boxes_[static_cast<size_t>(label)].x;
      const int by = boxes_[static_cast<size_t>(label)].y;
      const int bw = boxes_[static_cast<size_t>(label)].width;
      const int bh = boxes_[static_cast<size_t>(label)].height;
      if (bw > options_.max_component_extent_px || bh > options_.max_component_extent_px) continue;
      const int x_offset = compact_cols_[bx] - bx;
      local.clear();
      for (int ry = by; ry < by + bh; ++ry) {
        const int* lab = labels_.ptr<int>(ry);
        const float* s = snr_rows_[compact_rows_[ry]] + x_offset;  // a component's rows are hit rows
        for (int rx = bx; rx < bx + bw; ++rx) {
          if (lab[rx] != label) continue;
          const float value = s[rx];
          bool is_max = true;
          for (int dy = -1; dy <= 1 && is_max; ++dy) {
            const int qy = ry + dy;
            // A separator row, or none: no pixel of this component.
            if (qy < 0 || qy >= rows || compact_rows_[qy] < 0) continue;
            const int* qlab = labels_.ptr<int>(qy);
            const float* qs = snr_rows_[compact_rows_[qy]] + x_offset;
            for (int dx = -1; dx <= 1; ++dx) {
              const int qx = rx + dx;
              if ((dx == 0 && dy == 0) || qx < 0 || qx >= cols || qlab[qx] != label) continue;
              const bool earlier = dy < 0 || (dy == 0 && dx < 0);
              if (qs[qx] > value || (earlier && qs[qx] == value)) {
                is_max = false;
                break;
              }
            }
          }
          if (is_max) {
            Peak p;
            p.x = rx + x_offset;
            p.y = compact_rows_[ry];
            p.snr = value;
            p.component = label;
            local.push_back(p);
          }
        }
      }
      std::sort(local.begin(), local.end(),
                [](const Peak& a, const Peak& b) { return a.snr > b.snr; });
      // Deblend: a fainter maximum is a separate source only if the filtered
      // SNR dips far enough on the straight line to every brighter source.
      std::vector<Peak> kept;
      for (const Peak& p : local) {
        bool separate = true;
        for (const Peak& q : kept) {
          const int steps = std::max(std::abs(p.x - q.x), std::abs(p.y - q.y));
          float lowest = std::min(p.snr, q.snr);
          for (int k = 1; k < steps; ++k) {
            const int sx = static_cast<int>(std::lround(q.x + (p.x - q.x) * double(k) / steps));
            const int sy = static_cast<int>(std::lround(q.y + (p.y - q.y) * double(k) / steps));
            const float v = mask_(sy, sx) ? snr_rows_[sy][sx] : threshold;
            lowest = std::min(lowest, v);
          }
          const float dip = std::min(p.snr, q.snr) - lowest;
          const float needed = static_cast<float>(std::max(
              options_.deblend_min_dip_snr, options_.deblend_min_dip_fraction * p.snr));
          if (dip < needed) {
            separate = false;
            break;
          }
        }
        if (separate) kept.push_back(p);
      }
      if (kept.size() > 1) {
        for (Peak& p : kept) p.blended = true;
      }
      peaks_.insert(peaks_.end(), kept.begin(), kept.end());
    }
  }
  std::stable_sort(peaks_.begin(), peaks_.end(),
                   [](const Peak& a, const Peak& b) { return a.snr > b.snr; });
  if (static_cast<int>(peaks_.size()) > options_.max_sources_per_frame) {
    peaks_.resize(options_.max_sources_per_frame);
  }
}

double CentroidDetector::MinNeighbourRatio(double sigma_px, int neighbours) {
  if (sigma_px != neighbour_ratio_sigma_px_) {
    neighbour_ratio_.fill(-1.0);
    neighbour_ratio_sigma_px_ = sigma_px;
  }
  double& ratio = neighbour_ratio_[static_cast<size_t>(neighbours)];
  if (ratio < 0.0) {
    // Smallest (sum of the neighbours present) / (peak pixel) over subpixel
    // positions within the peak pixel, on a 21 x 21 grid (the ratio is
    // smooth; the grid's error is far below the test's noise margin). On
    // a side without a neighbour (the frame's edge) the centre may also lie
    // up to half a pixel beyond the frame.
    auto has = [&](int bit) { return (neighbours & bit) != 0 ? 1.0 : 0.0; };
    const double u_lo = has(kLeft) ? -0.5 : -1.0, u_hi = has(kRight) ? 0.5 : 1.0;
    const double v_lo = has(kUp) ? -0.5 : -1.0, v_hi = has(kDown) ? 0.5 : 1.0;
    constexpr int kSteps = 20;
    double lowest = std::numeric_limits<double>::infinity();
    for (int i = 0; i <= kSteps; ++i) {
      for (int j = 0; j <= kSteps; ++j) {
        const double du = u_lo + (u_hi - u_lo) * i / kSteps;
        const double dv = v_lo + (v_hi - v_lo) * j / kSteps;
        const double x0 = IntegratedGaussian1D(0, du, sigma_px).value;
        const double y0 = IntegratedGaussian1D(0, dv, sigma_px).value;
        const double xs = has(kLeft) * IntegratedGaussian1D(-1, du, sigma_px).value +
                          has(kRight) * IntegratedGaussian1D(1, du, sigma_px).value;
        const double ys = has(kUp) * IntegratedGaussian1D(-1, dv, sigma_px).value +
                          has(kDown) * IntegratedGaussian1D(1, dv, sigma_px).value;
        lowest = std::min(lowest, (y0 * xs + x0 * ys) / (x0 * y0));
      }
    }
    ratio = lowest;
  }
  return ratio;
}

double CentroidDetector::AnnulusLevelAt(double u_px, double v_px) const {
  const double c0 = 0.5 * (bin_px_ - 1);
  const double fx = std::clamp((u_px - c0) / bin_px_, 0.0, double(annulus_.cols - 1));
  const double fy = std::clamp((v_px - c0) / bin_px_, 0.0, double(annulus_.rows - 1));
  const int x0 = std::min(static_cast<int>(fx), annulus_.cols - 1);
  const int y0 = std::min(static_cast<int>(fy), annulus_.rows - 1);
  const int x1 = std::min(x0 + 1, annulus_.cols - 1);
  const int y1 = std::min(y0 + 1, annulus_.rows - 1);
  const double ax = fx - x0, ay = fy - y0;
  const double top = (1 - ax) * annulus_(y0, x0) + ax * annulus_(y0, x1);
  const double bottom = (1 - ax) * annulus_(y1, x0) + ax * annulus_(y1, x1);
  return (1 - ay) * top + ay * bottom;
}

Eigen::Vector2d CentroidDetector::AnnulusGradientAt(int x, int y) const {
  // Plane a + g . (p - centre) fitted to the ring of bins with Chebyshev
  // distance (inner, outer] from the centre bin, centre in bin units: the
  // intercept is free, so a ring cut by the frame edge still gives the slope.
  const cv::Mat1f& bins = curvature_->clipped;
  const int cx = std::min(x / bin_px_, bins.cols - 1);
  const int cy = std::min(y / bin_px_, bins.rows - 1);
  Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  const int outer = annulus_outer_bins_, inner = annulus_inner_bins_;
  for (int dy = -outer; dy <= outer; ++dy) {
    const int by = cy + dy;
    if (by < 0 || by >= bins.rows) continue;
    const float* row = bins[by];
    for (int dx = -outer; dx <= outer; ++dx) {
      if (std::max(std::abs(dx), std::abs(dy)) <= inner) continue;
      const int bx = cx + dx;
      if (bx < 0 || bx >= bins.cols) continue;
      const Eigen::Vector3d a(1.0, dx, dy);
      normal += a * a.transpose();
      rhs += a * row[bx];
    }
  }
  // Both slopes need a spread of bins on both axes (a ring cut to a strip
  // at a frame corner does not give them).
  if (normal(1, 1) < 4.0 || normal(2, 2) < 4.0) return Eigen::Vector2d::Zero();
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(normal);
  if (ldlt.info() != Eigen::Success) return Eigen::Vector2d::Zero();
  const Eigen::Vector3d plane = ldlt.solve(rhs);
  return plane.tail<2>() / double(bin_px_);
}

bool CentroidDetector::Measure(const cv::Mat1w& frame, const FrameInfo& info, const Peak& peak,
                               Detection* detection) {
  const double sigma = info.psf_sigma_px;
  const double gain = info.gain_e_per_dn > 0.0 ? info.gain_e_per_dn : 1.0;
  const int half = std::max(options_.min_fit_half_width_px,
                            static_cast<int>(std::ceil(options_.fit_half_width_sigma * sigma)));
  const int x0 = std::max(0, peak.x - half);
  const int y0 = std::max(0, peak.y - half);
  const int x1 = std::min(frame.cols - 1, peak.x + half);
  const int y1 = std::min(frame.rows - 1, peak.y + half);
  std::uint32_t flags = 0;
  if (x1 - x0 != 2 * half || y1 - y0 != 2 * half) flags |= kFlagNearEdge;
  if (peak.blended) flags |= kFlagBlended;
  std::vector<const Peak*>& neighbours = neighbours_;
  neighbours.clear();
  for (const Peak& other : peaks_) {
    if (&other == &peak) continue;
    // A neighbour whose light reaches the window: its own window overlaps.
    if (std::abs(other.x - peak.x) <= 2 * half && std::abs(other.y - peak.y) <= 2 * half) {
      neighbours.push_back(&other);
      if (other.x >= x0 && other.x <= x1 && other.y >= y0 && other.y <= y1) flags |= kFlagBlended;
    }
  }

  // Local background: the annulus mean the matched filter used (bilinear
  // between bin centres), known to noise / sqrt(annulus pixels).
  const double level_dn = AnnulusLevelAt(peak.x, peak.y);
  const Eigen::Vector2d gradient_dn =
      options_.local_gradient ? AnnulusGradientAt(peak.x, peak.y) : Eigen::Vector2d::Zero();
  const double noise_e = mesh_.NoiseAt(peak.x, peak.y) * gain;
  PsfWindow& w = window_;
  w.x0_px = x0;
  w.y0_px = y0;
  w.width_px = x1 - x0 + 1;
  w.height_px = y1 - y0 + 1;
  w.value_e.resize(static_cast<size_t>(w.width_px) * w.height_px);
  w.valid.resize(w.value_e.size());
  w.background_variance_e2 = noise_e * noise_e;
  w.source_variance_per_e = 1.0;
  w.background_prior_sigma_e =
      options_.background_prior ? noise_e / std::sqrt(annulus_px_) : 0.0;
  for (int r = 0; r < w.height_px; ++r) {
    const std::uint16_t* row = frame[y0 + r];
    const double row_level_dn = level_dn + gradient_dn.y() * (y0 + r - peak.y);
    for (int c = 0; c < w.width_px; ++c) {
      const std::uint16_t dn = row[x0 + c];
      const size_t k = static_cast<size_t>(r) * w.width_px + c;
      const double background_dn = row_level_dn + gradient_dn.x() * (x0 + c - peak.x);
      w.value_e[k] = static_cast<float>((dn - background_dn) * gain);
      w.valid[k] = dn < info.saturation_dn ? 1 : 0;
      if (!w.valid[k]) flags |= kFlagSaturated;
      // Deblending: a pixel nearer to a neighbouring source is its, not ours.
      const int dx = x0 + c - peak.x, dy = y0 + r - peak.y;
      for (const Peak* other : neighbours) {
        const int ox = x0 + c - other->x, oy = y0 + r - other->y;
        if (ox * ox + oy * oy < dx * dx + dy * dy) {
          w.valid[k] = 0;
          break;
        }
      }
    }
  }

  // Sharp artefact test: hot pixels and cosmic rays put their light in one
  // pixel, a PSF at any subpixel position puts at least a known fraction of
  // its peak pixel into the four neighbours (into those inside the frame,
  // for a peak on its edge: a hot pixel there was otherwise reported in
  // every frame).
  double candidate_snr = peak.snr;  // for a fallback centroid
  if (options_.sharp_reject_sigma > 0.0 && !(flags & kFlagSaturated)) {
    auto at = [&](int x, int y) { return (frame(y, x) - level_dn) * gain; };
    const double centre = at(peak.x, peak.y);
    int present = 0, count = 0;
    double neighbours = 0.0;
    for (const auto& [dx, dy, bit] : {std::array<int, 3>{-1, 0, kLeft}, std::array<int, 3>{1, 0, kRight},
                                      std::array<int, 3>{0, -1, kUp}, std::array<int, 3>{0, 1, kDown}}) {
      const int x = peak.x + dx, y = peak.y + dy;
      if (x < 0 || y < 0 || x >= frame.cols || y >= frame.rows) continue;
      neighbours += at(x, y);
      present |= bit;
      ++count;
    }
    const double r = MinNeighbourRatio(sigma, present);
    const double var = count * noise_e * noise_e + std::max(0.0, neighbours) +
                       r * r * (noise_e * noise_e + std::max(0.0, centre));
    if (neighbours < r * centre - options_.sharp_reject_sigma * std::sqrt(var)) {
      // A hot pixel. A source beside it (a target crossing it merges with
      // it into one peak and was lost for seconds) is still measured on the
      // rest of the window: the pixel is left out, and the rest is fitted
      // when its summed flux is significant (the frame's isolated hot
      // pixels cost ~50 additions each).
      w.valid[static_cast<size_t>(peak.y - y0) * w.width_px + (peak.x - x0)] = 0;
      double sum = 0.0;
      int valid = 0;
      for (size_t k = 0; k < w.value_e.size(); ++k) {
        if (!w.valid[k]) continue;
        sum += w.value_e[k];
        ++valid;
      }
      const double rest_snr = valid > 0 ? sum / (noise_e * std::sqrt(double(valid))) : 0.0;
      if (!(rest_snr > kHotPixelRestSnr)) return false;
      candidate_snr = rest_snr;
    }
  }

  const double effective_sigma = std::sqrt(sigma * sigma + kPixelVariancePx2);
  double u0 = peak.x, v0 = peak.y;
  WindowedCentroid(w, effective_sigma, &u0, &v0);
  const PsfFitResult fit = FitPsf(w, u0, v0, sigma, options_.fit);

  detection->camera_id = info.camera_id;
  detection->frame_index = info.frame_index;
  detection->t_s = info.t_s;

  // A blended source is not tested for extent: its footprint holds others.
  // A saturated one is measured on its footprint: with its core left out
  // the PSF fit of a bright (often resolved) source is ill-posed.
  const bool bad_chi2 =
      fit.dof > 0 && fit.chi2 / fit.dof > options_.extended_chi2_per_dof;
  // A failed fit whose chi2 still fits a point (the faintest candidates: a
  // flux that went negative, a centre that left the window, no
  // convergence) shows no extent. Its footprint, relative to the mesh's
  // smooth level, would measure the clutter around it as a bright extended
  // source: it gets the windowed centroid instead, with a conservative
  // variance, flagged kFlagFitFailed, the matched filter's SNR and the
  // linear flux there (not the failed fit's: its flux and sigma are those
  // of wherever it ended). The same fallback serves a failed fit whose
  // footprint (below) turns out compact.
  auto use_windowed_centroid = [&] {
    const double snr = std::max(candidate_snr, 1.0);
    detection->pixel = Eigen::Vector2d(u0, v0);
    detection->pixel_covariance = FallbackVariancePx2(sigma, snr) * Eigen::Matrix2d::Identity();
    detection->snr = snr;
  };
  if (!fit.usable && fit.dof > 0 && !bad_chi2 && !(flags & kFlagSaturated)) {
    use_windowed_centroid();
    detection->flux_e = LinearFluxAt(w, u0, v0, sigma);
    detection->flags = flags | kFlagFitFailed;
    return detection->flux_e > 0.0 && detection->snr >= options_.min_snr;
  }
  const bool maybe_extended = !fit.usable || (flags & kFlagSaturated) ||
                              (!(flags & kFlagBlended) && bad_chi2);
  if (maybe_extended) {
    // Intensity centroid and rms width of the component's footprint.
    const int margin = static_cast<int>(std::ceil(kExtendedMarginSigma * sigma));
    const cv::Rect box = FootprintBox(mask_, peak.x, peak.y, margin);
    const int bx0 = box.x, by0 = box.y, bx1 = box.x + box.width - 1, by1 = box.y + box.height - 1;
    double s = 0.0, su = 0.0, sv = 0.0;
    for (int y = by0; y <= by1; ++y) {
      for (int x = bx0; x <= bx1; ++x) {
        const double d = (frame(y, x) - mesh_.LevelAt(x, y)) * gain;
        s += d;
        su += d * x;
        sv += d * y;
      }
    }
    if (s > 0.0) {
      const double u = su / s, v = sv / s;
      double suu = 0.0, svv = 0.0, suv = 0.0, var_flux = 0.0;
      double m2 = 0.0;
      for (int y = by0; y <= by1; ++y) {
        for (int x = bx0; x <= bx1; ++x) {
          const double d = (frame(y, x) - mesh_.LevelAt(x, y)) * gain;
          const double var = noise_e * noise_e + std::max(0.0, d);
          const double du = x - u, dv = y - v;
          suu += du * du * var;
          svv += dv * dv * var;
          suv += du * dv * var;
          var_flux += var;
          m2 += d * (du * du + dv * dv);
        }
      }
      const double width_px = std::sqrt(std::max(0.0, m2 / s / 2.0 - kPixelVariancePx2));
      const bool wide = width_px > options_.extended_width_ratio * sigma ||
                        (bad_chi2 && !(flags & kFlagBlended));
      if (wide || !fit.usable || (flags & kFlagSaturated)) {
        if (wide) flags |= kFlagExtended;
        if (!fit.usable && !wide && !(flags & kFlagSaturated)) flags |= kFlagFitFailed;
        detection->pixel = Eigen::Vector2d(u, v);
        // The intensity centroid of a resolved or clipped footprint has a
        // systematic error the pixel noise does not show: a floor.
        const double floor2 = options_.footprint_sigma_floor_px * options_.footprint_sigma_floor_px;
        detection->pixel_covariance << suu / (s * s) + floor2, suv / (s * s), suv / (s * s),
            svv / (s * s) + floor2;
        detection->flux_e = s;
        detection->snr = s / std::sqrt(var_flux);
        detection->flags = flags;
        if (!wide && !(flags & kFlagSaturated)) use_windowed_centroid();
        // The plume model's centroid replaces the footprint's (its
        // saturated core and clipped wings modelled, detect/plume_fit.h).
        if (options_.plume_fit && ((flags & kFlagSaturated) || wide)) {
          MeasurePlume(frame, mesh_, box, gain, info.saturation_dn, noise_e, sigma, options_.plume,
                       detection);
        }
        return detection->snr >= options_.min_snr;
      }
    } else if (!fit.usable) {
      return false;
    }
  }
  detection->pixel = Eigen::Vector2d(fit.u_px, fit.v_px);
  detection->pixel_covariance = fit.covariance_px2;
  detection->flux_e = fit.flux_e;
  detection->snr = fit.flux_e / fit.flux_sigma_e;
  // A source the point model does not fit (chi2 per degree of freedom
  // beyond shape_chi2_sigma of its spread, e.g. the fading plume after
  // burn-out, still compact enough for a PSF fit) has a position error
  // set by its unknown shape, not by the pixel noise: the covariance is
  // scaled by the reduced chi2 and grown by the window's second moments in
  // excess of the PSF's.
  if (options_.shape_chi2_sigma > 0.0 && fit.dof > 0) {
    const double reduced = fit.chi2 / fit.dof;
    if (reduced > 1.0 + options_.shape_chi2_sigma * std::sqrt(2.0 / fit.dof)) {
      flags |= kFlagShapeMismatch;
      detection->pixel_covariance =
          reduced * fit.covariance_px2 + ExcessMoments(w, fit.u_px, fit.v_px, sigma, fit.background_e);
    }
  }
  detection->flags = flags;
  return detection->snr >= options_.min_snr;
}

Eigen::Matrix2d CentroidDetector::ExcessMoments(const PsfWindow& w, double u, double v,
                                                double sigma_px, double background_e) {
  // Second moments about (u, v) of the data and of the PSF over the same
  // pixels; their difference, clipped to positive semi-definite.
  double sd = 0.0, sm = 0.0;
  Eigen::Matrix2d md = Eigen::Matrix2d::Zero(), mm = Eigen::Matrix2d::Zero();
  for (int r = 0; r < w.height_px; ++r) {
    const double ey = IntegratedGaussian1D(w.y0_px + r, v, sigma_px).value;
    const double dy = w.y0_px + r - v;
    for (int c = 0; c < w.width_px; ++c) {
      const size_t k = static_cast<size_t>(r) * w.width_px + c;
      if (!w.valid[k]) continue;
      const double dx = w.x0_px + c - u;
      const double m = ey * IntegratedGaussian1D(w.x0_px + c, u, sigma_px).value;
      const double d = w.value_e[k] - background_e;
      const Eigen::Vector2d e(dx, dy);
      md += d * e * e.transpose();
      mm += m * e * e.transpose();
      sd += d;
      sm += m;
    }
  }
  if (!(sd > 0.0 && sm > 0.0)) return Eigen::Matrix2d::Zero();
  const Eigen::Matrix2d excess = md / sd - mm / sm;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(excess);
  const Eigen::Vector2d lambda = eig.eigenvalues().cwiseMax(0.0);
  return eig.eigenvectors() * lambda.asDiagonal() * eig.eigenvectors().transpose();
}

std::vector<Detection> CentroidDetector::Detect(const cv::Mat1w& frame, const FrameInfo& info) {
  if (frame.empty()) {
    throw InputError("camera " + info.camera_id + " frame " + std::to_string(info.frame_index) +
                     ": empty image");
  }
  if (!(std::isfinite(info.psf_sigma_px) && info.psf_sigma_px > 0.0)) {
    throw InputError("camera " + info.camera_id + ": psf_sigma_px = " +
                     FormatNumber(info.psf_sigma_px) + " must be positive");
  }
  const bool exclude = info.exclusion_mask != nullptr && !info.exclusion_mask->empty();
  if (exclude && info.exclusion_mask->size() != frame.size()) {
    throw InputError("camera " + info.camera_id + ": the exclusion mask is " +
                     std::to_string(info.exclusion_mask->cols) + "x" + std::to_string(info.exclusion_mask->rows) +
                     ", the frame " + std::to_string(frame.cols) + "x" + std::to_string(frame.rows));
  }
  StageClock lap;
  // The bins serve both the noise mesh and the matched filter's local
  // background (one pass over the frame).
  EstimateBackgroundAndBins(frame, options_.background, &bin_means_, &bin_scratch_, &mesh_);
  lap(&stage_times_.background_ms);
  MatchedFilterAndThreshold(frame, info.psf_sigma_px);
  // The excluded pixels leave the threshold mask before the components are
  // labelled: no peak there, and no component that a source next to the
  // band would share with the band's ridge.
  if (exclude) mask_.setTo(0, *info.exclusion_mask);
  lap(&stage_times_.filter_ms);
  FindPeaks();
  lap(&stage_times_.peaks_ms);
  last_source_count_ = static_cast<int>(peaks_.size());
  std::vector<Detection> detections;
  detections.reserve(peaks_.size());
  std::vector<int> extended_components;
  for (const Peak& peak : peaks_) {
    if (std::find(extended_components.begin(), extended_components.end(), peak.component) !=
        extended_components.end()) {
      continue;  // already measured as one resolved source
    }
    Detection d;
    if (!Measure(frame, info, peak, &d)) continue;
    if (exclude) {
      // A source centred inside the band whose outer pixels made a peak at
      // its edge: what counts is where it was measured.
      const int u = static_cast<int>(std::lround(d.pixel.x())), v = static_cast<int>(std::lround(d.pixel.y()));
      if (u >= 0 && v >= 0 && u < frame.cols && v < frame.rows && (*info.exclusion_mask)(v, u)) continue;
    }
    if (d.flags & kFlagExtended) extended_components.push_back(peak.component);
    detections.push_back(std::move(d));
  }
  std::stable_sort(detections.begin(), detections.end(),
                   [](const Detection& a, const Detection& b) { return a.flux_e > b.flux_e; });
  lap(&stage_times_.measure_ms);
  return detections;
}

namespace internal {
void SnrRowPairForTesting(bool portable, const float* row0, const float* row1, const float* half,
                          int radius, const float* b0, const float* b1, const float fb[2],
                          const float* q0, const float* q1, const float fq[2],
                          const float* inverse_inflation, float scale, int width, float* snr0,
                          float* snr1, float highest[2]) {
  const SnrRowInputs in{b0, b1, fb[0], q0, q1, fq[0], inverse_inflation, scale};
  if (portable) {
    FilteredSnrRowPair(row0 - radius, row1 - radius, half, radius, in, fb[1], fq[1], width, snr0,
                       snr1, highest);
  } else {
    SnrRowPair(row0 - radius, row1 - radius, half, radius, in, fb[1], fq[1], width, snr0, snr1,
               highest);
  }
}

void BoxRowSumsForTesting(bool portable, const float* in, int width, int x_lo, int x_hi, int inner,
                          int outer, float* ring_sum, float* box_sum) {
  if (portable) {
    BoxRowSums(in, x_lo, x_hi, inner, outer, ring_sum, box_sum);
  } else {
    BoxRowSumsOf(in, width, x_lo, x_hi, inner, outer, ring_sum, box_sum);
  }
}

void UpsampleBins2ForTesting(bool portable, const float* values, int count, int width, float* row) {
  if (portable) {
    UpsampleBins2Portable(values, count, width, row, 0, 0);
  } else {
    UpsampleBins2(values, count, width, row);
  }
}
}  // namespace internal

std::vector<Detection> DetectCentroids(const cv::Mat1w& frame, const FrameInfo& info,
                                       const DetectOptions& options) {
  CentroidDetector detector(options);
  return detector.Detect(frame, info);
}

}  // namespace irtrack::detect
