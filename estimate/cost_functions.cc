// SPDX-License-Identifier: MIT
#include "estimate/cost_functions.h"

#include <cmath>

#include "core/error.h"

namespace irtrack::estimate {

void TrajectoryCache::PrepareForEvaluation(bool evaluate_jacobians, bool new_evaluation_point) {
  if (!new_evaluation_point && IsAt(parameters_, log_drag_factor_) &&
      (!evaluate_jacobians || has_sensitivities_)) {
    return;
  }
  const double epoch = model_->epoch_s;
  for (int i = 0; i < 6; ++i) cached_parameters_[i] = parameters_[i];
  cached_parameters_[6] = *log_drag_factor_;
  if (evaluate_jacobians) {
    using Jet = ceres::Jet<double, kNumParameters>;
    Jet p[6];
    for (int i = 0; i < 6; ++i) p[i] = Jet(parameters_[i], i);
    const Jet drag_factor = exp(Jet(*log_drag_factor_, 6));
    const sim::Vector6<Jet> x0 = parameterization_->State(p);
    const std::vector<sim::Vector6<Jet>> xs =
        sim::PropagateToTimes(model_->dynamics, epoch, x0, times_, drag_factor);
    for (size_t k = 0; k < xs.size(); ++k) {
      for (int i = 0; i < 6; ++i) {
        states_[k][i] = xs[k][i].a;
        sensitivities_[k].row(i) = xs[k][i].v.transpose();
      }
    }
    has_sensitivities_ = true;
  } else {
    const sim::Vector6<double> x0 = parameterization_->State(parameters_);
    const std::vector<sim::Vector6<double>> xs =
        sim::PropagateToTimes(model_->dynamics, epoch, x0, times_, std::exp(*log_drag_factor_));
    for (size_t k = 0; k < xs.size(); ++k) states_[k] = xs[k];
    has_sensitivities_ = false;
  }
}

bool PixelResidual::Evaluate(double const* const* parameters, double* residuals,
                             double** jacobians) const {
  // Ceres writes the evaluation point into the parameter block before
  // PrepareForEvaluation; a mismatch would mean stale states: a bug.
  IRTRACK_CHECK(cache_->IsAt(parameters[0], parameters[1])) << "trajectory cache is not at the evaluation point";
  const sim::SatelliteCamera& camera = model_->cameras[static_cast<size_t>(observation_.camera_index)];
  const sim::Vector6<double>& x = cache_->state(index_);
  const double drag_factor = std::exp(parameters[1][0]);
  const bool want_jacobian =
      jacobians != nullptr && (jacobians[0] != nullptr || jacobians[1] != nullptr);
  if (!want_jacobian) {
    double pixel[2];
    if (!PredictPixel(camera, observation_.t_s, x, model_->dynamics, model_->los, pixel, drag_factor)) {
      return false;
    }
    const Eigen::Vector2d r = sqrt_information_ * (Eigen::Vector2d(pixel[0], pixel[1]) - observation_.pixel);
    residuals[0] = r[0];
    residuals[1] = r[1];
    return true;
  }
  IRTRACK_CHECK(cache_->has_sensitivities()) << "Jacobian asked for before the cache computed them";
  // d pixel / d (x(t_i), q): the state enters directly, q through the
  // acceleration of the light-time step.
  using Jet = ceres::Jet<double, 7>;
  sim::Vector6<Jet> xj;
  for (int i = 0; i < 6; ++i) xj[i] = Jet(x[i], i);
  const Jet drag_factor_jet = exp(Jet(parameters[1][0], 6));
  Jet pixel[2];
  if (!PredictPixel(camera, observation_.t_s, xj, model_->dynamics, model_->los, pixel, drag_factor_jet)) {
    return false;
  }
  Eigen::Matrix<double, 2, 7> d_pixel;  // columns: x(t_i) (6), q (1)
  d_pixel.row(0) = pixel[0].v.transpose();
  d_pixel.row(1) = pixel[1].v.transpose();
  const Eigen::Vector2d r =
      sqrt_information_ * (Eigen::Vector2d(pixel[0].a, pixel[1].a) - observation_.pixel);
  residuals[0] = r[0];
  residuals[1] = r[1];
  // Chain rule: d pixel / d (p, q) = d pixel / d x * d x / d (p, q) + [0 | d pixel / d q].
  Eigen::Matrix<double, 2, 7> j = d_pixel.leftCols<6>() * cache_->sensitivity(index_);
  j.col(6) += d_pixel.col(6);
  j = sqrt_information_ * j;
  if (jacobians[0] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 2, 6, Eigen::RowMajor>> jacobian(jacobians[0]);
    jacobian = j.leftCols<6>();
  }
  if (jacobians[1] != nullptr) {
    jacobians[1][0] = j(0, 6);
    jacobians[1][1] = j(1, 6);
  }
  return true;
}

}  // namespace irtrack::estimate
