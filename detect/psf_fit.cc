// SPDX-License-Identifier: MIT
#include "detect/psf_fit.h"

#include <ceres/tiny_solver.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "detect/psf_model.h"

namespace irtrack::detect {

namespace {

// The windowed centroid stops when a step moves it less than this [px], far
// below any centroid noise; it is only the fit's starting point.
constexpr double kCentroidTolerancePx = 1e-4;
constexpr int kCentroidMaxIterations = 20;
// The fit stops when a step changes chi2 (the sum of the whitened squared
// residuals, in units of the noise) by less than this: a step worth 1e-3
// sigma of the parameters it moves. A faint source's fit converges
// linearly (its residuals, noise, are as large as its signal); with a
// relative tolerance of 1e-10 on the cost many such fits ran out of
// iterations, and their candidates went on to the footprint measurement.
constexpr double kFitChi2Tolerance = 1e-6;
// Step (relative to the parameter vector, whose norm is the flux's) and
// gradient tolerances far below any parameter's noise: chi2 decides.
constexpr double kFitStepTolerance = 1e-12;
constexpr double kFitGradientTolerance = 1e-20;
// A fit that ran out of iterations still converged when the Gauss-Newton
// step left from its end, squared in units of the parameters' standard
// deviations (the Newton decrement g' H^-1 g, g = J' r, H = J' J), is
// below this. A faint source's fit converges linearly (at SNR 5 by ~0.87
// per iteration: its residuals, the noise, are as large as its signal), so
// the step underestimates the distance left by up to ~10x: 1e-6 keeps
// that below 0.01 sigma.
constexpr double kFitNewtonDecrementTolerance = 1e-6;

// The whitened residuals of a window and the prior on its residual
// background (parameter 3, r = b / sigma_b, last) as one function of the
// parameters, for Ceres' TinySolver: a dense Levenberg-Marquardt for a few
// parameters, without ceres::Problem's per-solve setup (a 7 x 7 window:
// ~75 us per fit with two ceres::Solve, ~19 us with TinySolver).
class WindowFunction {
 public:
  using Scalar = double;
  enum { NUM_RESIDUALS = Eigen::Dynamic, NUM_PARAMETERS = Eigen::Dynamic };

  // prior_sigma_e <= 0: no prior.
  WindowFunction(const PsfWindowCost& cost, double prior_sigma_e)
      : cost_(cost),
        inv_prior_sigma_(prior_sigma_e > 0.0 ? 1.0 / prior_sigma_e : 0.0),
        pixels_(cost.num_residuals()) {}
  int NumResiduals() const { return pixels_ + (inv_prior_sigma_ > 0.0 ? 1 : 0); }
  int NumParameters() const { return cost_.num_params(); }

  // jacobian: column-major, NumResiduals() x NumParameters(), or null.
  bool operator()(const double* params, double* residuals, double* jacobian) const {
    const int np = NumParameters(), nr = NumResiduals();
    const double* blocks[] = {params};
    row_major_.resize(static_cast<size_t>(pixels_) * np);
    double* jacobian_blocks[] = {row_major_.data()};
    if (!cost_.Evaluate(blocks, residuals, jacobian != nullptr ? jacobian_blocks : nullptr)) {
      // A trial step TinySolver cannot evaluate (sigma <= 0): a residual it
      // rejects, never values left from before.
      std::fill(residuals, residuals + nr, std::numeric_limits<double>::quiet_NaN());
      return false;
    }
    if (inv_prior_sigma_ > 0.0) residuals[pixels_] = params[3] * inv_prior_sigma_;
    if (jacobian != nullptr) {
      for (int j = 0; j < np; ++j) {
        double* column = jacobian + static_cast<size_t>(j) * nr;
        for (int k = 0; k < pixels_; ++k) column[k] = row_major_[static_cast<size_t>(k) * np + j];
        if (inv_prior_sigma_ > 0.0) column[pixels_] = j == 3 ? inv_prior_sigma_ : 0.0;
      }
    }
    return true;
  }

