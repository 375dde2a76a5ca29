// SPDX-License-Identifier: MIT
// Subpixel position and flux of a point source by a weighted least-squares
// fit of the pixel-integrated Gaussian PSF (detect/psf_model.h) with Ceres'
// TinySolver (a dense Levenberg-Marquardt for a few parameters).
//
// Data: a window of pixels d_i [e-] from which the mesh background has been
// subtracted. Model: m_i = F * E(x_i; u, s) * E(y_i; v, s) + b, with
// parameters, in order,
//   du, dv [px]  offset of (u, v) from the reference point (u_ref, v_ref),
//   F [e-]       total flux,
//   b [e-]       residual local background per pixel,
//   s [px]       PSF sigma (only when PsfFitOptions::fit_sigma; else fixed).
// Residuals r_i = (m_i - d_i) / sqrt(var_i) with var_i = the background
// variance of the window (from the noise map, so read noise, background shot
// noise and fixed-pattern residue as measured) + source_variance_per_e * m_src,
// the shot noise of the model's source part. The weights are held fixed in a
// solve and recomputed from the solution for the next (iteratively
// reweighted least squares: weights taken from the data would bias the flux).
// An optional Gaussian prior on b (PsfWindow::background_prior_sigma_e)
// ties it to the local-background estimate. At the solution the covariance
// is (J^T J)^-1 of the whitened residuals (prior included),
// the inverse Fisher information of the Gaussian noise model, which is the
// Cramer-Rao bound of detect/cramer_rao.h when the model holds.
// Saturated pixels are left out of the window (they carry only "at least").
#pragma once

#include <ceres/ceres.h>

#include <Eigen/Core>
#include <vector>

namespace irtrack::detect {

// One window of background-subtracted pixels around a candidate.
struct PsfWindow {
  int x0_px = 0;  // column of the window's first pixel
  int y0_px = 0;  // row of the window's first pixel
  int width_px = 0;
  int height_px = 0;
  std::vector<float> value_e;          // row-major, width_px * height_px [e-]
  std::vector<unsigned char> valid;    // 0 where a pixel is left out (saturated)
  double background_variance_e2 = 0.0; // [e-^2] per pixel
  double source_variance_per_e = 1.0;  // [e-^2 / e-] shot noise of the source
  // Gaussian prior b ~ N(0, background_prior_sigma_e^2) on the residual
  // background, from the local-background estimate the values are relative
  // to (0 = no prior: b is free). Without it the flux of a faint source
  // loses ~10 % of its SNR to the background fitted in the small window.
  double background_prior_sigma_e = 0.0;
};

struct PsfFitOptions {
  bool fit_sigma = false;      // fit the PSF sigma too (frames of unknown optics)
  int max_iterations = 25;     // Levenberg-Marquardt iterations per solve
  int reweight_passes = 2;     // solves, each with weights from the previous one
  double min_sigma_ratio = 0.3;  // bounds of a fitted sigma, times the nominal one
  double max_sigma_ratio = 3.0;
};

struct PsfFitResult {
  bool usable = false;         // converged, inside the window, positive flux
  double u_px = 0.0;
  double v_px = 0.0;
  double flux_e = 0.0;
  double background_e = 0.0;   // residual local background per pixel
  double sigma_px = 0.0;       // fitted (or the fixed nominal) PSF sigma
  Eigen::Matrix2d covariance_px2 = Eigen::Matrix2d::Zero();  // (u, v)
  double flux_sigma_e = 0.0;
  double chi2 = 0.0;           // sum of squared whitened residuals
  int dof = 0;                 // residuals - parameters
  int iterations = 0;          // over all passes
};

// Ceres cost of one window, with analytic derivatives. Parameter block:
// (du, dv, F, b[, s]) as in the file comment.
class PsfWindowCost : public ceres::CostFunction {
 public:
  PsfWindowCost(const PsfWindow& window, double u_ref_px, double v_ref_px, double sigma_px,
                bool fit_sigma);
  // Sets the weights 1/sqrt(var_i) from a parameter vector.
  void SetWeightsFrom(const double* params);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;
  int num_params() const { return fit_sigma_ ? 5 : 4; }

 private:
  struct Pixel {
    int col;
    int row;
    double value_e;
    double weight;  // 1/sqrt(var)
  };
  const PsfWindow& window_;
  double u_ref_px_;
  double v_ref_px_;
  double sigma_px_;
  bool fit_sigma_;
  std::vector<Pixel> pixels_;
};

// Gaussian-weighted iterative centroid (the "windowed" centroid of
// SExtractor's XWIN): starts at (u0, v0), weight sigma = sigma_px. Returns
// false (and leaves u, v at the start) when the weighted sum is not positive.
bool WindowedCentroid(const PsfWindow& window, double sigma_px, double* u_px, double* v_px);

// Least-squares flux [e-] of a PSF of sigma_px at (u, v) over the window's
// valid pixels (unweighted, residual background zero; 0 without pixels).
double LinearFluxAt(const PsfWindow& window, double u_px, double v_px, double sigma_px);

// Fits the window starting at (u0, v0) with flux from a linear fit there.
PsfFitResult FitPsf(const PsfWindow& window, double u0_px, double v0_px, double sigma_px,
                    const PsfFitOptions& options);

}  // namespace irtrack::detect
