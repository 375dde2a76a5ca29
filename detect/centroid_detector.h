// SPDX-License-Identifier: MIT
// Point-source detection and subpixel centroids in one frame.
//
// Steps, all on the frame's 16-bit counts (DN):
//  1. Noise mesh (detect/background.h): the per-pixel noise N [DN].
//  2. PSF-matched filter: the frame convolved with the pixel-integrated
//     Gaussian k (separable, half-width r = matched_filter_radius_sigma *
//     sigma), made zero-sum by subtracting sum(k) times a local background:
//     the mean over an annulus of local_background_bin_px bins (a ring of
//     local_background_ring_bins bins outside a box that clears the kernel),
//     interpolated bilinearly between bin centres. A locally linear
//     background cancels and only its curvature over the annulus (~30 px)
//     remains; near the frame edges the annulus shrinks symmetrically and
//     the noise term grows with it. The bins are first clipped to their
//     3 x 3 median +- clip_sigma of their noise (a dead or hot pixel in the
//     ring would otherwise shift the background of ~100 pixels), and the
//     annulus mean is corrected for the background's curvature, measured
//     with nested boxes of clipped bins (curvature_box_bins): a clutter
//     peak no longer leaves a positive residual. In SNR units
//     snr = (k' * d) / (N sqrt(sum k'^2)). For a source centred on a pixel
//     this is within a few % of the SNR of the optimal flux estimate; on a
//     pixel corner it loses up to ~25 % at sigma 0.5 px, less at larger
//     sigma, hence threshold_snr below min_snr. The filter (columns on the
//     frame's rows, then the row) and the SNR are one pass over the frame,
//     row by row; the SNR's measured spread per mesh cell (robust, >= 1,
//     on every sample_step_px-th row, as soon as a row of cells is done)
//     then scales the threshold (calibrate_snr), so clutter the annulus
//     leaves and noise the pixel model misses do not become detections.
//  3. Connected components (cv::connectedComponents, 8-connected) of the
//     mask, only in the rows that hold a hit (stacked, bands apart); in
//     each, the local maxima of the filtered SNR, split into sources when the
//     filtered SNR dips between them by deblend_min_dip_snr (flag: blended;
//     each then fits only the pixels nearer to it than to its neighbours).
//  4. For each source, a PSF fit with Ceres (detect/psf_fit.h) in a window of
//     +-fit_half_width_sigma * sigma, relative to the annulus background
//     (with a prior of its uncertainty on the fitted residual background),
//     started from a windowed centroid, in electrons (DN times
//     gain_e_per_dn; without a gain the counts are taken as electrons), with
//     the covariance of the fit. Saturated pixels are left out (flag). A
//     source much wider than the PSF (a boost-phase plume: bad chi2 and a
//     footprint rms width above extended_width_ratio * sigma) gets the
//     background-subtracted intensity centroid of its footprint instead,
//     flagged extended. A saturated one is then
//     measured with a plume model (detect/plume_fit.h: an exponential line
//     source convolved with a Gaussian, the saturated core censored); its
//     intensity centroid, flux and inflated covariance replace the
//     footprint's (flag kFlagPlumeFit) when the fit is usable. A compact source that the point model still does
//     not fit (chi2 per dof beyond shape_chi2_sigma of its spread: the
//     plume fading after burn-out, an unresolved pair) is flagged
//     kFlagShapeMismatch and its covariance is scaled by the reduced chi2
//     and grown by the window's second moments in excess of the PSF's.
//     A fit that fails (no convergence, negative flux, centre out of the
//     window) while its chi2 still fits a point gives the windowed
//     centroid with a conservative variance (kFlagFitFailed) and the
//     matched filter's SNR, never a footprint measurement: that would
//     count the clutter around a faint candidate as an extended source.
//     Hot pixels are told from sources by their neighbours, also on the
//     frame's edge (with the neighbours it has).
//     Detections whose fitted SNR is below min_snr are dropped.
//
// Output: Detections with u, v [px] in the pixel convention of docs/design.md,
// covariance [px^2], flux [e-] and snr = flux / its standard deviation;
// sorted by decreasing flux. The detector never sees the truth.
// Frames must be at least ~32 x 32 px (the local-background annulus).
#pragma once

#include <opencv2/core.hpp>
#include <array>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "core/detection.h"
#include "detect/background.h"
#include "detect/plume_fit.h"
#include "detect/psf_fit.h"

