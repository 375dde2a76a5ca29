// SPDX-License-Identifier: MIT
// Cost functions of the batch fit.
//
// Parameters: one block p of 6 numbers, the ECEF state at the epoch scaled
// to O(1):  x0 = reference + diag(scale) p  (scale: position [m], velocity
// [m/s] per unit of p; see StateParameterization).
// Residual of an observation: sqrt_information * (predicted - observed)
// pixel, dimensionless ("sigmas"), so a robust loss's scale is in sigmas.
//
// TrajectoryCache (a ceres::EvaluationCallback) propagates the epoch state
// once per evaluation point to every observation time, with the 6x6
// sensitivity d x(t_i) / d p when Jacobians are wanted (autodiff: the
// propagator run on ceres::Jet<double, 6>). PixelResidual then only chains
// d pixel / d x(t_i) (autodiff of PredictPixel) with that sensitivity, so the
// cost of a Jacobian evaluation is one propagation, not one per observation.
// DirectPixelResidual propagates on its own: the reference implementation
// that tests compare the fast path with (and ceres::GradientChecker checks).
#pragma once

#include <ceres/ceres.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <memory>
#include <vector>

#include "estimate/measurement_model.h"
#include "estimate/observation.h"

namespace irtrack::estimate {

// x0 = reference + diag(scale) p.
struct StateParameterization {
  sim::Vector6<double> reference = sim::Vector6<double>::Zero();  // [m, m/s]
  sim::Vector6<double> scale = (sim::Vector6<double>() << 1e3, 1e3, 1e3, 1.0, 1.0, 1.0).finished();

  template <typename T>
  sim::Vector6<T> State(const T* p) const {
    sim::Vector6<T> x;
    for (int i = 0; i < 6; ++i) x[i] = T(reference[i]) + T(scale[i]) * p[i];
    return x;
  }
  sim::Vector6<double> Parameters(const sim::Vector6<double>& state) const {
    return (state - reference).cwiseQuotient(scale);
  }
};

// Upper-triangular W with W^T W = covariance^-1.
Eigen::Matrix2d SqrtInformation(const Eigen::Matrix2d& covariance);

struct ProblemModel {
  std::vector<sim::SatelliteCamera> cameras;
  sim::BallisticModel dynamics;
  sim::LosOptions los;
  double epoch_s = 0.0;
};

class TrajectoryCache : public ceres::EvaluationCallback {
 public:
  TrajectoryCache(const ProblemModel* model, const StateParameterization* parameterization,
                  std::vector<double> times, const double* parameters)
      : model_(model), parameterization_(parameterization), times_(std::move(times)),
        parameters_(parameters), states_(times_.size()), sensitivities_(times_.size()) {}

  void PrepareForEvaluation(bool evaluate_jacobians, bool new_evaluation_point) override;

  const sim::Vector6<double>& state(size_t i) const { return states_[i]; }
  const Eigen::Matrix<double, 6, 6>& sensitivity(size_t i) const { return sensitivities_[i]; }
  bool has_sensitivities() const { return has_sensitivities_; }
  // Whether the cache was computed at exactly these parameter values.
  bool IsAt(const double* parameters) const {
    for (int i = 0; i < 6; ++i) {
      if (parameters[i] != cached_parameters_[i]) return false;
    }
    return true;
  }

 private:
  const ProblemModel* model_;
  const StateParameterization* parameterization_;
  std::vector<double> times_;
  const double* parameters_;  // the solver's parameter block (6)
  std::vector<sim::Vector6<double>> states_;
  std::vector<Eigen::Matrix<double, 6, 6>> sensitivities_;
  bool has_sensitivities_ = false;
  double cached_parameters_[6] = {0, 0, 0, 0, 0, 0};
};

class PixelResidual : public ceres::SizedCostFunction<2, 6> {
 public:
  PixelResidual(const ProblemModel* model, const TrajectoryCache* cache, size_t time_index,
                const Observation& observation)
      : model_(model), cache_(cache), index_(time_index), observation_(observation),
        sqrt_information_(SqrtInformation(observation.covariance)) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  const ProblemModel* model_;
  const TrajectoryCache* cache_;
  size_t index_;
  Observation observation_;
  Eigen::Matrix2d sqrt_information_;
};

// One observation, propagating from the epoch by itself (slow; for tests).
class DirectPixelResidual {
 public:
  DirectPixelResidual(const ProblemModel* model, const StateParameterization* parameterization,
                      const Observation& observation)
      : model_(model), parameterization_(parameterization), observation_(observation),
        sqrt_information_(SqrtInformation(observation.covariance)) {}

  template <typename T>
  bool operator()(const T* const p, T* residuals) const {
    const sim::Vector6<T> x0 = parameterization_->State(p);
    const sim::Vector6<T> x =
        sim::PropagateTo(model_->dynamics, model_->epoch_s, x0, observation_.t_s);
    T pixel[2];
    if (!PredictPixel(model_->cameras[static_cast<size_t>(observation_.camera_index)],
                      observation_.t_s, x, model_->dynamics, model_->los, pixel)) {
      return false;
    }
    Eigen::Matrix<T, 2, 1> r(pixel[0] - T(observation_.pixel.x()), pixel[1] - T(observation_.pixel.y()));
    r = sqrt_information_.cast<T>() * r;
    residuals[0] = r[0];
    residuals[1] = r[1];
    return true;
  }

  static ceres::CostFunction* Create(const ProblemModel* model,
                                     const StateParameterization* parameterization,
                                     const Observation& observation) {
    return new ceres::AutoDiffCostFunction<DirectPixelResidual, 2, 6>(
        new DirectPixelResidual(model, parameterization, observation));
  }

 private:
  const ProblemModel* model_;
  const StateParameterization* parameterization_;
  Observation observation_;
  Eigen::Matrix2d sqrt_information_;
};

}  // namespace irtrack::estimate
