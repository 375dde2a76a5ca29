// SPDX-License-Identifier: MIT
#include "estimate/cost_functions.h"

#include "core/error.h"

namespace irtrack::estimate {

Eigen::Matrix2d SqrtInformation(const Eigen::Matrix2d& covariance) {
  // covariance = L L^T  =>  covariance^-1 = L^-T L^-1, W = L^-1.
  const Eigen::LLT<Eigen::Matrix2d> llt(covariance);
  IRTRACK_CHECK(llt.info() == Eigen::Success) << "pixel covariance is not positive definite";
  const Eigen::Matrix2d l = llt.matrixL();
  return l.inverse();
}

void TrajectoryCache::PrepareForEvaluation(bool evaluate_jacobians, bool new_evaluation_point) {
  if (!new_evaluation_point && IsAt(parameters_) && (!evaluate_jacobians || has_sensitivities_)) {
    return;
  }
  const double epoch = model_->epoch_s;
  for (int i = 0; i < 6; ++i) cached_parameters_[i] = parameters_[i];
  if (evaluate_jacobians) {
    using Jet = ceres::Jet<double, 6>;
    Jet p[6];
    for (int i = 0; i < 6; ++i) p[i] = Jet(parameters_[i], i);
    const sim::Vector6<Jet> x0 = parameterization_->State(p);
    const std::vector<sim::Vector6<Jet>> xs = sim::PropagateToTimes(model_->dynamics, epoch, x0, times_);
    for (size_t k = 0; k < xs.size(); ++k) {
      for (int i = 0; i < 6; ++i) {
        states_[k][i] = xs[k][i].a;
        sensitivities_[k].row(i) = xs[k][i].v.transpose();
      }
    }
    has_sensitivities_ = true;
  } else {
    const sim::Vector6<double> x0 = parameterization_->State(parameters_);
    const std::vector<sim::Vector6<double>> xs = sim::PropagateToTimes(model_->dynamics, epoch, x0, times_);
    for (size_t k = 0; k < xs.size(); ++k) states_[k] = xs[k];
    has_sensitivities_ = false;
  }
}

bool PixelResidual::Evaluate(double const* const* parameters, double* residuals,
                             double** jacobians) const {
  // Ceres writes the evaluation point into the parameter block before
  // PrepareForEvaluation; a mismatch would mean stale states: a bug.
  IRTRACK_CHECK(cache_->IsAt(parameters[0])) << "trajectory cache is not at the evaluation point";
  const sim::SatelliteCamera& camera = model_->cameras[static_cast<size_t>(observation_.camera_index)];
  const sim::Vector6<double>& x = cache_->state(index_);
  if (jacobians == nullptr || jacobians[0] == nullptr) {
    double pixel[2];
    if (!PredictPixel(camera, observation_.t_s, x, model_->dynamics, model_->los, pixel)) return false;
    const Eigen::Vector2d r = sqrt_information_ * (Eigen::Vector2d(pixel[0], pixel[1]) - observation_.pixel);
    residuals[0] = r[0];
    residuals[1] = r[1];
    return true;
  }
  IRTRACK_CHECK(cache_->has_sensitivities()) << "Jacobian asked for before the cache computed them";
  using Jet = ceres::Jet<double, 6>;
  sim::Vector6<Jet> xj;
  for (int i = 0; i < 6; ++i) xj[i] = Jet(x[i], i);
  Jet pixel[2];
  if (!PredictPixel(camera, observation_.t_s, xj, model_->dynamics, model_->los, pixel)) return false;
  Eigen::Matrix<double, 2, 6> d_pixel_d_state;
  d_pixel_d_state.row(0) = pixel[0].v.transpose();
  d_pixel_d_state.row(1) = pixel[1].v.transpose();
  const Eigen::Vector2d r =
      sqrt_information_ * (Eigen::Vector2d(pixel[0].a, pixel[1].a) - observation_.pixel);
  residuals[0] = r[0];
  residuals[1] = r[1];
  const Eigen::Matrix<double, 2, 6> j = sqrt_information_ * d_pixel_d_state * cache_->sensitivity(index_);
  Eigen::Map<Eigen::Matrix<double, 2, 6, Eigen::RowMajor>> jacobian(jacobians[0]);
  jacobian = j;
  return true;
}

}  // namespace irtrack::estimate
