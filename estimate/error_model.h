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
// Model, per camera and per axis, on the whitened residuals
// z = R S (predicted - observed), S the observation's square-root
// information and R the turn to the axes along and across the target's
// image motion (ResidualWhitening, estimate/observation.h), so both axes
// are in sigma units and errors that scale with the detector's sigma keep
// one model:
//   z_k = w_k + c_k,   w_k ~ N(0, white_variance) white,
//   c_k = phi_k c_{k-1} + eta_k,  phi_k = exp(-(t_k - t_{k-1}) / tau),
//   Var(c) = correlated_variance   (a first-order Gauss-Markov process,
// each axis its own parameters, the axes independent). This is the error
// model of colored measurement noise in navigation filters; its covariance
// matrix Sigma has an O(N) square-root inverse: the innovations of the
// scalar Kalman filter of c, divided by their standard deviations, are
// white with unit variance (WhitenSequences). Generalized least squares
// with it gives both the efficient estimate and an honest covariance
// (J' Sigma^-1 J)^-1.
//
// Why two axes: the fixed pattern under the target (pixel offsets and gain
// non-uniformity, the clutter's residual) moves a centroid by the
// pattern's gradient, smoothed by the PSF. Along the motion that is the
// derivative of a smoothed pattern along the path, whose sum over a block
// is the difference of its end values: it does not grow with the block
// length, and the along-track error of a long block mean is the white one.
// Across the motion it is an ordinary random process, correlated over the
// time the target takes to cross the pattern, and its long-block variance
// stays high. Measured against the truth on paper.yaml (18 seeds, errors
// in detector sigmas, variance of block sums / sqrt(count)): along the
// motion 1.42 at 1 s blocks, 1.33 at 2 s, 1.06 at 5 s, 1.0 at 10-40 s;
// across it 1.63 at 1 s, 1.92 at 2 s, 2.1 at 5 s, 2.0-2.7 at 20-40 s. In
// the u, v axes the two mix into a nearly flat 1.5-1.6 that one model per
// camera fits as white: the along-track information is then undercounted
// and the across-track overcounted.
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
// single time constant cannot describe: the along-track error above
// oscillates about zero as the target crosses pixels (~0.6 s per pixel on
// paper.yaml) and a Gauss-Markov process cannot anticorrelate, so per
// frame, or on blocks of a few crossings, it is taken for slow error.
// Blocks of 10 s (~16 pixels crossed) leave none of it that the truth
// shows, 5 s blocks ~6 % (on 24 seeds of paper.yaml the mean NEES, 6 if
// the covariance is honest, is 4.59, 4.67 and 4.98 with 3, 5 and 10 s
// blocks: the longer, the nearer the along-track plateau).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "estimate/observation.h"

namespace irtrack::estimate {

// One axis of one camera's whitened residuals.
struct AxisErrorModel {
  double white_variance = 1.0;       // [sigma^2] of the whitened residual
  double correlated_variance = 0.0;  // [sigma^2] of the Gauss-Markov part
  double correlation_time_s = 1.0;   // [s] tau
  long long pairs = 0;               // residual pairs behind the estimate (0: not estimated)
};

struct CameraErrorModel {
  AxisErrorModel along;   // axis 0 of ResidualWhitening: along the image motion
  AxisErrorModel across;  // axis 1: across it
  const AxisErrorModel& axis(int a) const { return a == 0 ? along : across; }
  AxisErrorModel& axis(int a) { return a == 0 ? along : across; }
  static CameraErrorModel Isotropic(const AxisErrorModel& m) { return {m, m}; }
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
  // observation): many pixel crossings of the target, short against the
  // trajectory's own time scales (its Jacobian is constant over a block to
  // first order).
  double normal_point_s = 10.0;
  // A short window shortens the blocks to give each camera about this
  // many points per axis (NormalPointLength): the model's three parameters
  // per axis are then fitted to enough of them (with 12 points of 5 s in a
  // 60 s window, their variances scatter by 40 % and the covariance with
  // them; measured on paper.yaml, 12 seeds: mean NEES 11 with first:60,
  // 4.9 with ~1 s blocks).
  int min_normal_points = 50;
};

// The normal-point length for `observations`: options.normal_point_s, or
// less, so that each camera with at least min_normal_points observations
// has about that many points (a camera with fewer cannot be fitted per
// axis anyway and does not shorten the others'); never shorter than the
// cameras' frame step.
double NormalPointLength(const std::vector<Observation>& observations, const ErrorModelOptions& options);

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
// z_i = R_i S_i (predicted - observed)) of a white-noise fit.
ErrorModel EstimateErrorModel(const std::vector<Observation>& observations,
                              const std::vector<Eigen::Vector2d>& whitened_residuals, int num_cameras,
                              const ErrorModelOptions& options = {});

// Applies Sigma^-1/2 of the model to rows already whitened per observation:
// `rows` has 2 rows per observation (ResidualWhitening's along and across
// axes), in the order of `observations`, and any number of columns
// (residuals, Jacobian columns); each camera's along rows and across rows
// form a sequence in time order. A white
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

// "sigma_w^2 + sigma_c^2 exp(-lag/tau)" per camera and axis, for logs and reports.
std::string DescribeErrorModel(const ErrorModel& model, const std::vector<std::string>& camera_ids);

}  // namespace irtrack::estimate