 private:
  const PsfWindowCost& cost_;
  double inv_prior_sigma_;
  int pixels_;
  mutable std::vector<double> row_major_;
};

// Iteratively reweighted fit of `params` (TinySolver, reweight_passes
// solves). Returns false when a solve ends on a non-finite solution
// (params unchanged); *converged is false when the last solve hit
// max_iterations.
bool SolveReweighted(PsfWindowCost* cost, double prior_sigma_e, const PsfFitOptions& options,
                     double* params, int* iterations, bool* converged) {
  const WindowFunction function(*cost, prior_sigma_e);
  using Solver = ceres::TinySolver<WindowFunction>;
  Solver solver;
  // TinySolver's function tolerance is on the change of sum r^2 = chi2;
  // its iteration count includes the first evaluation (max - 1 steps).
  solver.options.max_num_iterations = options.max_iterations + 1;
  solver.options.function_tolerance = kFitChi2Tolerance;
  solver.options.parameter_tolerance = kFitStepTolerance;
  solver.options.gradient_tolerance = kFitGradientTolerance;
  Solver::Parameters x = Eigen::Map<const Eigen::VectorXd>(params, cost->num_params());
  for (int pass = 0; pass < options.reweight_passes; ++pass) {
    cost->SetWeightsFrom(x.data());
    const Solver::Summary& summary = solver.Solve(function, &x);
    *iterations += summary.iterations;
    if (!x.allFinite()) return false;
    *converged = summary.status != Solver::HIT_MAX_ITERATIONS;
  }
  Eigen::Map<Eigen::VectorXd>(params, cost->num_params()) = x;
  return true;
}

// The normal equations of the whitened fit at `params`: H = J' J and
// g = J' r with the background prior's terms, and the pixels' residuals.
struct NormalEquations {
  Eigen::MatrixXd h;
  Eigen::VectorXd g;
  Eigen::VectorXd residuals;  // the pixels' (not the prior's)
};

// False when the cost cannot be evaluated there.
bool EvaluateNormalEquations(const PsfWindowCost& cost, double prior_sigma_e, const double* params,
                             NormalEquations* out) {
  const int n = cost.num_residuals(), np = cost.num_params();
  out->residuals.resize(n);
  std::vector<double> jacobian(static_cast<size_t>(n) * np);
  const double* parameter_blocks[] = {params};
  double* jacobian_blocks[] = {jacobian.data()};
  if (!cost.Evaluate(parameter_blocks, out->residuals.data(), jacobian_blocks)) return false;
  const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> j(
      jacobian.data(), n, np);
  out->h = j.transpose() * j;
  out->g = j.transpose() * out->residuals;
  if (prior_sigma_e > 0.0) {
    out->h(3, 3) += 1.0 / (prior_sigma_e * prior_sigma_e);
    out->g(3) += params[3] / (prior_sigma_e * prior_sigma_e);
  }
  return true;
}

// The Newton decrement g' H^-1 g of the fit at `params`: the Gauss-Newton
// step left, squared in units of the parameters' standard deviations.
// Infinite when it cannot be evaluated.
double NewtonDecrement(const PsfWindowCost& cost, double prior_sigma_e, const double* params) {
  NormalEquations eq;
  if (!EvaluateNormalEquations(cost, prior_sigma_e, params, &eq)) {
    return std::numeric_limits<double>::infinity();
  }
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(eq.h);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return std::numeric_limits<double>::infinity();
  const double decrement = eq.g.dot(ldlt.solve(eq.g));
  return std::isfinite(decrement) ? decrement : std::numeric_limits<double>::infinity();
}

}  // namespace

double LinearFluxAt(const PsfWindow& window, double u_px, double v_px, double sigma_px) {
  std::vector<PixelFraction> ex(window.width_px), ey(window.height_px);
  IntegratedGaussianRun(window.x0_px, window.width_px, u_px, sigma_px, ex.data());
  IntegratedGaussianRun(window.y0_px, window.height_px, v_px, sigma_px, ey.data());
  double sdm = 0.0, smm = 0.0;
  for (int r = 0; r < window.height_px; ++r) {
    for (int c = 0; c < window.width_px; ++c) {
      const int k = r * window.width_px + c;
      if (!window.valid[k]) continue;
      const double m = ey[r].value * ex[c].value;
      sdm += m * window.value_e[k];
      smm += m * m;
    }
  }
  return smm > 0.0 ? sdm / smm : 0.0;
}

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
  std::vector<PixelFraction> ex(window_.width_px), ey(window_.height_px);
  IntegratedGaussianRun(window_.x0_px, window_.width_px, u, sigma, ex.data());
  IntegratedGaussianRun(window_.y0_px, window_.height_px, v, sigma, ey.data());
  for (Pixel& p : pixels_) {
    const double source = std::max(0.0, params[2] * ex[p.col].value * ey[p.row].value);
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
  IntegratedGaussianRun(window_.x0_px, window_.width_px, u, sigma, ex);
  IntegratedGaussianRun(window_.y0_px, window_.height_px, v, sigma, ey);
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
  double params[5] = {0.0, 0.0, LinearFluxAt(window, u0_px, v0_px, sigma_px), 0.0, sigma_px};

  // Unconstrained; the bounds are enforced on the solution: a centre
  // outside the window (half a pixel beyond its edge pixels) makes the fit
  // unusable, and a fitted sigma beyond its range is the constrained
  // optimum's active bound: fitted again with sigma fixed there.
  const double prior_sigma_e = window.background_prior_sigma_e;
  bool converged = false;
  if (!SolveReweighted(&cost, prior_sigma_e, options, params, &result.iterations, &converged)) {
    return result;
  }
  std::optional<PsfWindowCost> fixed;  // sigma held at its active bound
  if (options.fit_sigma) {
    const double lo = options.min_sigma_ratio * sigma_px, hi = options.max_sigma_ratio * sigma_px;
    if (!(params[4] >= lo && params[4] <= hi)) {
      params[4] = std::clamp(params[4], lo, hi);
      fixed.emplace(window, u0_px, v0_px, params[4], false);
      if (!SolveReweighted(&*fixed, prior_sigma_e, options, params, &result.iterations, &converged)) {
        return result;
      }
      cost.SetWeightsFrom(params);  // the covariance's weights, at the solution
    }
  }
  // A fit out of iterations may still have converged (linearly): the step
  // left, on the parameters the last solve was free in and with its weights.
  if (!converged) {
    converged = NewtonDecrement(fixed ? *fixed : cost, prior_sigma_e, params) <
                kFitNewtonDecrementTolerance;
  }

  // Covariance from the whitened Jacobian at the solution.
  NormalEquations eq;
  if (!EvaluateNormalEquations(cost, prior_sigma_e, params, &eq)) return result;
  Eigen::LDLT<Eigen::MatrixXd> ldlt(eq.h);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return result;
  const Eigen::MatrixXd cov = ldlt.solve(Eigen::MatrixXd::Identity(np, np));

  result.u_px = u0_px + params[0];
  result.v_px = v0_px + params[1];
  result.flux_e = params[2];
  result.background_e = params[3];
  if (options.fit_sigma) result.sigma_px = params[4];
  result.covariance_px2 = cov.topLeftCorner(2, 2);
  result.flux_sigma_e = std::sqrt(std::max(0.0, cov(2, 2)));
  result.chi2 = eq.residuals.squaredNorm();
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
