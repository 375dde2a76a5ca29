// SPDX-License-Identifier: MIT
// Intensity centroid of a saturated, elongated boost plume by a weighted
// least-squares fit of a plume model with Ceres' TinySolver (as
// detect/psf_fit.h fits points).
//
// Model (electrons on the pixel whose centre is (x, y), pixel convention of
// docs/design.md): a line source from the body along the image of the plume axis
// with an exponential profile, truncated at K = profile_lengths e-foldings,
// each of its points an isotropic Gaussian of sigma s integrated exactly
// over the pixel (detect/psf_model.h), plus a residual background b:
//   m(x, y) = F sum_i w_i E(x; u_i, s) E(y; v_i, s) + b,
//   (u_i, v_i) = c + (l_i - lbar) a,   w_i = (e^-l_i0 - e^-l_i1) / (1 - e^-K),
// with N segments [l_i0, l_i1] of [0, K] (l_i their midpoints) and
// lbar = sum_i w_i l_i (0.925 for K = 4), so that c is the model's
// intensity centroid: the electron-weighted mean position of the blob,
// which is what a trajectory model of the plume's offset from the body
// needs. The motion smear over the exposure (< 0.2 px for a GEO view of a
// boost) and the plume's width are absorbed by s. Parameters, in order:
//   cu, cv [px]  intensity centroid,
//   au, av [px]  image of one e-folding length of the plume, from the body
//                towards the tail (any direction: zero is a point),
//   s [px]       Gaussian sigma of each point of the line (>= the PSF's),
//   f [1]        flux F / F0 (F0 the starting flux, so f is O(1)),
//   b [e-]       residual background per pixel,
//   q [1]        flux P / F0 of a point (PSF sigma) at the head, the body:
//                hot after the cut-off (re-entry heating, a bright body),
//                with a weak prior q ~ N(0, 1) (fit_point; else q = 0).
// The reported centroid is that of line and point together,
// c - P / (F + P) lbar a, and the flux F + P.
// Data: a box of pixels d_k [e-] relative to the mesh background. Pixels at
// the saturation level carry only a lower bound: they are censored, a
// one-sided residual (m_k - d_k) / sigma_k when the model falls below the
// level and zero above it (PlumeFitOptions::censor_saturated; else left
// out). Weights 1 / sigma_k with sigma_k^2 = the background variance +
// the source's shot noise + (relative_model_error m_k)^2, held fixed in a
// solve and recomputed from the solution for the next (as in psf_fit.h).
// Pixels whose residual is an outlier (a dead or hot pixel the detector's
// maps do not know) are left out and the fit repeated.
// The start comes from the box's moments; the profile's direction (which
// end is the body) is fitted from both starts and the better chi2 kept.
// Covariance: (J^T J)^-1 of the whitened residuals at the solution, the
// noise-only bound of the centroid; the caller inflates it for model error
// (DetectOptions::plume_*).
// Validity: one plume per box, K and the exponential profile as the
// renderer draws it (render/frame_renderer.h); a non-exponential plume
// fits with a larger chi2 and its centroid error grows with the misfit.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <cstdint>
#include <vector>

#include "core/detection.h"
#include "detect/background.h"

namespace irtrack::detect {

struct PlumeWindow {
  int x0_px = 0;  // column of the box's first pixel
  int y0_px = 0;  // row of the box's first pixel
  int width_px = 0;
  int height_px = 0;
  std::vector<float> value_e;             // row-major [e-], relative to the background
  std::vector<unsigned char> valid;       // 0: left out
  std::vector<unsigned char> saturated;   // 1: at the saturation level (value_e is a lower bound)
  double background_variance_e2 = 0.0;    // [e-^2] per pixel
  double source_variance_per_e = 1.0;     // [e-^2 / e-] shot noise of the source
};

struct PlumeFitOptions {
  double profile_lengths = 4.0;  // [e-foldings] K, the profile's cut
  int segments = 32;             // N, points along the line
  // [1] relative model error per pixel added to the weights' variance
  // (the pixel gains' spread and the model's misfit of the brightest pixels).
  double relative_model_error = 0.003;
  bool censor_saturated = true;  // false: saturated pixels are left out
  int max_iterations = 60;       // Levenberg-Marquardt iterations per solve
  int reweight_passes = 2;       // solves, each with weights from the previous one
  double min_sigma_ratio = 0.7;  // bounds of s, times the PSF sigma
  double max_sigma_ratio = 5.0;
  double max_axis_px = 30.0;     // [px] longest e-folding length accepted
  // A pixel whose whitened residual exceeds this many times the residuals'
  // robust scale (a dead or hot pixel under the plume) is left out and the
  // fit repeated (0: keep all).
  double clip_sigma = 8.0;
  // Fit a point (the hot body, PSF sigma) at the line's head with its own
  // flux too: the centroid is then the line's and the point's together.
  bool fit_point = true;

