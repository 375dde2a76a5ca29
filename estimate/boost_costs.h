// SPDX-License-Identifier: MIT
// The boost fit's cost functions (estimate/boost_estimator.h): the plume
// centroid's kinematics and their sensitivities, propagated once per
// evaluation point (BoostTrajectoryCache); the pixel and plume-axis
// residuals chained with them; the priors. Internal to the boost fit.
#pragma once

#include <ceres/ceres.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "core/error.h"
#include "core/statistics.h"
#include "estimate/boost_estimator.h"
#include "estimate/measurement_model.h"

namespace irtrack::estimate::boost_detail {

using BoostJet = ceres::Jet<double, kNumBoostParams>;

// Jets of the body's position (derivative slots 0-2) and velocity (3-5) at
// a cached point; the acceleration is a constant (it enters only through the
// light time). The first six slots of a Jet of any size N >= 6.
template <int N>
void SeedPositionVelocity(const BodyKinematics<double>& k, sim::Vector3<ceres::Jet<double, N>>* r,
                          sim::Vector3<ceres::Jet<double, N>>* v, sim::Vector3<ceres::Jet<double, N>>* a) {
  static_assert(N >= 6, "slots 0-5 are position and velocity");
  for (int i = 0; i < 3; ++i) {
    (*r)[i] = ceres::Jet<double, N>(k.position[i], i);
    (*v)[i] = ceres::Jet<double, N>(k.velocity[i], 3 + i);
    (*a)[i] = ceres::Jet<double, N>(k.acceleration[i]);
  }
}

// Plume-centroid kinematics at `times` (ascending) for scaled parameters p.
template <typename T>
bool PlumeKinematics(const BoostModelConfig& model, const BoostParameterization& parameterization, const T* p,
                     const std::vector<double>& times, const std::vector<PlumeSight>& shares,
                     std::vector<BodyKinematics<T>>* out, sim::Vector6<T>* burnout_state = nullptr) {
  const std::array<T, kNumBoostParams> phi = parameterization.Physical(p);
  const BoostFlight<T> flight(model, phi);
  if (!flight.Kinematics(times, out, burnout_state)) return false;
  for (size_t i = 0; i < out->size(); ++i) {
    (*out)[i].position = PlumeCentroid(model, phi, (*out)[i], shares[i]);
  }
  return true;
}

// Propagates once per evaluation point: plume centroid, velocity and
// acceleration at every observation, and d (centroid, velocity) / d p when
// Jacobians are wanted.
class BoostTrajectoryCache : public ceres::EvaluationCallback {
 public:
  using Sensitivity = Eigen::Matrix<double, 6, kNumBoostParams>;

  BoostTrajectoryCache(const BoostModelConfig* model, const BoostParameterization* parameterization,
                       std::vector<double> times, std::vector<PlumeSight> shares, const double* parameters)
      : model_(model), parameterization_(parameterization), times_(std::move(times)),
        shares_(std::move(shares)), parameters_(parameters), kinematics_(times_.size()),
        sensitivities_(times_.size()) {}

  void PrepareForEvaluation(bool evaluate_jacobians, bool /*new_evaluation_point*/) override {
    has_sensitivities_ = false;
    if (evaluate_jacobians) {
      BoostJet p[kNumBoostParams];
      for (int i = 0; i < kNumBoostParams; ++i) p[i] = BoostJet(parameters_[i], i);
      std::vector<BodyKinematics<BoostJet>> k;
      valid_ = PlumeKinematics(*model_, *parameterization_, p, times_, shares_, &k);
      if (!valid_) return;
      for (size_t i = 0; i < k.size(); ++i) {
        for (int r = 0; r < 3; ++r) {
          kinematics_[i].position[r] = k[i].position[r].a;
          kinematics_[i].velocity[r] = k[i].velocity[r].a;
          kinematics_[i].acceleration[r] = k[i].acceleration[r].a;
          sensitivities_[i].row(r) = k[i].position[r].v.transpose();
          sensitivities_[i].row(3 + r) = k[i].velocity[r].v.transpose();
        }
      }
      has_sensitivities_ = true;
    } else {
      std::vector<BodyKinematics<double>> k;
      valid_ = PlumeKinematics(*model_, *parameterization_, parameters_, times_, shares_, &k);
      if (valid_) kinematics_ = std::move(k);
    }
  }

