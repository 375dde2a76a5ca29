// SPDX-License-Identifier: MIT
#include "detect/psf_fit.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

#include "detect/psf_model.h"

namespace irtrack::detect {

namespace {

// The windowed centroid stops when a step moves it less than this [px], far
// below any centroid noise; it is only the fit's starting point.
constexpr double kCentroidTolerancePx = 1e-4;
constexpr int kCentroidMaxIterations = 20;
// Parameter and function tolerances of the fit: a step of 1e-10 relative
// is far below the noise of any parameter.
constexpr double kFitTolerance = 1e-10;

// r = b / sigma_b: the prior on the residual background (parameter 3).
class BackgroundPrior : public ceres::CostFunction {
 public:
  BackgroundPrior(double sigma_e, int num_params) : inv_sigma_(1.0 / sigma_e), np_(num_params) {
    set_num_residuals(1);
    mutable_parameter_block_sizes()->push_back(num_params);
  }
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    residuals[0] = parameters[0][3] * inv_sigma_;
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      for (int i = 0; i < np_; ++i) jacobians[0][i] = 0.0;
      jacobians[0][3] = inv_sigma_;
    }
    return true;
  }

 private:
  double inv_sigma_;
  int np_;
};

}  // namespace

PsfWindowCost::PsfWindowCost(const PsfWindow& window, double u_ref_px, double v_ref_px,
                             double sigma_px, bool fit_sigma)
    : window_(window),
      u_ref_px_(u_ref_px),
      v_ref_px_(v_ref_px),
      sigma_px_(sigma_px),
      fit_sigma_(fit_sigma) {
  for (int r = 0; r < window.height_px; ++r) {
    for (int c = 0; c < window.width_px; ++c) {
      const int k = r * window.width_px + c;
      if (!window.valid[k]) continue;
      pixels_.push_back({c, r, window.value_e[k], 1.0});
    }
  }
  set_num_residuals(static_cast<int>(pixels_.size()));
  mutable_parameter_block_sizes()->push_back(num_params());
}

void PsfWindowCost::SetWeightsFrom(const double* params) {
  const double u = u_ref_px_ + params[0];
  const double v = v_ref_px_ + params[1];
  const double sigma = fit_sigma_ ? params[4] : sigma_px_;
  std::vector<double> ex(window_.width_px), ey(window_.height_px);
  for (int c = 0; c < window_.width_px; ++c) {
    ex[c] = IntegratedGaussian1D(window_.x0_px + c, u, sigma).value;
  }
  for (int r = 0; r < window_.height_px; ++r) {
    ey[r] = IntegratedGaussian1D(window_.y0_px + r, v, sigma).value;
  }
  for (Pixel& p : pixels_) {
    const double source = std::max(0.0, params[2] * ex[p.col] * ey[p.row]);
    p.weight = 1.0 / std::sqrt(window_.background_variance_e2 +
                               window_.source_variance_per_e * source);
  }
}