  void Validate() const;
};

struct PlumeFitResult {
  bool usable = false;         // converged, centre inside the box, positive flux, bounds held
  double u_px = 0.0;           // intensity centroid
  double v_px = 0.0;
  Eigen::Vector2d axis_px = Eigen::Vector2d::Zero();  // one e-folding, body to tail [px]
  double sigma_px = 0.0;       // fitted s
  double flux_e = 0.0;         // F + P, saturated core included
  double point_flux_e = 0.0;   // P, the point's (may be slightly negative: noise)
  double flux_sigma_e = 0.0;
  double background_e = 0.0;
  Eigen::Matrix2d covariance_px2 = Eigen::Matrix2d::Zero();  // of (u, v), noise only
  double axis_chi2 = 0.0;      // a' C_a^-1 a: how significantly the source is a line
  double chi2 = 0.0;           // sum of squared whitened residuals (censored ones included)
  int dof = 0;                 // residuals - parameters
  int saturated_px = 0;        // censored pixels
  int outliers_px = 0;         // pixels left out as dead or hot (clip_sigma)
  int iterations = 0;          // over all passes and both starts
};

// Fits the window. (u0, v0): a starting centroid (e.g. the box's intensity
// centroid), psf_sigma_px: the optics' Gaussian sigma.
PlumeFitResult FitPlume(const PlumeWindow& window, double u0_px, double v0_px, double psf_sigma_px,
                        const PlumeFitOptions& options);

// Detect-only flag bit, next to those of core/detection.h and
// centroid_detector.h: the position is the plume model's intensity centroid
// (FitPlume), its covariance the fit's, inflated (PlumeMeasureOptions).
inline constexpr std::uint32_t kFlagPlumeFit = 1u << 6;

// How the detector measures an extended or saturated source with the model.
struct PlumeMeasureOptions {
  PlumeFitOptions fit;
  // The covariance is the fit's times max(1, chi2 / dof) (the misfit of
  // the model, PRNU included, as if it were noise) plus sigma_floor_px^2
  // per axis: the model error measured against the renderer's truth
  // (docs/plume.md), which the chi2 of a saturated fit does not show.
  bool chi2_inflation = true;
  double sigma_floor_px = 0.0;  // [px]
  // Also measure extended sources without a saturated pixel (the plume
  // before it saturates, low in the absorbing air, and the fading tail):
  // their model centroid is 0.001-0.07 px from the truth's where the
  // footprint's is 0.05-1.3 px (docs/plume.md). Off: only the model's flux
  // replaces the footprint's (the sub-frame burn-out time needs one flux
  // measure through the cut-off) and the footprint keeps its position.
  bool fit_unsaturated = true;
  // [px] floor of a fit without a saturated pixel (in quadrature): the
  // absorbed plume's profile is not the model's exponential (measured:
  // 0.01-0.02 px off with a noise-only sigma of 0.002 px).
  double unsaturated_sigma_floor_px = 0.015;
  // A fit whose body term is below -max_negative_point_fraction of its flux
  // (the point and the line's head traded flux: a shape misfit) gets at
  // least negative_point_sigma_px per axis.
  double max_negative_point_fraction = 0.05;
  double negative_point_sigma_px = 0.3;
  // [px] the box fitted is the footprint's, grown to at least this around
  // its centroid (a fading plume's faint end lies below the threshold).
  int min_box_half_width_px = 9;
  // [px] a fitted centroid farther than this (plus one e-folding length)
  // from the footprint's is a fit that ran off: the footprint's stays.
  double max_shift_px = 1.5;

  void Validate() const;
};

// The bounding box of the connected non-zero pixels of `mask` around
// (x, y) (grown row and column at a time), grown by margin_px and clipped
// to the mask.
cv::Rect FootprintBox(const cv::Mat1b& mask, int x, int y, int margin_px);

// Replaces the detection's position, covariance, flux and SNR by the plume
// model's fit over the `footprint` box of the frame (grown to
// min_box_half_width_px around the detection's position) (values relative to the mesh level
// [DN] times gain [e-/DN]; pixels at or above saturation_dn censored;
// noise_e [e-] the background noise per pixel) and adds kFlagPlumeFit.
// Without a saturated pixel and fit_unsaturated, only the flux is replaced.
// Returns false, leaving the detection as it was, when the fit is not usable.
bool MeasurePlume(const cv::Mat1w& frame, const BackgroundMesh& mesh, const cv::Rect& footprint,
                  double gain_e_per_dn, double saturation_dn, double noise_e, double psf_sigma_px,
                  const PlumeMeasureOptions& options, Detection* detection);

// The model's expected electrons on pixel (x, y) for the parameters of the
// file comment (f = F, in electrons), for tests and diagnostics.
double PlumeModelAt(int x_px, int y_px, double cu_px, double cv_px, double au_px, double av_px,
                    double sigma_px, double flux_e, const PlumeFitOptions& options);

}  // namespace irtrack::detect
