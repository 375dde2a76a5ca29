// SPDX-License-Identifier: MIT
// Cost functions of the batch fit.
//
// Parameter blocks:
//   p (6): the ECEF state at the epoch scaled to O(1),
//          x0 = reference + diag(scale) p  (scale: 1 km, 1 m/s; see
//          StateParameterization);
//   q (1): the logarithm of the drag factor, drag = exp(q) x the model's
//          drag (q = ln(beta_model / beta_true)); held at 0 unless the
//          ballistic coefficient is estimated.
// Residual of an observation: ResidualWhitening * (predicted - observed)
// pixel (along and across the image motion), dimensionless ("sigmas"), so a robust loss's scale is in sigmas.
//
// TrajectoryCache (a ceres::EvaluationCallback) propagates the epoch state
// once per evaluation point to every observation time, with the 6x7
// sensitivity d x(t_i) / d (p, q) when Jacobians are wanted (autodiff: the
// propagator run on ceres::Jet<double, 7>). PixelResidual then only chains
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

struct ProblemModel {
  std::vector<sim::SatelliteCamera> cameras;
  sim::BallisticModel dynamics;
  sim::LosOptions los;
  double epoch_s = 0.0;
};

inline constexpr int kNumParameters = 7;  // p (6) and q (1)
using Sensitivity = Eigen::Matrix<double, 6, kNumParameters>;

class TrajectoryCache : public ceres::EvaluationCallback {
 public:
  // `parameters` (6) and `log_drag_factor` (1) are the solver's blocks.
  TrajectoryCache(const ProblemModel* model, const StateParameterization* parameterization,
                  std::vector<double> times, const double* parameters, const double* log_drag_factor)
      : model_(model), parameterization_(parameterization), times_(std::move(times)),
        parameters_(parameters), log_drag_factor_(log_drag_factor), states_(times_.size()),
        sensitivities_(times_.size()) {}

  void PrepareForEvaluation(bool evaluate_jacobians, bool new_evaluation_point) override;

  const sim::Vector6<double>& state(size_t i) const { return states_[i]; }
  const Sensitivity& sensitivity(size_t i) const { return sensitivities_[i]; }
  bool has_sensitivities() const { return has_sensitivities_; }
  // Whether the cache was computed at exactly these parameter values.
  bool IsAt(const double* parameters, const double* log_drag_factor) const {
    for (int i = 0; i < 6; ++i) {
      if (parameters[i] != cached_parameters_[i]) return false;
    }
    return *log_drag_factor == cached_parameters_[6];
  }

 private:
  const ProblemModel* model_;
  const StateParameterization* parameterization_;
  std::vector<double> times_;
  const double* parameters_;       // the solver's state block (6)
  const double* log_drag_factor_;  // the solver's drag block (1)
  std::vector<sim::Vector6<double>> states_;
  std::vector<Sensitivity> sensitivities_;
  bool has_sensitivities_ = false;
  double cached_parameters_[kNumParameters] = {0, 0, 0, 0, 0, 0, 0};
};

class PixelResidual : public ceres::SizedCostFunction<2, 6, 1> {
 public:
  PixelResidual(const ProblemModel* model, const TrajectoryCache* cache, size_t time_index,
                const Observation& observation)
      : model_(model), cache_(cache), index_(time_index), observation_(observation),
        sqrt_information_(ResidualWhitening(observation)) {}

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
        sqrt_information_(ResidualWhitening(observation)) {}

  template <typename T>
  bool operator()(const T* const p, const T* const q, T* residuals) const {
    using std::exp;
    const sim::Vector6<T> x0 = parameterization_->State(p);
    const T drag_factor = exp(q[0]);
    const sim::Vector6<T> x =
        sim::PropagateTo(model_->dynamics, model_->epoch_s, x0, observation_.t_s, drag_factor);
    T pixel[2];
    if (!PredictPixel(model_->cameras[static_cast<size_t>(observation_.camera_index)],
                      observation_.t_s, x, model_->dynamics, model_->los, pixel, drag_factor)) {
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
    return new ceres::AutoDiffCostFunction<DirectPixelResidual, 2, 6, 1>(
        new DirectPixelResidual(model, parameterization, observation));
  }

 private:
  const ProblemModel* model_;
  const StateParameterization* parameterization_;
  Observation observation_;
  Eigen::Matrix2d sqrt_information_;
};

// Gaussian prior on the log drag factor: q / sigma.
class DragPriorResidual : public ceres::SizedCostFunction<1, 1> {
 public:
  explicit DragPriorResidual(double sigma) : inverse_sigma_(1.0 / sigma) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    residuals[0] = parameters[0][0] * inverse_sigma_;
    if (jacobians != nullptr && jacobians[0] != nullptr) jacobians[0][0] = inverse_sigma_;
    return true;
  }

 private:
  double inverse_sigma_;
};

}  // namespace irtrack::estimate