namespace irtrack::detect {

// Detect-only flag bit, next to those of core/detection.h: the source is
// resolved (much wider than the PSF, e.g. the boost plume), so its position
// is the intensity centroid of the footprint, not a PSF fit.
inline constexpr std::uint32_t kFlagExtended = 1u << 4;
// Detect-only flag bit: the PSF fit's chi2 shows a source that is not a
// point (e.g. the plume fading after burn-out, or an unresolved neighbour);
// the covariance includes the footprint's excess second moments.
inline constexpr std::uint32_t kFlagShapeMismatch = 1u << 5;

// What the detector knows about a frame: its identity and the static sensor
// description, never the truth.
struct FrameInfo {
  std::string camera_id;
  long long frame_index = 0;
  double t_s = 0.0;              // [s] mid-exposure time since the epoch
  double psf_sigma_px = 0.0;     // [px] Gaussian PSF sigma, > 0
  double gain_e_per_dn = 0.0;    // [e-/DN]; 0 = unknown, counts taken as electrons
  double saturation_dn = 65535;  // [DN] a pixel at or above this is saturated
  // Pixels (non-zero) where no source is reported, e.g. the camera's
  // LimbExclusionMask; null or empty: none. Same size as the frame.
  const cv::Mat1b* exclusion_mask = nullptr;
};

struct DetectOptions {
  BackgroundOptions background;
  double matched_filter_radius_sigma = 2.5;  // [PSF sigma] filter half-width
  int local_background_bin_px = 2;    // [px] bin size of the local background
  int local_background_ring_bins = 1; // [bins] annulus width of the local background
  // Two thresholds: the matched filter, sampled at pixel centres, loses up
  // to ~25 % of a source's SNR at a pixel corner (sigma 0.5 px), so it is
  // set below the fitted-SNR cut, which does not depend on the pixel phase.
  double threshold_snr = 4.5;         // [sigma] matched-filter detection threshold
  // Scale the threshold by the measured spread of the filtered SNR in each
  // mesh cell (when above 1): residual clutter does not become detections.
  bool calibrate_snr = true;
  double min_snr = 5.2;               // [sigma] fitted flux / its sigma to keep a detection
  double deblend_min_dip_snr = 3.0;   // [sigma] dip between two peaks to split them
  double deblend_min_dip_fraction = 0.1;  // and at least this fraction of the fainter peak
  double fit_half_width_sigma = 3.0;  // [PSF sigma] fit window half-width
  int min_fit_half_width_px = 2;      // [px] the window is at least 2*this+1 wide
  PsfFitOptions fit;
  // Tie the fit's residual background to the annulus mean with its own
  // uncertainty (noise / sqrt(annulus pixels)); false leaves it free.
  bool background_prior = true;
  // Subtract the local background's gradient across the fit window: a
  // plane fitted to the clipped bins of the annulus around the peak (the
  // source's light stays inside the annulus). A gradient left in the window
  // moves a PSF fit by ~8 pi sigma^4 g / flux [px] (g in e-/px per px): for
  // clutter this is 0.01 px, slowly varying, and does not average down
  // over frames. The plane's own noise adds < 1 % to the centroid variance.
  bool local_gradient = true;
  // A source is extended when the fit's chi2 per degree of freedom exceeds
  // this and its footprint's rms width exceeds extended_width_ratio * sigma.
  double extended_chi2_per_dof = 4.0;
  double extended_width_ratio = 1.5;
  // Added in quadrature to the noise-only covariance of a footprint
  // (extended or saturated) centroid: its systematic error [px].
  double footprint_sigma_floor_px = 0.3;
  // An extended or saturated source is measured with the plume model
  // (detect/plume_fit.h: its intensity centroid, the saturated core
  // censored); the footprint's centroid stays when that fit fails.
  bool plume_fit = true;
  PlumeMeasureOptions plume;
  // A PSF fit whose chi2 per degree of freedom exceeds 1 by more than this
  // many of its standard deviations sqrt(2 / dof) is flagged
  // kFlagShapeMismatch and its covariance grown (0: off).
  double shape_chi2_sigma = 3.0;
  // Sharp artefacts (hot pixels, cosmic rays): a peak whose four neighbours
  // hold less than any subpixel position of the PSF allows, by more than
  // this many sigma of their noise, is dropped before the fit (0: keep all).
  double sharp_reject_sigma = 5.0;
  int max_sources_per_frame = 64;     // brightest kept when a frame has more
  // A connected component of the threshold mask wider or taller than this
  // is not a source but an edge of the background (the Earth's limb in the
  // field of a camera far from the target, a cloud edge): it is skipped, so
  // its ridge of maxima neither costs a fit per pixel nor crowds the target
  // out of max_sources_per_frame. A boost plume's component is ~10 px.
  int max_component_extent_px = 64;
  // [px] half-width of the band along the Earth's limb where no source is
  // reported, for cameras whose pose is known (detect/limb_mask.h; applied
  // by the callers that build FrameInfo::exclusion_mask; 0: none).
  int limb_exclusion_px = 32;
  static constexpr int kMaxLimbExclusionPx = 100000;  // Validate's bound (irtrack score's too)
  // Half-width [bins] of the boxes that measure the background's curvature
  // (second derivatives), removed from the annulus mean so clutter peaks
  // and ridges do not become detections; 0 turns the correction off.
  int curvature_box_bins = 8;