  bool valid() const { return valid_; }
  bool has_sensitivities() const { return has_sensitivities_; }
  const BodyKinematics<double>& kinematics(size_t i) const { return kinematics_[i]; }
  const Sensitivity& sensitivity(size_t i) const { return sensitivities_[i]; }

 private:
  const BoostModelConfig* model_;
  const BoostParameterization* parameterization_;
  std::vector<double> times_;
  std::vector<PlumeSight> shares_;
  const double* parameters_;
  std::vector<BodyKinematics<double>> kinematics_;
  std::vector<Sensitivity> sensitivities_;
  bool valid_ = false;
  bool has_sensitivities_ = false;
};

// One observation: W (pixel(centroid kinematics) - observed), chained with
// the cache's sensitivities (d pixel / d (r, v) by autodiff). The
// acceleration enters only through the light-time step (~0.12 s): its
// sensitivity is left out of the Jacobian (relative error ~1e-4).
class BoostPixelResidual : public ceres::SizedCostFunction<2, kNumBoostParams> {
 public:
  BoostPixelResidual(const sim::SatelliteCamera* camera, const sim::LosOptions* los,
                     const BoostTrajectoryCache* cache, size_t index, const Observation& observation)
      : camera_(camera), los_(los), cache_(cache), index_(index), observation_(observation),
        whitening_(ResidualWhitening(observation)) {}

  bool Evaluate(double const* const* /*parameters*/, double* residuals, double** jacobians) const override {
    if (!cache_->valid()) return false;
    const BodyKinematics<double>& k = cache_->kinematics(index_);
    const bool want = jacobians != nullptr && jacobians[0] != nullptr;
    Eigen::Vector2d pixel;
    Eigen::Matrix<double, 2, 6> d_pixel;
    if (want) {
      using Jet6 = ceres::Jet<double, 6>;
      sim::Vector3<Jet6> r, v, a;
      SeedPositionVelocity(k, &r, &v, &a);
      Jet6 px[2];
      if (!PredictPixelFromKinematics(*camera_, observation_.t_s, r, v, a, *los_, px)) return false;
      for (int i = 0; i < 2; ++i) {
        pixel[i] = px[i].a;
        d_pixel.row(i) = px[i].v.transpose();
      }
    } else {
      double px[2];
      if (!PredictPixelFromKinematics(*camera_, observation_.t_s, k.position, k.velocity, k.acceleration, *los_,
                                      px)) {
        return false;
      }
      pixel = Eigen::Vector2d(px[0], px[1]);
    }
    const Eigen::Vector2d r = whitening_ * (pixel - observation_.pixel);
    residuals[0] = r[0];
    residuals[1] = r[1];
    if (want) {
      IRTRACK_CHECK(cache_->has_sensitivities()) << "Jacobian asked of a cache without sensitivities";
      Eigen::Map<Eigen::Matrix<double, 2, kNumBoostParams, Eigen::RowMajor>> j(jacobians[0]);
      j = whitening_ * d_pixel * cache_->sensitivity(index_);
    }
    return true;
  }

