// SPDX-License-Identifier: MIT
// Cramer-Rao lower bound for the position and flux of a point source.
//
// Model (the renderer's, see detect/psf_model.h): pixel i holds
//   mu_i = F * E(x_i; u, sigma) * E(y_i; v, sigma) + B   [e-]
// with Poisson shot noise on mu_i and Gaussian read noise; the variance of a
// pixel is approximated by var_i = mu_i + read_noise_e^2 + extra_variance_e2
// (the usual Gaussian approximation of Poisson + read noise, exact in the
// limit of many electrons; extra_variance_e2 takes e.g. the quantization
// noise gain^2/12). The Fisher information of theta = (u, v, F[, B]) is
//   I_jk = sum_i (d mu_i / d theta_j)(d mu_i / d theta_k) / var_i
// summed over a window of +-(kBoundWindowSigmas sigma + 2) px, wide enough
// that the omitted pixels change the bound by < 1e-6 relatively. The bound is
// the inverse: Cov(theta_hat) >= I^-1 for any unbiased estimator.
#pragma once

#include <Eigen/Core>

namespace irtrack::detect {

struct PointSourceModel {
  double psf_sigma_px = 1.0;         // [px] Gaussian PSF standard deviation
  double flux_e = 0.0;               // [e-] total source signal in the frame
  double background_e_per_px = 0.0;  // [e-] mean sky + dark per pixel
  double read_noise_e = 0.0;         // [e-] rms per pixel
  double extra_variance_e2 = 0.0;    // [e-^2] per pixel, e.g. quantization
};

struct CentroidBound {
  double sigma_u_px = 0.0;    // [px] sqrt of the bound on var(u)
  double sigma_v_px = 0.0;    // [px]
  double sigma_flux_e = 0.0;  // [e-]
  // Flux over its bound: the best SNR any flux estimator can reach.
  double snr = 0.0;
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();  // (u, v, F) [px^2, px e-, e-^2]
};

// Bound for a source at (u_px, v_px). With background_known = false the
// background B is a fourth unknown (a local-background fit), which can only
// loosen the bound. Throws std::logic_error (IRTRACK_CHECK) on sigma <= 0 or
// flux <= 0.
CentroidBound PointSourceCramerRao(double u_px, double v_px, const PointSourceModel& model,
                                   bool background_known = true);

}  // namespace irtrack::detect