  // Throws ConfigError naming the field when a value is out of range.
  void Validate() const;
};

// A detector with its scratch buffers, reused from frame to frame (one per
// thread). Not thread-safe; DetectCentroids() makes a temporary one.
struct CurvatureScratch;

// Wall time of the stages of the last Detect() call [ms] (steady clock; for
// benchmarks and profiling: bench/detect_bench prints them).
struct DetectStageTimes {
  double background_ms = 0.0;  // bin means and the noise mesh
  double filter_ms = 0.0;      // local background, matched filter, threshold, calibration
  // Parts of filter_ms:
  double local_background_ms = 0.0;  // clipped bins, annulus means, curvature
  double filter_rows_ms = 0.0;       // the filter and SNR rows, each cell row's SNR calibration
  double calibration_ms = 0.0;       // the calibration's median filter and the threshold mask
  double peaks_ms = 0.0;       // connected components, local maxima, deblending
  double measure_ms = 0.0;     // windows, artefact tests, PSF fits
};

class CentroidDetector {
 public:
  explicit CentroidDetector(const DetectOptions& options);
  ~CentroidDetector();
  CentroidDetector(CentroidDetector&&) noexcept;
  CentroidDetector& operator=(CentroidDetector&&) noexcept;

  // Throws InputError if the frame is empty or psf_sigma_px is not positive.
  std::vector<Detection> Detect(const cv::Mat1w& frame, const FrameInfo& info);

  // The background mesh of the last frame (for tests and diagnostics).
  const BackgroundMesh& background() const { return mesh_; }
  // The threshold scale per mesh cell of the last frame (>= 1; row-major
  // like the mesh nodes), for tests and diagnostics.
  const std::vector<float>& snr_calibration() const { return calibration_; }
  // Number of sources handed to the fit in the last frame.
  int last_source_count() const { return last_source_count_; }
  const DetectStageTimes& last_stage_times() const { return stage_times_; }

 private:
  struct Peak {
    int x = 0;
    int y = 0;
    float snr = 0.0f;
    int component = 0;
    bool blended = false;
  };
  void MatchedFilterAndThreshold(const cv::Mat1w& frame, double sigma_px);
  void FindPeaks();
  // Calibration of the threshold in mesh cell row j, once its sample rows
  // are filtered: the model SNR's actual spread in each cell (robust, on
  // every sample_step_px-th row). Clutter the annulus does not cancel and
  // noise the pixel model misses show up here; the threshold is scaled by
  // max(1, spread), so it stays threshold_snr sigma of the real field.
  void CalibrateCellRow(int j);
  void MarkSampleRows(int height);
  bool Measure(const cv::Mat1w& frame, const FrameInfo& info, const Peak& peak,
               Detection* detection);
  double AnnulusLevelAt(double u_px, double v_px) const;  // [DN]
  // Least-squares gradient [DN/px] of the clipped bins of the annulus
  // around the bin holding pixel (x, y); zero when too few bins remain.
  Eigen::Vector2d AnnulusGradientAt(int x, int y) const;
  static Eigen::Matrix2d ExcessMoments(const PsfWindow& window, double u_px, double v_px,
                                       double sigma_px, double background_e);  // [px^2]
  // The neighbours of a peak pixel inside the frame, as bits.
  static constexpr int kLeft = 1, kRight = 2, kUp = 4, kDown = 8;
  // Smallest (sum of the `neighbours` present) / (peak pixel) of a PSF of
  // sigma_px centred anywhere within the peak pixel (cached).
  double MinNeighbourRatio(double sigma_px, int neighbours);