 private:
  const sim::SatelliteCamera* camera_;
  const sim::LosOptions* los_;
  const BoostTrajectoryCache* cache_;
  size_t index_;
  Observation observation_;
  Eigen::Matrix2d whitening_;
};

// An observation whose plume axis the fit uses: a plume model fit's axis
// during boost (share 1: the tail's plume fades into the body's glow).
inline bool HasBoostAxis(const Observation& o, const PlumeSight& sight) {
  return o.plume_axis_px.squaredNorm() > 0.0 && sight.share >= 1.0;
}

// One plume axis: (axis(kinematics) - observed) / sigma, the model's axis
// the image of one e-folding length L = offset_eff / lbar of the plume
// along -velocity from the centroid (the projection is linear over the
// ~2 px), offset_eff the sight's shortened offset (PlumeCentroid) and lbar
// the mean of the detector's exponential profile cut at K lengths.
class BoostAxisResidual : public ceres::SizedCostFunction<2, kNumBoostParams> {
 public:
  BoostAxisResidual(const sim::SatelliteCamera* camera, const sim::LosOptions* los, const BoostTrajectoryCache* cache,
                    const BoostModelConfig* model, const BoostParameterization* parameterization, size_t index,
                    const Observation& observation, const PlumeSight& sight, double lbar, double sigma_px)
      : camera_(camera), los_(los), cache_(cache), model_(model), parameterization_(parameterization), index_(index),
        observation_(observation), sight_(sight), lbar_(lbar), inv_sigma_(1.0 / sigma_px) {}

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    if (!cache_->valid()) return false;
    const BodyKinematics<double>& k = cache_->kinematics(index_);
    const std::array<double, kNumBoostParams> phi = parameterization_->Physical(parameters[0]);
    const double h = sim::EllipsoidHeightApprox(k.position);
    const double offset =
        phi[kPlumeOffset] + phi[kPlumeOffsetSlope] * (h - model_->plume_reference_height_m) / 1000.0;
    const double den = 1.0 + phi[kPlumeShortening] * sight_.depth;
    if (!(den > 0.0)) return false;
    const double length = offset / den / lbar_;
    using Jet7 = ceres::Jet<double, 7>;
    sim::Vector3<Jet7> r, v, a;
    SeedPositionVelocity(k, &r, &v, &a);
    const Jet7 l(length, 6);
    const sim::Vector3<Jet7> tail = r - (l / v.norm()) * v;
    Jet7 pc[2], pt[2];
    if (!PredictPixelFromKinematics(*camera_, observation_.t_s, r, v, a, *los_, pc) ||
        !PredictPixelFromKinematics(*camera_, observation_.t_s, tail, v, a, *los_, pt)) {
      return false;
    }
    Eigen::Matrix<double, 2, 7> d;
    for (int i = 0; i < 2; ++i) {
      const Jet7 axis = pt[i] - pc[i];
      residuals[i] = (axis.a - observation_.plume_axis_px[i]) * inv_sigma_;
      d.row(i) = axis.v.transpose() * inv_sigma_;
    }
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      IRTRACK_CHECK(cache_->has_sensitivities()) << "Jacobian asked of a cache without sensitivities";
      Eigen::Map<Eigen::Matrix<double, 2, kNumBoostParams, Eigen::RowMajor>> j(jacobians[0]);
      j = d.leftCols<6>() * cache_->sensitivity(index_);
      // The length's own parameters (the slope's height taken as fixed).
      const Eigen::Vector2d dl = d.col(6);
      const BoostVector& scale = parameterization_->scale;
      j.col(kPlumeOffset) += dl * (scale[kPlumeOffset] / (den * lbar_));
      j.col(kPlumeOffsetSlope) +=
          dl * (scale[kPlumeOffsetSlope] * (h - model_->plume_reference_height_m) / 1000.0 / (den * lbar_));
      j.col(kPlumeShortening) += dl * (-scale[kPlumeShortening] * offset * sight_.depth / (den * den * lbar_));
    }
    return true;
  }

 private:
  const sim::SatelliteCamera* camera_;
  const sim::LosOptions* los_;
  const BoostTrajectoryCache* cache_;
  const BoostModelConfig* model_;
  const BoostParameterization* parameterization_;
  size_t index_;
  Observation observation_;
  PlumeSight sight_;
  double lbar_;
  double inv_sigma_;
};

// The integrated autocorrelation time [samples] of a residual sequence,
// 1 + 2 sum_k rho_k summed up to the first lag whose autocorrelation is not
// positive (rho_k = sum x_i x_(i+k) / sum x_i^2, the mean kept: a bias is a
// correlated error too); 1 for fewer than 4 samples.
inline double IntegratedCorrelationTime(const std::vector<double>& x) {
  const size_t n = x.size();
  if (n < 4) return 1.0;
  double c0 = 0.0;
  for (const double v : x) c0 += v * v;
  if (!(c0 > 0.0)) return 1.0;
  double tau = 1.0;
  for (size_t k = 1; k < n / 2; ++k) {
    double c = 0.0;
    for (size_t i = 0; i + k < n; ++i) c += x[i] * x[i + k];
    const double rho = c / c0;
    if (!(rho > 0.0)) break;
    tau += 2.0 * rho;
  }
  return tau;
}

// The mean of an exponential profile cut at K e-foldings, in e-foldings.
inline double TruncatedExponentialMean(double k) { return (1.0 - (k + 1.0) * std::exp(-k)) / (1.0 - std::exp(-k)); }

