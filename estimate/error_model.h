// SPDX-License-Identifier: MIT
// Time-correlated centroid errors.
//
// A detector's 2x2 covariance describes the pixel noise of one frame. The
// centroid error of a real sensor has a second part that is correlated over
// seconds: the residual of the clutter under the target as the target
// crosses it, the pixel response non-uniformity of the pixels it crosses,
// the PSF model's pixel-phase bias. Treated as white, ten thousand
// observations average it down by a factor 100 that does not exist, and the
// covariance comes out several times too small (measured on paper.yaml:
// state NEES 28 with 6 degrees of freedom).
//
// Model, per camera, on the whitened residuals z = S (predicted - observed),
// S the observation's square-root information (so both axes are in sigma
// units and errors that scale with the detector's sigma keep one model):
//   z_k = w_k + c_k,   w_k ~ N(0, white_variance) white,
//   c_k = phi_k c_{k-1} + eta_k,  phi_k = exp(-(t_k - t_{k-1}) / tau),
//   Var(c) = correlated_variance   (a first-order Gauss-Markov process,
// each whitened axis its own, independent). This is the error model of
// colored measurement noise in navigation filters; its covariance matrix
// Sigma has an O(N) square-root inverse: the innovations of the scalar
// Kalman filter of c, divided by their standard deviations, are white with
// unit variance (WhitenSequences). Generalized least squares with it gives
// both the efficient estimate and an honest covariance (J' Sigma^-1 J)^-1.
//
// The parameters come from the data: the sample autocovariance of the
// whitened residuals of a white-noise fit, binned in time lag, fitted with
// correlated_variance * exp(-lag / tau) over lags up to max_lag_s; the
// white variance is the lag-0 variance minus that (EstimateErrorModel).
// What the fit absorbs (errors that look like a trajectory change) is not
// in the residuals: the model is a lower bound on the real correlation,
// tighter the longer the window is compared with tau.
//
// Normal points (normal_point_s, as in satellite laser ranging): the model
// is fitted to, and applied on, each camera's whitened residuals summed
// over consecutive blocks of that length and divided by sqrt(count), not
// on single frames. A trajectory over minutes sees only the slow part of
// the errors; within a block the Jacobian is constant to first order, so
// the blocks keep its information. What they remove is the fast part a
// single time constant cannot describe: the PSF fit's pixel-phase error
// oscillates once per pixel the target crosses (~0.5 s on paper.yaml)
// and averages to zero over a crossing, but fitted per frame it looks like
// a 0.4 s Gauss-Markov process whose low-frequency power is 1.7x too high
// (measured against the truth: the variance of 20-50 s block means is the
// white one).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "estimate/observation.h"

namespace irtrack::estimate {

struct CameraErrorModel {
  double white_variance = 1.0;       // [sigma^2] of the whitened residual
  double correlated_variance = 0.0;  // [sigma^2] of the Gauss-Markov part
  double correlation_time_s = 1.0;   // [s] tau
  long long pairs = 0;               // residual pairs behind the estimate (0: not estimated)
};

struct ErrorModel {
  // One per camera (index as Observation::camera_index); empty = white, as
  // the detector's covariances say.
  std::vector<CameraErrorModel> cameras;
  // [s] the model holds for normal points of this length (0: per observation).
  double normal_point_s = 0.0;
  bool IsWhite() const { return cameras.empty(); }
};

struct ErrorModelOptions {
  double max_lag_s = 30.0;       // longest lag used, also at most max_lag_fraction of the span
  double max_lag_fraction = 0.25;
  double min_correlation_time_s = 0.2;
  double max_correlation_time_s = 300.0;
  double min_white_variance = 0.05;  // floor, so the whitening stays well posed
  int max_reml_iterations = 40;
  // [s] block length of the normal points the model is fitted on (0: each
  // observation): longer than a pixel crossing of the target, shorter than
  // the correlation of the clutter it crosses.
  double normal_point_s = 2.0;
};

// Normal points of a sequence of observations: per camera, consecutive
// observations less than block_s after the block's first one.
struct NormalPoints {
  std::vector<Observation> points;          // t_s the mean time, camera_index; nothing else used
  std::vector<std::vector<size_t>> members;  // the observations of each point
};
NormalPoints MakeNormalPoints(const std::vector<Observation>& observations, double block_s);

// Rows whitened per observation (2 per observation) to rows per normal point:
// each axis summed over the point's observations and divided by sqrt(count),
// so white unit-variance rows stay white with unit variance.
Eigen::MatrixXd CompressToNormalPoints(const NormalPoints& normal_points, const Eigen::Ref<const Eigen::MatrixXd>& rows);

// The model fitted to whitened residuals (one 2-vector per observation,
// z_i = S_i (predicted - observed)) of a white-noise fit.
ErrorModel EstimateErrorModel(const std::vector<Observation>& observations,
                              const std::vector<Eigen::Vector2d>& whitened_residuals, int num_cameras,
                              const ErrorModelOptions& options = {});

// Applies Sigma^-1/2 of the model to rows already whitened per observation:
// `rows` has 2 rows per observation (its whitened u and v), in the order of
// `observations`, and any number of columns (residuals, Jacobian columns);
// each camera's u rows and v rows form a sequence in time order. A white
// model leaves the rows as they are. `log_det_sigma`, when set, receives
// log det Sigma (0 for a white model).
void WhitenSequences(const ErrorModel& model, const std::vector<Observation>& observations,
                     Eigen::Ref<Eigen::MatrixXd> rows, double* log_det_sigma = nullptr);

// Sigma^-1/2 of the model on rows whitened per observation, as a new matrix:
// for a model of normal points (normal_point_s > 0, not white) the rows are
// first compressed to its normal points, so the result has 2 rows per point.
Eigen::MatrixXd ApplyErrorModel(const ErrorModel& model, const std::vector<Observation>& observations,
                                const Eigen::Ref<const Eigen::MatrixXd>& rows);

// Refines `start` by restricted maximum likelihood (REML): the parameters
// that maximize the likelihood of the residuals of the linearized fit
// after the fit's own parameters are integrated out,
//   -2 l = log det Sigma + r' W' (I - H) W r + log det (J' Sigma^-1 J),
// W = Sigma^-1/2, H the hat matrix of W J. Unlike the moment fit of
// EstimateErrorModel (and unlike plain maximum likelihood), it counts what
// the fitted trajectory absorbed of the correlated errors, which is most of
// their slow part. `jacobian` (2N x n) and `residuals` (2N) are whitened per
// observation, at the fit's solution; `prior_rows` (k x (n + 1)) are
// further rows [J | r] outside the error model (a prior on a parameter).
ErrorModel RefineErrorModelReml(const std::vector<Observation>& observations, const Eigen::MatrixXd& jacobian,
                                const Eigen::VectorXd& residuals, const Eigen::MatrixXd& prior_rows,
                                const ErrorModel& start, const ErrorModelOptions& options = {});

// "sigma_w^2 + sigma_c^2 exp(-lag/tau)" per camera, for logs and reports.
std::string DescribeErrorModel(const ErrorModel& model, const std::vector<std::string>& camera_ids);

}  // namespace irtrack::estimate
