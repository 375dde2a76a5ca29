// SPDX-License-Identifier: MIT
#include "detect/centroid_detector.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/config_reader.h"
#include "core/error.h"
#include "detect/psf_model.h"

namespace irtrack::detect {

namespace {

// Variance of a uniform distribution over one pixel [px^2]: the pixel
// integration adds it to the PSF's sigma^2 for second moments.
constexpr double kPixelVariancePx2 = 1.0 / 12.0;
// A fallback (failed fit) centroid is a windowed centroid; its variance is
// taken as twice the background-limited bound for the effective PSF width,
// 4 pi (sigma^2 + 1/12) / snr^2, so a flagged detection is never overweighted.
constexpr double kFallbackVarianceFactor = 2.0 * 4.0 * 3.141592653589793;
// The footprint of an extended source is its component box grown by this
// many PSF sigmas, so the wings enter the intensity centroid.
constexpr double kExtendedMarginSigma = 3.0;

void CheckRange(const char* name, double value, double min, double max) {
  if (!(std::isfinite(value) && value >= min && value <= max)) {
    throw ConfigError(std::string("detect options: ") + name + " = " + FormatNumber(value) +
                      " is outside [" + FormatNumber(min) + ", " + FormatNumber(max) + "]");
  }
}

// Hot loops, compiled for AVX2 and for the baseline and picked at run time.
// The symmetric filter taps are half = (k[r], k[r+1], ..., k[2r]) (centre
// first); a radius known at compile time lets the compiler keep all taps in
// registers and vectorize over x.
template <int R>
__attribute__((always_inline)) inline void RowFilterFixed(const std::uint16_t* in, int width,
                                                          const float* half, float* out) {
  auto at = [&](int x) { return static_cast<float>(in[std::clamp(x, 0, width - 1)]); };
  const int lo = std::min(R, width);
  const int hi = std::max(lo, width - R);
  for (int x = 0; x < lo; ++x) {
    float acc = half[0] * at(x);
    for (int j = 1; j <= R; ++j) acc += half[j] * (at(x - j) + at(x + j));
    out[x] = acc;
  }
  for (int x = lo; x < hi; ++x) {
    float acc = half[0] * static_cast<float>(in[x]);
    for (int j = 1; j <= R; ++j) {
      acc += half[j] * (static_cast<float>(in[x - j]) + static_cast<float>(in[x + j]));
    }
    out[x] = acc;
  }
  for (int x = hi; x < width; ++x) {
    float acc = half[0] * at(x);
    for (int j = 1; j <= R; ++j) acc += half[j] * (at(x - j) + at(x + j));
    out[x] = acc;
  }
}

template <int R>
__attribute__((always_inline)) inline void ColumnFilterFixed(const float* const* rows, int width,
                                                             const float* half, float* out) {
  for (int x = 0; x < width; ++x) {
    float acc = half[0] * rows[R][x];
    for (int j = 1; j <= R; ++j) acc += half[j] * (rows[R - j][x] + rows[R + j][x]);
    out[x] = acc;
  }
}

// Any radius (beyond the unrolled ones).
__attribute__((always_inline)) inline void RowFilterAny(const std::uint16_t* in, int width,
                                                        const float* half, int radius,
                                                        float* out) {
  for (int x = 0; x < width; ++x) {
    float acc = half[0] * static_cast<float>(in[x]);
    for (int j = 1; j <= radius; ++j) {
      acc += half[j] * (static_cast<float>(in[std::max(0, x - j)]) +
                        static_cast<float>(in[std::min(width - 1, x + j)]));
    }
    out[x] = acc;
  }
}

__attribute__((always_inline)) inline void ColumnFilterAny(const float* const* rows, int width,
                                                           const float* half, int radius,
                                                           float* out) {
  for (int x = 0; x < width; ++x) {
    float acc = half[0] * rows[radius][x];
    for (int j = 1; j <= radius; ++j) acc += half[j] * (rows[radius - j][x] + rows[radius + j][x]);
    out[x] = acc;
  }
}

__attribute__((target_clones("avx2", "default"))) void RowFilter(const std::uint16_t* in,
                                                                   int width, const float* half,
                                                                   int radius, float* out) {
  switch (radius) {
    case 1: return RowFilterFixed<1>(in, width, half, out);
    case 2: return RowFilterFixed<2>(in, width, half, out);
    case 3: return RowFilterFixed<3>(in, width, half, out);
    case 4: return RowFilterFixed<4>(in, width, half, out);
    case 5: return RowFilterFixed<5>(in, width, half, out);
    case 6: return RowFilterFixed<6>(in, width, half, out);
    default: return RowFilterAny(in, width, half, radius, out);
  }
}

__attribute__((target_clones("avx2", "default"))) void ColumnFilter(const float* const* rows,
                                                                      int width, const float* half,
                                                                      int radius, float* out) {
  switch (radius) {
    case 1: return ColumnFilterFixed<1>(rows, width, half, out);
    case 2: return ColumnFilterFixed<2>(rows, width, half, out);
    case 3: return ColumnFilterFixed<3>(rows, width, half, out);
    case 4: return ColumnFilterFixed<4>(rows, width, half, out);
    case 5: return ColumnFilterFixed<5>(rows, width, half, out);
    case 6: return ColumnFilterFixed<6>(rows, width, half, out);
    default: return ColumnFilterAny(rows, width, half, radius, out);
  }
}

// Mean over the annulus of bins between the (2 inner + 1)^2 and the
// (2 outer + 1)^2 boxes around each bin, from a summed-area table. Near the
// edges both boxes shrink symmetrically about the bin (so a linear gradient
// still cancels); `inflation` gets the factor by which the smaller annulus
// raises the filter's noise, sqrt(k2 + ks / n_bin) / sqrt(k2 + ks / n_full).
void AnnulusMeans(const cv::Mat1f& means, int inner, int outer, double bin_area_px, double k2,
                  double ks, cv::Mat1d* integral, cv::Mat1f* annulus, cv::Mat1f* inflation,
                  double* full_annulus_px) {
  cv::integral(means, *integral, CV_64F);
  const int bw = means.cols;
  const int bh = means.rows;
  annulus->create(bh, bw);
  inflation->create(bh, bw);
  const cv::Mat1d& ii = *integral;
  auto box = [&](int bx, int by, int hx, int hy) {
    const int x0 = bx - hx, x1 = bx + hx + 1, y0 = by - hy, y1 = by + hy + 1;
    return ii(y1, x1) - ii(y0, x1) - ii(y1, x0) + ii(y0, x0);
  };
  const double n_full = double(2 * outer + 1) * (2 * outer + 1) - double(2 * inner + 1) * (2 * inner + 1);
  *full_annulus_px = n_full * bin_area_px;
  const double full_var = k2 + ks / *full_annulus_px;
  for (int by = 0; by < bh; ++by) {
    const bool interior_row = by >= outer && by + outer < bh;
    float* out = (*annulus)[by];
    float* infl = (*inflation)[by];
    if (interior_row) {
      // Fast path, no clipping: four corners of two boxes.
      const double* o0 = ii[by - outer];
      const double* o1 = ii[by + outer + 1];
      const double* i0 = ii[by - inner];
      const double* i1 = ii[by + inner + 1];
      for (int bx = outer; bx + outer < bw; ++bx) {
        const double so = o1[bx + outer + 1] - o0[bx + outer + 1] - o1[bx - outer] + o0[bx - outer];
        const double si = i1[bx + inner + 1] - i0[bx + inner + 1] - i1[bx - inner] + i0[bx - inner];
        out[bx] = static_cast<float>((so - si) / n_full);
        infl[bx] = 1.0f;
      }
    }
    for (int bx = 0; bx < bw; ++bx) {
      if (interior_row && bx >= outer && bx + outer < bw) {
        bx = bw - outer - 1;
        continue;
      }
      const int hx = std::min({outer, bx, bw - 1 - bx});
      const int hy = std::min({outer, by, bh - 1 - by});
      const int ix = std::min(inner, hx), iy = std::min(inner, hy);
      const double n = double(2 * hx + 1) * (2 * hy + 1) - double(2 * ix + 1) * (2 * iy + 1);
      if (n > 0.0) {
        out[bx] = static_cast<float>((box(bx, by, hx, hy) - box(bx, by, ix, iy)) / n);
        infl[bx] = static_cast<float>(std::sqrt((k2 + ks / (n * bin_area_px)) / full_var));
      } else {
        // A one-bin-wide frame edge: the bin itself, and its noise.
        out[bx] = means(by, bx);
        infl[bx] = static_cast<float>(std::sqrt((k2 + ks / bin_area_px) / full_var));
      }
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

__attribute__((target_clones("avx2", "default"))) void InterpolateWithWeights(
    const float* values, const int* index, const float* weight, int width, float* row,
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

__attribute__((target_clones("avx2", "default"))) void LerpRows(const float* a, const float* b,
                                                                  float f, int width,
                                                                  float* out) {
  const float g = 1.0f - f;
  for (int x = 0; x < width; ++x) out[x] = g * a[x] + f * b[x];
}

__attribute__((target_clones("avx2", "default"))) void MultiplyRow(const float* factor,
                                                                     int width, float* row) {
  for (int x = 0; x < width; ++x) row[x] *= factor[x];
}

// The local-background compensation, in model SNR units:
// snr = (filtered - scale * background) * inv_norm / noise.
__attribute__((target_clones("avx2", "default"))) void CompensateToSnr(
    const float* background, const float* noise, int width, float scale, float inv_norm,
    const float* filtered, float* snr) {
  for (int x = 0; x < width; ++x) {
    snr[x] = (filtered[x] - scale * background[x]) * inv_norm / noise[x];
  }
}

// mask = snr > threshold * calibration; returns whether any is set.
__attribute__((target_clones("avx2", "default"))) bool ThresholdSnr(const float* snr,
                                                                      const float* calibration,
                                                                      int width, float threshold,
                                                                      unsigned char* mask) {
  unsigned char any = 0;
  for (int x = 0; x < width; ++x) {
    const unsigned char hit = snr[x] > threshold * calibration[x] ? 255 : 0;
    mask[x] = hit;
    any |= hit;
  }
  return any != 0;
}

// Sums of v and v^2 (and the count) of the values within [lo, hi].
__attribute__((target_clones("avx2", "default"))) void SumWithin(const float* v, int n, float lo,
                                                                   float hi, double* s1,
                                                                   double* s2, double* count) {
  float a = 0.0f, b = 0.0f, c = 0.0f;
#pragma omp simd reduction(+ : a, b, c)
  for (int x = 0; x < n; ++x) {
    const float keep = static_cast<float>((v[x] >= lo) & (v[x] <= hi));
    a += v[x] * keep;
    b += v[x] * v[x] * keep;
    c += keep;
  }
  *s1 += a;
  *s2 += b;
  *count += c;
}

// Median filter of a small grid of node values.
void MedianFilterNodes(std::vector<float>* values, int nx, int ny, int width) {
  if (width <= 1) return;
  const int half = width / 2;
  std::vector<float> out(values->size()), window;
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      window.clear();
      for (int dj = -half; dj <= half; ++dj) {
        for (int di = -half; di <= half; ++di) {
          const int jj = j + dj, ii = i + di;
          if (jj >= 0 && jj < ny && ii >= 0 && ii < nx) window.push_back((*values)[jj * nx + ii]);
        }
      }
      std::nth_element(window.begin(), window.begin() + window.size() / 2, window.end());
      out[j * nx + i] = window[window.size() / 2];
    }
  }
  *values = std::move(out);
}

// Values of a mesh map along one image row, linear between node columns.
void InterpolateRow(const BackgroundMesh& mesh, const std::vector<float>& values, int y,
                    int width, float* row) {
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
  CheckRange("sharp_reject_sigma", sharp_reject_sigma, 0.0, 1e6);
  CheckRange("max_sources_per_frame", max_sources_per_frame, 1, 100000);
}

CentroidDetector::CentroidDetector(const DetectOptions& options) : options_(options) {
  options_.Validate();
}

void CentroidDetector::MatchedFilterAndThreshold(const cv::Mat1w& frame, double sigma_px) {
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
  AnnulusMeans(bin_means_, inner, outer, double(bin) * bin, sum2 * sum2,
               kernel_sum * kernel_sum, &bin_integral_, &annulus_, &inflation_, &annulus_px);
  const double norm = std::sqrt(sum2 * sum2 + kernel_sum * kernel_sum / annulus_px);
  annulus_px_ = annulus_px;
  bin_px_ = bin;

  ring_.resize(static_cast<size_t>(taps) * width);
  column_out_.resize(width);
  noise_row_.resize(width);
  background_row_.resize(width);
  inflation_row_.resize(width);
  calibration_row_.resize(width);
  if (mask_.rows != height || mask_.cols != width) {
    mask_.create(height, width);
    snr_.create(height, width);
  }
  row_hit_.assign(height, 0);

  const float scale = static_cast<float>(kernel_sum);
  const float inv_norm = static_cast<float>(1.0 / norm);
  const double bin_centre0 = 0.5 * (bin - 1);  // centre of bin 0 [px]
  auto slot = [&](int q) { return static_cast<size_t>(q % taps) * width; };
  // Mesh noise rows interpolated along x, once per frame.
  noise_rows_.resize(static_cast<size_t>(mesh_.cells_y()) * width);
  for (int j = 0; j < mesh_.cells_y(); ++j) {
    InterpolateRow(mesh_, mesh_.noise_dn(), static_cast<int>(mesh_.node_y_px()[j]), width,
                   noise_rows_.data() + static_cast<size_t>(j) * width);
  }
  // Two bin rows of the local background (and of the noise inflation)
  // interpolated along x, cached.
  bin_rows_.resize(4 * static_cast<size_t>(width));
  InterpolationWeights(annulus_.cols, bin_centre0, bin, width, &bin_index_, &bin_weight_);
  int cached[2] = {-1, -1};
  auto cache_bin_row = [&](int by) {
    const int k = by % 2;
    if (cached[k] != by) {
      InterpolateWithWeights(annulus_[by], bin_index_.data(), bin_weight_.data(), width,
                             bin_rows_.data() + static_cast<size_t>(k) * width, annulus_.cols);
      InterpolateWithWeights(inflation_[by], bin_index_.data(), bin_weight_.data(), width,
                             bin_rows_.data() + static_cast<size_t>(k + 2) * width,
                             annulus_.cols);
      cached[k] = by;
    }
  };
  auto cached_bin_row = [&](int by) -> const float* {
    cache_bin_row(by);
    return bin_rows_.data() + static_cast<size_t>(by % 2) * width;
  };
  auto cached_inflation_row = [&](int by) -> const float* {
    cache_bin_row(by);
    return bin_rows_.data() + static_cast<size_t>(by % 2 + 2) * width;
  };
  std::vector<const float*> rows(taps);
  int filtered_through = -1;
  for (int y = 0; y < height; ++y) {
    const int need = std::min(height - 1, y + radius);
    while (filtered_through < need) {
      ++filtered_through;
      RowFilter(frame[filtered_through], width, kernel_.data() + radius, radius,
                ring_.data() + slot(filtered_through));
    }
    for (int j = 0; j < taps; ++j) {
      rows[j] = ring_.data() + slot(std::clamp(y + j - radius, 0, height - 1));
    }
    ColumnFilter(rows.data(), width, kernel_.data() + radius, radius, column_out_.data());
    // Background and noise rows: linear in y between rows of nodes that
    // were interpolated in x once (two cached bin rows, all mesh rows).
    const double fy_bins = (y - bin_centre0) / bin;
    const int by0 = std::clamp(static_cast<int>(std::floor(fy_bins)), 0, annulus_.rows - 1);
    const int by1 = std::min(annulus_.rows - 1, by0 + 1);
    const float fy = static_cast<float>(std::clamp(fy_bins - by0, 0.0, 1.0));
    LerpRows(cached_bin_row(by0), cached_bin_row(by1), fy, width, background_row_.data());
    int my0, my1;
    float mfy;
    BackgroundMesh::Bracket(mesh_.node_y_px(), y, &my0, &my1, &mfy);
    LerpRows(noise_rows_.data() + static_cast<size_t>(my0) * width,
             noise_rows_.data() + static_cast<size_t>(my1) * width, mfy, width,
             noise_row_.data());
    LerpRows(cached_inflation_row(by0), cached_inflation_row(by1), fy, width,
             inflation_row_.data());
    MultiplyRow(inflation_row_.data(), width, noise_row_.data());
    CompensateToSnr(background_row_.data(), noise_row_.data(), width, scale, inv_norm,
                    column_out_.data(), snr_[y]);
  }

  // Calibration: the model SNR's actual spread in each mesh cell (robust,
  // on every sample_step_px-th row). Clutter the annulus does not cancel
  // and noise the pixel model misses show up here; the threshold is scaled
  // by max(1, spread), so it stays threshold_snr sigma of the real field.
  CalibrateSnr();
  const float thr = static_cast<float>(options_.threshold_snr);
  for (int y = 0; y < height; ++y) {
    InterpolateRow(mesh_, calibration_, y, width, calibration_row_.data());
    if (ThresholdSnr(snr_[y], calibration_row_.data(), width, thr, mask_[y])) row_hit_[y] = 1;
  }
}

void CentroidDetector::CalibrateSnr() {
  const int nx = mesh_.cells_x(), ny = mesh_.cells_y();
  calibration_.assign(static_cast<size_t>(nx) * ny, 1.0f);
  if (!options_.calibrate_snr) return;
  const int step = options_.background.sample_step_px;
  const std::vector<int>& ex = mesh_.edge_x_px();
  const std::vector<int>& ey = mesh_.edge_y_px();
  const double clip = options_.background.clip_sigma;
  const double ratio = TruncatedGaussianStdRatio(clip);
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      // Start at the model's unit spread, then clip (sources fall out).
      double scale = 1.0, mean = 0.0;
      for (int pass = 0; pass <= options_.background.clip_iterations; ++pass) {
        double s1 = 0.0, s2 = 0.0, n = 0.0;
        const float lo = static_cast<float>(mean - clip * scale);
        const float hi = static_cast<float>(mean + clip * scale);
        for (int y = ey[j] + step / 2; y < ey[j + 1]; y += step) {
          SumWithin(snr_[y] + ex[i], ex[i + 1] - ex[i], lo, hi, &s1, &s2, &n);
        }
        if (n < 2.0) break;
        mean = s1 / n;
        scale = std::sqrt(std::max(0.0, s2 / n - mean * mean)) / ratio;
      }
      calibration_[static_cast<size_t>(j) * nx + i] = static_cast<float>(std::max(1.0, scale));
    }
  }
  std::vector<float> scratch;
  MedianFilterNodes(&calibration_, nx, ny, options_.background.median_filter_cells);
}

void CentroidDetector::FindPeaks() {
  peaks_.clear();
  const int height = mask_.rows;
  const int width = mask_.cols;
  const float threshold = static_cast<float>(options_.threshold_snr);
  int component_base = 0;
  for (int y = 0; y < height;) {
    if (!row_hit_[y]) {
      ++y;
      continue;
    }
    const int band_top = y;
    while (y < height && row_hit_[y]) ++y;
    const int band_rows = y - band_top;
    const cv::Rect band(0, band_top, width, band_rows);
    const int n = cv::connectedComponentsWithStats(mask_(band), labels_, stats_, centroids_, 8,
                                                   CV_32S);
    // Local maxima of each component (plateaus: the first pixel in raster
    // order wins, so the result is deterministic).
    std::vector<Peak> local;
    for (int label = 1; label < n; ++label) {
      const int bx = stats_.at<int>(label, cv::CC_STAT_LEFT);
      const int by = stats_.at<int>(label, cv::CC_STAT_TOP);
      const int bw = stats_.at<int>(label, cv::CC_STAT_WIDTH);
      const int bh = stats_.at<int>(label, cv::CC_STAT_HEIGHT);
      local.clear();
      for (int ry = by; ry < by + bh; ++ry) {
        const int* lab = labels_.ptr<int>(ry);
        const float* s = snr_[band_top + ry];
        for (int rx = bx; rx < bx + bw; ++rx) {
          if (lab[rx] != label) continue;
          const float value = s[rx];
          bool is_max = true;
          for (int dy = -1; dy <= 1 && is_max; ++dy) {
            const int qy = ry + dy;
            if (qy < 0 || qy >= band_rows) continue;
            const int* qlab = labels_.ptr<int>(qy);
            const float* qs = snr_[band_top + qy];
            for (int dx = -1; dx <= 1; ++dx) {
              const int qx = rx + dx;
              if ((dx == 0 && dy == 0) || qx < 0 || qx >= width || qlab[qx] != label) continue;
              const bool earlier = dy < 0 || (dy == 0 && dx < 0);
              if (qs[qx] > value || (earlier && qs[qx] == value)) {
                is_max = false;
                break;
              }
            }
          }
          if (is_max) {
            Peak p;
            p.x = rx;
            p.y = band_top + ry;
            p.snr = value;
            p.component = component_base + label;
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
            const float v = mask_(sy, sx) ? snr_(sy, sx) : threshold;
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
    component_base += n;
  }
  std::stable_sort(peaks_.begin(), peaks_.end(),
                   [](const Peak& a, const Peak& b) { return a.snr > b.snr; });
  if (static_cast<int>(peaks_.size()) > options_.max_sources_per_frame) {
    peaks_.resize(options_.max_sources_per_frame);
  }
}

double CentroidDetector::MinNeighbourRatio(double sigma_px) {
  if (sigma_px != neighbour_ratio_sigma_px_) {
    // Smallest (sum of the 4 neighbours) / (peak pixel) over subpixel
    // positions within the peak pixel, on a 21 x 21 grid (the ratio is
    // smooth; the grid's error is far below the test's noise margin).
    constexpr int kSteps = 20;
    double lowest = std::numeric_limits<double>::infinity();
    for (int i = 0; i <= kSteps; ++i) {
      for (int j = 0; j <= kSteps; ++j) {
        const double du = -0.5 + double(i) / kSteps, dv = -0.5 + double(j) / kSteps;
        const double x0 = IntegratedGaussian1D(0, du, sigma_px).value;
        const double y0 = IntegratedGaussian1D(0, dv, sigma_px).value;
        const double xs = IntegratedGaussian1D(-1, du, sigma_px).value +
                          IntegratedGaussian1D(1, du, sigma_px).value;
        const double ys = IntegratedGaussian1D(-1, dv, sigma_px).value +
                          IntegratedGaussian1D(1, dv, sigma_px).value;
        lowest = std::min(lowest, (y0 * xs + x0 * ys) / (x0 * y0));
      }
    }
    neighbour_ratio_ = lowest;
    neighbour_ratio_sigma_px_ = sigma_px;
  }
  return neighbour_ratio_;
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
    for (int c = 0; c < w.width_px; ++c) {
      const std::uint16_t dn = row[x0 + c];
      const size_t k = static_cast<size_t>(r) * w.width_px + c;
      w.value_e[k] = static_cast<float>((dn - level_dn) * gain);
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
  // pixel, a PSF at any subpixel position puts at least min_neighbour_ratio
  // of its peak pixel into the four neighbours.
  if (options_.sharp_reject_sigma > 0.0 && !(flags & (kFlagSaturated | kFlagNearEdge)) &&
      peak.x > 0 && peak.y > 0 && peak.x + 1 < frame.cols && peak.y + 1 < frame.rows) {
    auto at = [&](int x, int y) { return (frame(y, x) - level_dn) * gain; };
    const double centre = at(peak.x, peak.y);
    const double neighbours = at(peak.x - 1, peak.y) + at(peak.x + 1, peak.y) +
                              at(peak.x, peak.y - 1) + at(peak.x, peak.y + 1);
    const double r = MinNeighbourRatio(sigma);
    const double var = 4.0 * noise_e * noise_e + std::max(0.0, neighbours) +
                       r * r * (noise_e * noise_e + std::max(0.0, centre));
    if (neighbours < r * centre - options_.sharp_reject_sigma * std::sqrt(var)) return false;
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
  const bool maybe_extended = !fit.usable || (flags & kFlagSaturated) ||
                              (!(flags & kFlagBlended) && bad_chi2);
  if (maybe_extended) {
    // Intensity centroid and rms width of the component's footprint.
    const int margin = static_cast<int>(std::ceil(kExtendedMarginSigma * sigma));
    int bx0 = peak.x, by0 = peak.y, bx1 = peak.x, by1 = peak.y;
    // Grow a box over the connected mask pixels around the peak.
    for (bool grew = true; grew;) {
      grew = false;
      auto any_in_row = [&](int y, int xa, int xb) {
        for (int x = xa; x <= xb; ++x)
          if (mask_(y, x)) return true;
        return false;
      };
      auto any_in_col = [&](int x, int ya, int yb) {
        for (int y = ya; y <= yb; ++y)
          if (mask_(y, x)) return true;
        return false;
      };
      if (by0 > 0 && any_in_row(by0 - 1, bx0, bx1)) { --by0; grew = true; }
      if (by1 < mask_.rows - 1 && any_in_row(by1 + 1, bx0, bx1)) { ++by1; grew = true; }
      if (bx0 > 0 && any_in_col(bx0 - 1, by0, by1)) { --bx0; grew = true; }
      if (bx1 < mask_.cols - 1 && any_in_col(bx1 + 1, by0, by1)) { ++bx1; grew = true; }
    }
    bx0 = std::max(0, bx0 - margin);
    by0 = std::max(0, by0 - margin);
    bx1 = std::min(frame.cols - 1, bx1 + margin);
    by1 = std::min(frame.rows - 1, by1 + margin);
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
        if (!wide && !(flags & kFlagSaturated)) {
          // A failed fit of a compact source: the windowed centroid, with a
          // conservative variance.
          const double snr = std::max(static_cast<double>(peak.snr), 1.0);
          const double var =
              kFallbackVarianceFactor * (sigma * sigma + kPixelVariancePx2) / (snr * snr);
          detection->pixel = Eigen::Vector2d(u0, v0);
          detection->pixel_covariance = var * Eigen::Matrix2d::Identity();
          detection->snr = snr;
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
  detection->flags = flags;
  return detection->snr >= options_.min_snr;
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
  // The bins serve both the noise mesh and the matched filter's local
  // background (one pass over the frame).
  BinMeans(frame, options_.background.bin_px, &bin_means_, &bin_scratch_);
  EstimateBackgroundFromBins(frame, bin_means_, options_.background.bin_px, options_.background,
                             &mesh_);
  MatchedFilterAndThreshold(frame, info.psf_sigma_px);
  FindPeaks();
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
    if (d.flags & kFlagExtended) extended_components.push_back(peak.component);
    detections.push_back(std::move(d));
  }
  std::stable_sort(detections.begin(), detections.end(),
                   [](const Detection& a, const Detection& b) { return a.flux_e > b.flux_e; });
  return detections;
}

std::vector<Detection> DetectCentroids(const cv::Mat1w& frame, const FrameInfo& info,
                                       const DetectOptions& options) {
  CentroidDetector detector(options);
  return detector.Detect(frame, info);
}

}  // namespace irtrack::detect