bool PsfWindowCost::Evaluate(double const* const* parameters, double* residuals,
                             double** jacobians) const {
  const double* p = parameters[0];
  const double u = u_ref_px_ + p[0];
  const double v = v_ref_px_ + p[1];
  const double flux = p[2];
  const double background = p[3];
  const double sigma = fit_sigma_ ? p[4] : sigma_px_;
  if (!(sigma > 0.0)) return false;
  // Separable model: one pixel fraction per column and per row.
  PixelFraction ex_buf[64], ey_buf[64];
  std::vector<PixelFraction> ex_heap, ey_heap;
  PixelFraction* ex = ex_buf;
  PixelFraction* ey = ey_buf;
  if (window_.width_px > 64 || window_.height_px > 64) {
    ex_heap.resize(window_.width_px);
    ey_heap.resize(window_.height_px);
    ex = ex_heap.data();
    ey = ey_heap.data();
  }
  for (int c = 0; c < window_.width_px; ++c) {
    ex[c] = IntegratedGaussian1D(window_.x0_px + c, u, sigma);
  }
  for (int r = 0; r < window_.height_px; ++r) {
    ey[r] = IntegratedGaussian1D(window_.y0_px + r, v, sigma);
  }
  const int np = num_params();
  double* jac = (jacobians != nullptr) ? jacobians[0] : nullptr;
  for (size_t k = 0; k < pixels_.size(); ++k) {
    const Pixel& px = pixels_[k];
    const PixelFraction& fx = ex[px.col];
    const PixelFraction& fy = ey[px.row];
    const double shape = fx.value * fy.value;
    residuals[k] = px.weight * (flux * shape + background - px.value_e);
    if (jac != nullptr) {
      double* row = jac + k * np;
      row[0] = px.weight * flux * fx.d_center * fy.value;
      row[1] = px.weight * flux * fx.value * fy.d_center;
      row[2] = px.weight * shape;
      row[3] = px.weight;
      if (fit_sigma_) {
        row[4] = px.weight * flux * (fx.d_sigma * fy.value + fx.value * fy.d_sigma);
      }
    }
  }
  return true;
}

bool WindowedCentroid(const PsfWindow& window, double sigma_px, double* u_px, double* v_px) {
  double u = *u_px;
  double v = *v_px;
  const double inv_two_s2 = 1.0 / (2.0 * sigma_px * sigma_px);
  const double u_lo = window.x0_px, u_hi = window.x0_px + window.width_px - 1;
  const double v_lo = window.y0_px, v_hi = window.y0_px + window.height_px - 1;
  for (int it = 0; it < kCentroidMaxIterations; ++it) {
    double sw = 0.0, sx = 0.0, sy = 0.0;
    for (int r = 0; r < window.height_px; ++r) {
      const double dy = window.y0_px + r - v;
      for (int c = 0; c < window.width_px; ++c) {
        const int k = r * window.width_px + c;
        if (!window.valid[k]) continue;
        const double dx = window.x0_px + c - u;
        const double w = std::exp(-(dx * dx + dy * dy) * inv_two_s2) * window.value_e[k];
        sw += w;
        sx += w * dx;
        sy += w * dy;
      }
    }
    if (!(sw > 0.0)) return false;
    // XWIN's factor 2: for a Gaussian source of the window's sigma the
    // product of two Gaussians has half the variance, so the weighted mean
    // moves half as far as the source is off.
    const double step_u = 2.0 * sx / sw;
    const double step_v = 2.0 * sy / sw;
    u = std::clamp(u + step_u, u_lo, u_hi);
    v = std::clamp(v + step_v, v_lo, v_hi);
    if (std::hypot(step_u, step_v) < kCentroidTolerancePx) break;
  }
  *u_px = u;
  *v_px = v;
  return true;
}

