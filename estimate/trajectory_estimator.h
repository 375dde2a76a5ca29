// SPDX-License-Identifier: MIT
// Batch estimation of the ballistic state at the epoch from the detections
// of two (or more) cameras: Ceres Levenberg-Marquardt on the whitened pixel
// residuals of the apparent projection (estimate/cost_functions.h), with a
// Huber loss in sigma units for stray detections, started from the
// triangulation of estimate/initial_guess.h, and the state covariance from
// ceres::Covariance (dense SVD, so a near-singular geometry, such as the
// poorly observed depth of a 4 deg baseline, is reported through its
// condition number instead of failing).
//
// The paper's baseline (EstimatePaperMethod): the same model and solver, fed
// with the detections rounded to integer pixels and smoothed per image axis
// by a least-squares polynomial in time, unweighted (1 px^2 per axis); its
// covariance is sigma^2 (J^T J)^-1 with sigma^2 from the residuals, which
// ignores the correlation the smoothing introduces (it is optimistic).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "estimate/cost_functions.h"
#include "estimate/error_model.h"
#include "estimate/initial_guess.h"
#include "estimate/observation.h"

namespace irtrack::estimate {

struct EstimateOptions {
  double robust_loss_sigma = 3.0;   // Huber threshold [sigma]; <= 0: plain least squares
  // Estimate q = ln(beta_model / beta) with a Gaussian prior of this sigma
  // (0: q held at 0, the drag model taken as exact). Only with drag on.
  double drag_log_sigma = 0.0;
  int max_iterations = 100;
  // Ceres' stopping rules. A relative cost change of 1e-10 is ~1e-6 in chi^2
  // for 10^4 observations: far below statistical meaning.
  double function_tolerance = 1e-10;
  double gradient_tolerance = 1e-12;
  double parameter_tolerance = 1e-10;
  int min_observations_per_camera = 10;
  double min_reciprocal_condition = 1e-14;  // below: degenerate geometry
  int num_threads = 1;
  InitialGuessOptions initial;
  // The centroid errors' time correlation (estimate/error_model.h): white
  // takes the detector's covariances as they are; gauss_markov fits a
  // white + Gauss-Markov model per camera and motion axis to the residuals of the white fit
  // and refines the state by generalized least squares with it, so that the
  // covariance counts correlated errors once, not once per frame.
  enum class ErrorModelKind { kWhite, kGaussMarkov };
  ErrorModelKind error_model = ErrorModelKind::kWhite;
  ErrorModelOptions error_model_options;
  int max_gls_iterations = 10;

  void Validate() const;
};

struct EstimateSummary {
  bool converged = false;
  int iterations = 0;
  int num_observations = 0;
  std::vector<int> observations_per_camera;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  double rms_residual_px = 0.0;     // per image axis, sqrt(sum(du^2 + dv^2) / 2N)
  double rms_normalized = 0.0;      // whitened residuals, per axis (1 if the sigmas are honest)
  double reciprocal_condition = 0.0;  // of the Fisher information (scaled parameters)
  int gls_iterations = 0;           // Gauss-Newton steps with the correlated error model
  // The whitened residuals' robust spread when it made the fit widen its
  // Huber threshold (1: it did not), and the iterations before that.
  double robust_scale = 1.0;
  int extra_iterations = 0;
  double solve_time_s = 0.0;
  std::string message;              // Ceres' termination message
  std::string failure;              // empty when usable

  bool IsUsable() const { return failure.empty(); }
  std::string BriefReport() const;
};

using Matrix7d = Eigen::Matrix<double, 7, 7>;

struct TrajectoryEstimate {
  std::string method;  // "subpixel" or "paper"
  double epoch_s = 0.0;
  sim::Vector6<double> state = sim::Vector6<double>::Zero();           // ECEF [m, m/s]
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();  // of the state
  // ln of the drag factor (drag = exp(q) x the model's) and the joint
  // covariance of (state, q); q's row and column are zero when q is not
  // estimated.
  double log_drag_factor = 0.0;
  Matrix7d full_covariance = Matrix7d::Zero();
  // The covariance the white-noise model alone would give (equal to
  // full_covariance when the error model is white), for comparison.
  Matrix7d white_covariance = Matrix7d::Zero();
  // What the errors of the cameras' pose add (estimate/consider.h); already
  // included in covariance and full_covariance. Zero when the pose is exact.
  Matrix7d consider_covariance = Matrix7d::Zero();
  ErrorModel error_model;  // as used by the fit (white: empty)
  EstimateSummary summary;
  std::vector<Observation> observations;  // as fitted (the paper method: smoothed pixels)
  std::vector<Eigen::Vector2d> residuals_px;  // predicted - observed, per observation
};

// Fits the state at model.epoch_s. Never throws for a numerical outcome:
// too few observations, one camera blind, no convergence or a degenerate
// geometry are a summary with `failure` set. `initial` overrides the
// triangulation start (tests).
TrajectoryEstimate EstimateTrajectory(const std::vector<Observation>& observations,
                                      const ProblemModel& model, const EstimateOptions& options,
                                      const sim::Vector6<double>* initial = nullptr);

struct PaperMethodOptions {
  int polynomial_degree = 3;  // of u(t) and v(t) per camera
};

TrajectoryEstimate EstimatePaperMethod(const std::vector<Observation>& observations,
                                       const ProblemModel& model, const EstimateOptions& options,
                                       const PaperMethodOptions& paper,
                                       const sim::Vector6<double>* initial = nullptr);

// The whitened Jacobian (2N x 7: scaled state, then q) of the observations
// at a given epoch state and q; used for the geometry check and for the
// Cramer-Rao bound. `states`, when set, gets the propagated ECEF state at
// each observation's time (the same propagation).
Eigen::MatrixXd WhitenedJacobian(const std::vector<Observation>& observations,
                                 const ProblemModel& model, const sim::Vector6<double>& state,
                                 double log_drag_factor, const StateParameterization& parameterization,
                                 std::vector<sim::Vector6<double>>* states = nullptr);

// The Cramer-Rao bound of (state [m, m/s], q) at `state` and q = 0 (the
// truth, in evaluation): the inverse Fisher information of the same
// residuals, plus the prior on q when drag_log_sigma > 0 (else q is known
// and its row and column are zero).
// With `error_model`, the bound of that (correlated) error model instead of
// the white one.
Matrix7d CramerRaoBound(const std::vector<Observation>& observations, const ProblemModel& model,
                        const sim::Vector6<double>& state, double drag_log_sigma,
                        const ErrorModel* error_model = nullptr);

}  // namespace irtrack::estimate
