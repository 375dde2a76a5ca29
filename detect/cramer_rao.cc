// SPDX-License-Identifier: MIT
#include "detect/cramer_rao.h"

#include <Eigen/Cholesky>
#include <cmath>
#include <vector>

#include "core/error.h"
#include "detect/psf_model.h"

namespace irtrack::detect {

namespace {

// Pixels beyond this many sigma carry < 1e-9 of the flux, and so of the
// information (the margin of 2 px covers the pixel integration).
constexpr double kBoundWindowSigmas = 6.0;
constexpr int kBoundWindowMarginPx = 2;

}  // namespace

CentroidBound PointSourceCramerRao(double u_px, double v_px, const PointSourceModel& model,
                                   bool background_known) {
  IRTRACK_CHECK(std::isfinite(model.psf_sigma_px) && model.psf_sigma_px > 0.0)
      << "psf_sigma_px = " << model.psf_sigma_px;
  IRTRACK_CHECK(std::isfinite(model.flux_e) && model.flux_e > 0.0) << "flux_e = " << model.flux_e;
  const int half = static_cast<int>(std::ceil(kBoundWindowSigmas * model.psf_sigma_px)) +
                   kBoundWindowMarginPx;
  const int x0 = static_cast<int>(std::lround(u_px)) - half;
  const int y0 = static_cast<int>(std::lround(v_px)) - half;
  const int n = 2 * half + 1;
  std::vector<PixelFraction> ex(n), ey(n);
  for (int i = 0; i < n; ++i) {
    ex[i] = IntegratedGaussian1D(x0 + i, u_px, model.psf_sigma_px);
    ey[i] = IntegratedGaussian1D(y0 + i, v_px, model.psf_sigma_px);
  }
  const double floor_var = model.background_e_per_px + model.read_noise_e * model.read_noise_e +
                           model.extra_variance_e2;
  Eigen::Matrix4d fisher = Eigen::Matrix4d::Zero();
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const double shape = ex[i].value * ey[j].value;
      const double var = model.flux_e * shape + floor_var;
      if (!(var > 0.0)) continue;
      const Eigen::Vector4d g(model.flux_e * ex[i].d_center * ey[j].value,
                              model.flux_e * ex[i].value * ey[j].d_center, shape, 1.0);
      fisher.noalias() += g * g.transpose() / var;
    }
  }
  const int dim = background_known ? 3 : 4;
  const Eigen::MatrixXd info = fisher.topLeftCorner(dim, dim);
  const Eigen::MatrixXd cov = info.ldlt().solve(Eigen::MatrixXd::Identity(dim, dim));
  CentroidBound bound;
  bound.covariance = cov.topLeftCorner(3, 3);
  bound.sigma_u_px = std::sqrt(cov(0, 0));
  bound.sigma_v_px = std::sqrt(cov(1, 1));
  bound.sigma_flux_e = std::sqrt(cov(2, 2));
  bound.snr = model.flux_e / bound.sigma_flux_e;
  return bound;
}

}  // namespace irtrack::detect