// Each camera's plume-axis sigma [px]: the robust spread of consecutive
// differences of its boost axes over sqrt 2 (their noise; the axis changes
// by far less from one frame to the next), at least min_sigma_px; 0 for a
// camera with fewer than 10 axes.
inline std::vector<double> AxisSigmas(const std::vector<Observation>& observations, const std::vector<PlumeSight>& sights,
                               size_t num_cameras, double min_sigma_px) {
  std::vector<double> out(num_cameras, 0.0);
  for (size_t c = 0; c < num_cameras; ++c) {
    std::vector<double> diffs;
    const Observation* previous = nullptr;
    for (size_t i = 0; i < observations.size(); ++i) {
      const Observation& o = observations[i];
      if (o.camera_index != static_cast<int>(c) || !HasBoostAxis(o, sights[i])) continue;
      if (previous != nullptr) {
        diffs.push_back(std::abs(o.plume_axis_px.x() - previous->plume_axis_px.x()));
        diffs.push_back(std::abs(o.plume_axis_px.y() - previous->plume_axis_px.y()));
      }
      previous = &o;
    }
    if (diffs.size() < 20) continue;
    out[c] = std::max(min_sigma_px, 1.4826 * UpperMedian(diffs) / std::sqrt(2.0));
  }
  return out;
}

// The lift-off acceleration's prior, (ve / (t_m - t0) - mean) / sigma.
struct InitialAccelPrior {
  const BoostParameterization* parameterization;
  double mean, sigma;
  template <typename T>
  bool operator()(const T* p, T* residual) const {
    const std::array<T, kNumBoostParams> phi = parameterization->Physical(p);
    const T depletion = phi[kDepletionTime] - phi[kLaunchTime];
    if (!(ScalarPart(depletion) > 0.0)) return false;
    residual[0] = (phi[kExhaustVelocity] / depletion - T(mean)) / T(sigma);
    return true;
  }
};

// The priors: (phi_i - mean_i) / sigma_i (0 where there is none).
class BoostPriorResidual : public ceres::SizedCostFunction<kNumBoostParams, kNumBoostParams> {
 public:
  BoostPriorResidual(const BoostPriors& priors, const BoostParameterization& parameterization)
      : priors_(priors), parameterization_(parameterization) {}

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const double* p = parameters[0];
    for (int i = 0; i < kNumBoostParams; ++i) {
      const double sigma = priors_.sigma[i];
      const double phi = parameterization_.reference[i] + parameterization_.scale[i] * p[i];
      residuals[i] = sigma > 0.0 ? (phi - priors_.mean[i]) / sigma : 0.0;
    }
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, kNumBoostParams, kNumBoostParams, Eigen::RowMajor>> j(jacobians[0]);
      j.setZero();
      for (int i = 0; i < kNumBoostParams; ++i) {
        if (priors_.sigma[i] > 0.0) j(i, i) = parameterization_.scale[i] / priors_.sigma[i];
      }
    }
    return true;
  }

 private:
  BoostPriors priors_;
  BoostParameterization parameterization_;
};

// Adds the lift-off acceleration's prior (when it has one) to a problem.
inline void AddInitialAccelPrior(ceres::Problem* problem, const BoostPriors& priors,
                          const BoostParameterization* parameterization, double* p) {
  if (!(priors.initial_accel_sigma_mps2 > 0.0)) return;
  problem->AddResidualBlock(new ceres::AutoDiffCostFunction<InitialAccelPrior, 1, kNumBoostParams>(
                                new InitialAccelPrior{parameterization, priors.initial_accel_mean_mps2,
                                                      priors.initial_accel_sigma_mps2}),
                            nullptr, p);
}

// Its whitened Jacobian row at p (zero without the prior).
inline Eigen::Matrix<double, 1, kNumBoostParams> InitialAccelPriorRow(const BoostPriors& priors,
                                                               const BoostParameterization* parameterization,
                                                               const double* p) {
  Eigen::Matrix<double, 1, kNumBoostParams> row = Eigen::Matrix<double, 1, kNumBoostParams>::Zero();
  if (!(priors.initial_accel_sigma_mps2 > 0.0)) return row;
  BoostJet pj[kNumBoostParams];
  for (int i = 0; i < kNumBoostParams; ++i) pj[i] = BoostJet(p[i], i);
  BoostJet r;
  if (InitialAccelPrior{parameterization, priors.initial_accel_mean_mps2, priors.initial_accel_sigma_mps2}(pj, &r)) {
    row = r.v.transpose();
  }
  return row;
}

}  // namespace irtrack::estimate::boost_detail
