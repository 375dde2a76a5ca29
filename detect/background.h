// SPDX-License-Identifier: MIT
// Background and noise maps of a frame, SExtractor-style.
//
// The frame is first reduced to the means of bin_px x bin_px blocks (the
// same bins the detector's local background uses), then cut into a mesh of
// cells of about cell_px (whole bins; the last row and column of cells
// absorb the remainder). In each cell the median and MAD of a 7 x 7 subset
// of bins start a kappa-sigma clipping (clip_sigma, clip_iterations) of the
// mean of the bin means (the level) and of the standard deviation of the
// differences of horizontally adjacent pixels on every sample_step_px-th
// row (the noise, over sqrt(2): shot, read and fixed-pattern noise alike,
// and a smooth background inside a cell does not inflate it). Standard deviations are corrected for the
// truncation of a Gaussian at +-clip_sigma, so they are unbiased for pure
// noise. The mesh is median-filtered over median_filter_cells x
// median_filter_cells nodes (a bright source or a hot cluster in one cell
// does not pull its node), and the maps between node centres are bilinear,
// constant beyond the outermost centres. The clutter the renderer draws is
// smooth on the cell scale, so the interpolation error is far below the
// noise.
//
// Units: DN, the frame's own counts. The noise never falls below the
// quantization noise of integer counts, 1/sqrt(12) DN.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

namespace irtrack::detect {

struct BackgroundOptions {
  int cell_px = 64;               // [px] mesh cell size
  int bin_px = 2;                 // [px] side of the blocks the level uses
  int sample_step_px = 4;         // [px] the noise uses every n-th row of a cell
  double clip_sigma = 3.0;        // [sigma] kappa of the kappa-sigma clipping
  int clip_iterations = 2;        // clipping passes after the first (median/MAD start)
  int median_filter_cells = 3;    // [cells] odd; 1 disables the mesh median filter

  // Throws ConfigError naming the field when a value is out of range.
  void Validate() const;
};

// Mesh of background level and noise, with bilinear interpolation.
class BackgroundMesh {
 public:
  int cells_x() const { return cells_x_; }
  int cells_y() const { return cells_y_; }
  // Node values, row-major (cells_y x cells_x) [DN].
  const std::vector<float>& level_dn() const { return level_dn_; }
  const std::vector<float>& noise_dn() const { return noise_dn_; }
  // Clipped standard deviation of the cell's bin means [DN]: their noise and
  // the clutter inside the cell (the spread the level was clipped with).
  const std::vector<float>& level_spread_dn() const { return level_spread_dn_; }
  // Cell boundaries [px], cells + 1 of them along each axis.
  const std::vector<int>& edge_x_px() const { return edge_x_px_; }
  const std::vector<int>& edge_y_px() const { return edge_y_px_; }
  // Node centres [px].
  const std::vector<float>& node_x_px() const { return node_x_px_; }
  const std::vector<float>& node_y_px() const { return node_y_px_; }

  // Bilinear interpolation at (u, v) [px] of level and noise [DN].
  double LevelAt(double u_px, double v_px) const;
  double NoiseAt(double u_px, double v_px) const;

  // Interpolation weights along one axis: value = (1-f) * node[i0] + f * node[i1].
  static void Bracket(const std::vector<float>& centres, double x, int* i0, int* i1, float* f);

 private:
  friend void EstimateBackground(const cv::Mat1w&, const BackgroundOptions&, BackgroundMesh*);
  friend void EstimateBackgroundAndBins(const cv::Mat1w&, const BackgroundOptions&, cv::Mat1f*,
                                        std::vector<float>*, BackgroundMesh*);
  double Interpolate(const std::vector<float>& values, double u_px, double v_px) const;

  int cells_x_ = 0;
  int cells_y_ = 0;
  std::vector<float> level_dn_;
  std::vector<float> noise_dn_;
  std::vector<float> level_spread_dn_;
  std::vector<float> node_x_px_;
  std::vector<float> node_y_px_;
  std::vector<int> edge_x_px_;  // cells_x_ + 1 cell boundaries [px]
  std::vector<int> edge_y_px_;
  std::vector<int> edge_x_bins_;  // the same in bins
  std::vector<int> edge_y_bins_;
  int bin_px_ = 0;
  cv::Mat1f bins_;
  std::vector<float> bin_scratch_;
  std::vector<float> scratch_;
  std::vector<float> scratch2_;
  std::vector<float> scratch3_;
  std::vector<const float*> cell_rows_;
};

// Fills `mesh` for `frame` (reusing its buffers). Throws InputError if the
// frame is empty.
void EstimateBackground(const cv::Mat1w& frame, const BackgroundOptions& options,
                        BackgroundMesh* mesh);

// The same, also filling `bins` with the frame's bin means (BinMeans with
// options.bin_px; `scratch` is reused): each row of cells' statistics run
// right after its rows of bins, while those frame rows and bins are in
// cache.
void EstimateBackgroundAndBins(const cv::Mat1w& frame, const BackgroundOptions& options,
                               cv::Mat1f* bins, std::vector<float>* scratch, BackgroundMesh* mesh);

// Means of bin_px x bin_px blocks (edge blocks may be partial), as a
// ceil(rows / bin_px) x ceil(cols / bin_px) image; `scratch` is reused.
void BinMeans(const cv::Mat1w& frame, int bin_px, cv::Mat1f* means, std::vector<float>* scratch);

// Sums of a kappa-sigma clipping pass.
struct ClipSums {
  double sum = 0.0;    // of (value - centre)
  double sum2 = 0.0;   // of its square
  double count = 0.0;  // values within the range
};

// Adds to `sums` the offsets from `centre` of the values within
// centre +- half_range, and their squares, over the first n values of each
// of n_rows rows (one pass of a clipping over a cell: the mesh's, the
// detector's SNR calibration).
void AccumulateClipped(const float* const* rows, int n_rows, int n, float centre,
                       float half_range, ClipSums* sums);

// The k-th smallest of the n values (0 <= k < n; the value std::nth_element
// puts at k, which it may also do to the buffer): by rank counting up to 64
// values (the mesh's start subsets and median filters), else by
// nth_element.
float SelectKth(float* values, int n, int k);

// The median (the (n / 2)-th smallest, 0-based) of n >= 1 finite values and
// the median of their absolute deviations from it, |v - median|, by the
// same rank; exactly the values SelectKth gives. `values` may be reordered
// or overwritten.
void MedianAndMad(float* values, int n, float* median, float* mad);

// Median filter of an nx x ny grid (row-major) over width x width nodes
// (odd; 1 leaves it unchanged); edge nodes use the neighbours they have.
// `scratch` is reused.
void MedianFilterGrid(std::vector<float>* values, int nx, int ny, int width,
                      std::vector<float>* scratch);

// 1/sqrt(12) DN: the rms error of rounding to integer counts, the floor of
// any noise estimate on integer data.
inline constexpr double kQuantizationNoiseDn = 0.28867513459481287;

// Ratio of the standard deviation of a unit Gaussian truncated to +-k to 1,
// sqrt(1 - 2 k phi(k) / (2 Phi(k) - 1)); divides the clipped rms.
double TruncatedGaussianStdRatio(double k);

}  // namespace irtrack::detect