  DetectOptions options_;
  BackgroundMesh mesh_;
  std::vector<float> kernel_;      // 1-D matched filter taps
  cv::Mat1b mask_;                 // threshold mask
  // Filtered SNR (model units) of the rows above the threshold (and of the
  // calibration's sample rows until their cell row is calibrated), nullptr
  // for the others.
  std::vector<float*> snr_rows_;
  // The rows of the matched filter's pass, SNR slots included, 4 KB-aligned
  // (MatchedFilterAndThreshold lays them out).
  struct FreeDeleter {
    void operator()(float* p) const { std::free(p); }
  };
  std::unique_ptr<float[], FreeDeleter> row_arena_;
  size_t row_arena_floats_ = 0;
  std::vector<float*> free_slots_;  // SNR slots not holding a kept row
  std::vector<float> row_max_snr_;
  std::vector<unsigned char> sample_row_;
  std::vector<unsigned char> mask_dirty_;  // mask row holds a set pixel
  std::vector<unsigned char> row_hit_;
  std::vector<float> calibration_row_;
  std::vector<float> calibration_;  // per mesh cell, >= 1
  std::vector<const float*> calibration_rows_;  // a cell's sampled SNR rows (CalibrateCellRow)
  std::vector<float> median_scratch_;           // MedianFilterGrid's (the calibration)
  std::vector<const std::uint16_t*> frame_rows_;  // the column filter's taps
  std::unique_ptr<CurvatureScratch> curvature_;
  std::vector<float> bin_scratch_;
  cv::Mat1f bin_means_, annulus_;
  cv::Mat1f inflation_;             // noise inflation per bin column, by vertical half-width (AnnulusMeans)
  int annulus_inner_bins_ = 0, annulus_outer_bins_ = 0;
  cv::Mat1f annulus_row_sums_;     // ring and box sums of recent bin rows, a ring buffer (AnnulusMeans)
  std::vector<int> bin_index_;
  std::vector<float> bin_weight_;
  cv::Mat labels_;
  std::vector<cv::Rect> boxes_;    // bounding box of each label (compact rows and columns)
  cv::Mat1b compact_mask_buffer_;  // the hit rows and columns, bands apart (FindPeaks)
  cv::Mat1i labels_buffer_;        // labels_ is its top left
  std::vector<int> compact_rows_;  // frame row of each compact row (-1: separator)
  std::vector<int> compact_cols_;  // frame column of each compact column (-1: separator)
  std::vector<unsigned char> column_hit_;  // a hit row holds a hit in the column
  std::vector<Peak> peaks_;
  std::vector<const Peak*> neighbours_;
  PsfWindow window_;
  int last_source_count_ = 0;
  DetectStageTimes stage_times_;
  double annulus_px_ = 1.0;  // pixels in the full annulus
  std::array<double, 16> neighbour_ratio_{};  // by neighbour bits; < 0: not computed
  double neighbour_ratio_sigma_px_ = -1.0;
  int bin_px_ = 1;
};

namespace internal {
// For tests: the matched filter's SNR of two rows that share their
// background, noise and inflation rows, by the kernel this CPU's dispatch
// picks (portable = false: on AVX-512, lane shifts of aligned loads) or by
// the loop every CPU runs (portable = true). row0 and row1 are pixel 0 of
// rows padded with at least max(radius, 16) floats on each side and 64-byte
// aligned; b0, b1 the background rows (weights 1 - fb, fb of each row's),
// q0, q1 the inverse noise rows (1 - fq, fq), highest[2] the rows' maxima.
void SnrRowPairForTesting(bool portable, const float* row0, const float* row1, const float* half,
                          int radius, const float* b0, const float* b1, const float fb[2],
                          const float* q0, const float* q1, const float fq[2],
                          const float* inverse_inflation, float scale, int width, float* snr0,
                          float* snr1, float highest[2]);

// For tests: the local background's row box sums (the ring's columns at
// distances (inner, outer] and the whole box of half-width outer) over
// columns [x_lo, x_hi) of a row of `width` columns, by the kernel this CPU's
// dispatch picks or (portable) by the loop every CPU runs.
void BoxRowSumsForTesting(bool portable, const float* in, int width, int x_lo, int x_hi, int inner,
                          int outer, float* ring_sum, float* box_sum);

// For tests: a row of `count` bin values (bins of 2 px) interpolated
// linearly to `width` pixels (the local background's rows), by the kernel
// this CPU's dispatch picks or (portable) by the loop every CPU runs.
void UpsampleBins2ForTesting(bool portable, const float* values, int count, int width, float* row);
}  // namespace internal

// Convenience: one frame with a temporary detector.
std::vector<Detection> DetectCentroids(const cv::Mat1w& frame, const FrameInfo& info,
                                       const DetectOptions& options);

}  // namespace irtrack::detect