PsfFitResult FitPsf(const PsfWindow& window, double u0_px, double v0_px, double sigma_px,
                    const PsfFitOptions& options) {
  PsfFitResult result;
  result.sigma_px = sigma_px;
  PsfWindowCost cost(window, u0_px, v0_px, sigma_px, options.fit_sigma);
  const int np = cost.num_params();
  const int n = cost.num_residuals();
  if (n <= np) return result;

  // Linear flux at the start position, residual background zero.
  double params[5] = {0.0, 0.0, 0.0, 0.0, sigma_px};
  {
    double sdm = 0.0, smm = 0.0;
    for (int r = 0; r < window.height_px; ++r) {
      const double ey = IntegratedGaussian1D(window.y0_px + r, v0_px, sigma_px).value;
      for (int c = 0; c < window.width_px; ++c) {
        const int k = r * window.width_px + c;
        if (!window.valid[k]) continue;
        const double m = ey * IntegratedGaussian1D(window.x0_px + c, u0_px, sigma_px).value;
        sdm += m * window.value_e[k];
        smm += m * m;
      }
    }
    params[2] = smm > 0.0 ? sdm / smm : 0.0;
  }

  ceres::Problem::Options problem_options;
  problem_options.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  problem.AddResidualBlock(&cost, nullptr, params);
  const bool prior = window.background_prior_sigma_e > 0.0;
  BackgroundPrior background_prior(prior ? window.background_prior_sigma_e : 1.0, np);
  if (prior) problem.AddResidualBlock(&background_prior, nullptr, params);
  // The centre stays inside the window (half a pixel beyond its edge pixels).
  problem.SetParameterLowerBound(params, 0, window.x0_px - 0.5 - u0_px);
  problem.SetParameterUpperBound(params, 0, window.x0_px + window.width_px - 0.5 - u0_px);
  problem.SetParameterLowerBound(params, 1, window.y0_px - 0.5 - v0_px);
  problem.SetParameterUpperBound(params, 1, window.y0_px + window.height_px - 0.5 - v0_px);
  if (options.fit_sigma) {
    problem.SetParameterLowerBound(params, 4, options.min_sigma_ratio * sigma_px);
    problem.SetParameterUpperBound(params, 4, options.max_sigma_ratio * sigma_px);
  }
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_QR;
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.function_tolerance = kFitTolerance;
  solver_options.parameter_tolerance = kFitTolerance;
  solver_options.gradient_tolerance = kFitTolerance * kFitTolerance;
  solver_options.logging_type = ceres::SILENT;
  solver_options.minimizer_progress_to_stdout = false;
  solver_options.num_threads = 1;

  bool converged = false;
  for (int pass = 0; pass < options.reweight_passes; ++pass) {
    cost.SetWeightsFrom(params);
    ceres::Solver::Summary summary;
    ceres::Solve(solver_options, &problem, &summary);
    result.iterations += static_cast<int>(summary.iterations.size());
    converged = summary.termination_type == ceres::CONVERGENCE;
    if (!summary.IsSolutionUsable()) return result;
  }

  // Covariance from the whitened Jacobian at the solution.
  std::vector<double> residuals(n), jacobian(static_cast<size_t>(n) * np);
  const double* parameter_blocks[] = {params};
  double* jacobian_blocks[] = {jacobian.data()};
  if (!cost.Evaluate(parameter_blocks, residuals.data(), jacobian_blocks)) return result;
  Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> j(
      jacobian.data(), n, np);
  Eigen::MatrixXd info = j.transpose() * j;
  if (prior) {
    info(3, 3) += 1.0 / (window.background_prior_sigma_e * window.background_prior_sigma_e);
  }
  Eigen::LDLT<Eigen::MatrixXd> ldlt(info);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return result;
  const Eigen::MatrixXd cov = ldlt.solve(Eigen::MatrixXd::Identity(np, np));

  result.u_px = u0_px + params[0];
  result.v_px = v0_px + params[1];
  result.flux_e = params[2];
  result.background_e = params[3];
  if (options.fit_sigma) result.sigma_px = params[4];
  result.covariance_px2 = cov.topLeftCorner(2, 2);
  result.flux_sigma_e = std::sqrt(std::max(0.0, cov(2, 2)));
  result.chi2 = Eigen::Map<const Eigen::VectorXd>(residuals.data(), n).squaredNorm();
  result.dof = n - np;
  result.usable = converged && result.flux_e > 0.0 && result.covariance_px2.allFinite() &&
                  result.covariance_px2(0, 0) > 0.0 && result.covariance_px2(1, 1) > 0.0 &&
                  result.u_px > window.x0_px - 0.5 &&
                  result.u_px < window.x0_px + window.width_px - 0.5 &&
                  result.v_px > window.y0_px - 0.5 &&
                  result.v_px < window.y0_px + window.height_px - 0.5;
  return result;
}

}  // namespace irtrack::detect
