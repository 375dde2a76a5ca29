// SPDX-License-Identifier: MIT
#include "estimate/trajectory_estimator.h"

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <memory>
#include <optional>
#include <cmath>
#include <sstream>

#include "core/config_reader.h"
#include "core/error.h"

namespace irtrack::estimate {

namespace {

struct FitResult {
  sim::Vector6<double> state;
  double log_drag_factor = 0.0;
  Matrix7d covariance = Matrix7d::Zero();
  Matrix7d white_covariance = Matrix7d::Zero();
  ErrorModel error_model;
  EstimateSummary summary;
  std::vector<Eigen::Vector2d> residuals_px;
};

std::vector<double> Times(const std::vector<Observation>& observations) {
  std::vector<double> times;
  times.reserve(observations.size());
  for (const Observation& o : observations) times.push_back(o.t_s);
  return times;
}

// Checks what makes a fit meaningless before running it; empty if fine.
std::string Precheck(const std::vector<Observation>& observations, const ProblemModel& model,
                     const EstimateOptions& options) {
  const std::vector<int> counts = CountPerCamera(observations, model.cameras.size());
  int seeing = 0;
  std::string blind;
  for (size_t c = 0; c < counts.size(); ++c) {
    if (counts[c] >= options.min_observations_per_camera) {
      ++seeing;
    } else {
      blind += (blind.empty() ? "" : ", ") + model.cameras[c].id + " (" + std::to_string(counts[c]) + ")";
    }
  }
  if (seeing < 2) {
    return "too few observations: need at least " + std::to_string(options.min_observations_per_camera) +
           " in each of two cameras; cameras short of that: " + (blind.empty() ? "none" : blind);
  }
  return "";
}

// The whitened Jacobian (2N x 7) from a cache already holding sensitivities
// at (p, q), and the whitened residuals when `residuals` is set.
Eigen::MatrixXd CachedWhitenedJacobian(const std::vector<Observation>& observations, const ProblemModel& model,
                                       const TrajectoryCache& cache, const double* p, const double* q,
                                       Eigen::VectorXd* residuals = nullptr) {
  Eigen::MatrixXd j(2 * static_cast<Eigen::Index>(observations.size()), 7);
  if (residuals != nullptr) residuals->resize(j.rows());
  for (size_t i = 0; i < observations.size(); ++i) {
    PixelResidual residual(&model, &cache, i, observations[i]);
    double r[2];
    double jac_p[12], jac_q[2];
    double* jacobians[2] = {jac_p, jac_q};
    const double* parameters[2] = {p, q};
    if (!residual.Evaluate(parameters, r, jacobians)) {
      throw RuntimeFailure("target behind the camera while evaluating the Jacobian");
    }
    const Eigen::Index row = 2 * static_cast<Eigen::Index>(i);
    j.block(row, 0, 2, 6) = Eigen::Map<Eigen::Matrix<double, 2, 6, Eigen::RowMajor>>(jac_p);
    j(row, 6) = jac_q[0];
    j(row + 1, 6) = jac_q[1];
    if (residuals != nullptr) residuals->segment<2>(row) = Eigen::Vector2d(r[0], r[1]);
  }
  return j;
}

Eigen::Matrix<double, 7, 1> ScaleVector(const StateParameterization& parameterization) {
  Eigen::Matrix<double, 7, 1> scale;
  scale << parameterization.scale, 1.0;
  return scale;
}

// Generalized least squares with the correlated error model, from the white
// fit's solution (p, q, through `cache`): Gauss-Newton steps on
// Sigma^-1/2 (whitened residuals) with the Jacobian held at the white
// solution (`jacobian`, 2N x n, Huber-weighted like the residuals; the
// step is tens of metres, over which the Jacobian does not change), the
// white fit's Huber weights held fixed (iteratively reweighted least
// squares) and the drag prior as a row of its own. Leaves p, q at the
// solution and returns the covariance of the scaled parameters, or nullopt
// when the normal matrix is singular.
// With `normal_points`, `jacobian` holds their rows (2 per point) and the
// model is theirs; the residuals are compressed the same way each step.
std::optional<Matrix7d> RefineCorrelated(const std::vector<Observation>& observations, const ProblemModel& model,
                                         const EstimateOptions& options, const ErrorModel& error_model,
                                         const std::vector<double>& row_weights, Eigen::MatrixXd jacobian,
                                         const NormalPoints* normal_points, bool fit_drag, TrajectoryCache& cache,
                                         double* p, double* q, int* iterations) {
  const Eigen::Index n = jacobian.cols();
  const double prior_information = fit_drag ? 1.0 / (options.drag_log_sigma * options.drag_log_sigma) : 0.0;
  const std::vector<Observation>& sequence = normal_points != nullptr ? normal_points->points : observations;
  WhitenSequences(error_model, sequence, jacobian);
  Eigen::MatrixXd a = jacobian.transpose() * jacobian;
  if (fit_drag) a(6, 6) += prior_information;
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(a);
  if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().array() > 0.0).all()) return std::nullopt;
  Eigen::VectorXd r(2 * static_cast<Eigen::Index>(observations.size()));
  *iterations = 0;
  for (int it = 0; it < options.max_gls_iterations; ++it) {
    cache.PrepareForEvaluation(false, true);
    for (size_t i = 0; i < observations.size(); ++i) {
      PixelResidual residual(&model, &cache, i, observations[i]);
      const double* parameters[2] = {p, q};
      double ri[2];
      if (!residual.Evaluate(parameters, ri, nullptr)) return std::nullopt;
      const double w = row_weights[i];
      r.segment<2>(2 * static_cast<Eigen::Index>(i)) = w * Eigen::Vector2d(ri[0], ri[1]);
    }
    Eigen::VectorXd rs = normal_points != nullptr ? Eigen::VectorXd(CompressToNormalPoints(*normal_points, r)) : r;
    WhitenSequences(error_model, sequence, rs);
    Eigen::VectorXd g = jacobian.transpose() * rs;
    if (fit_drag) g(6) += prior_information * (*q);
    const Eigen::VectorXd step = -ldlt.solve(g);
    for (int i = 0; i < 6; ++i) p[i] += step[i];
    if (fit_drag) *q += step[6];
    ++*iterations;
    if (step.lpNorm<Eigen::Infinity>() < 1e-9) break;  // scaled units: ~1 um, ~1 um/s
  }
  Matrix7d covariance = Matrix7d::Zero();
  covariance.topLeftCorner(n, n) = a.completeOrthogonalDecomposition().pseudoInverse();
  return covariance;
}

FitResult RunFit(const std::vector<Observation>& observations, const ProblemModel& model,
                 const EstimateOptions& options, const sim::Vector6<double>& start, bool robust,
                 bool correlated_errors) {
  const auto t0 = std::chrono::steady_clock::now();
  FitResult out;
  StateParameterization parameterization;
  parameterization.reference = start;
  double p[6] = {0, 0, 0, 0, 0, 0};
  double q = 0.0;
  const bool fit_drag = model.dynamics.drag.enabled && options.drag_log_sigma > 0.0;
  TrajectoryCache cache(&model, &parameterization, Times(observations), p, &q);
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_QR;
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.function_tolerance = options.function_tolerance;
  solver_options.gradient_tolerance = options.gradient_tolerance;
  solver_options.parameter_tolerance = options.parameter_tolerance;
  solver_options.num_threads = options.num_threads;
  solver_options.logging_type = ceres::SILENT;
  // One solve from the current (p, q) with a Huber threshold of `threshold`
  // sigmas (0: plain least squares); `scale` gets the robust spread of the
  // whitened residuals at its solution (1.4826 x their median |value|).
  // The last solve's problem: the covariance below is computed on it.
  std::unique_ptr<ceres::Problem> problem;
  auto solve = [&](double threshold, ceres::Solver::Summary* summary, double* scale) {
    ceres::Problem::Options problem_options;
    problem_options.evaluation_callback = &cache;
    problem = std::make_unique<ceres::Problem>(problem_options);
    for (size_t i = 0; i < observations.size(); ++i) {
      ceres::LossFunction* loss = threshold > 0.0 ? new ceres::HuberLoss(threshold) : nullptr;
      problem->AddResidualBlock(new PixelResidual(&model, &cache, i, observations[i]), loss, p, &q);
    }
    if (fit_drag) {
      problem->AddResidualBlock(new DragPriorResidual(options.drag_log_sigma), nullptr, &q);
    } else {
      problem->SetParameterBlockConstant(&q);
    }
    ceres::Solve(solver_options, problem.get(), summary);
    *scale = 1.0;
    if (summary->IsSolutionUsable() && threshold > 0.0) {
      ceres::Problem::EvaluateOptions evaluate;
      evaluate.apply_loss_function = false;
      std::vector<double> residuals;
      double cost = 0.0;
      if (problem->Evaluate(evaluate, &cost, &residuals, nullptr, nullptr) && !residuals.empty()) {
        if (fit_drag) residuals.pop_back();  // the prior's
        for (double& r : residuals) r = std::fabs(r);
        auto mid = residuals.begin() + static_cast<std::ptrdiff_t>(residuals.size() / 2);
        std::nth_element(residuals.begin(), mid, residuals.end());
        *scale = 1.482602218505602 * *mid;
      }
    }
  };
  const double threshold = robust ? std::max(0.0, options.robust_loss_sigma) : 0.0;
  ceres::Solver::Summary summary;
  double residual_scale = 1.0;
  solve(threshold, &summary, &residual_scale);
  // The Huber threshold is in the detector's sigmas. When the residuals are
  // several times wider than those say over the whole arc (a systematic
  // error: a pose the estimator knows only to some urad, an unmodelled
  // force), nearly every observation sits in the loss's linear part, the
  // fit becomes a slow L1 fit (no convergence in 100 iterations on a 10 urad
  // pose error), and no observation is an outlier any more. The threshold
  // then follows the residuals' own robust spread, and the fit goes on from
  // where it stopped.
  constexpr double kRescaleAbove = 2.0;
  if (threshold > 0.0 && summary.IsSolutionUsable() && residual_scale > kRescaleAbove) {
    const int first_iterations = static_cast<int>(summary.iterations.size()) - 1;
    ceres::Solver::Summary second;
    double second_scale = 1.0;
    solve(threshold * residual_scale, &second, &second_scale);
    out.summary.robust_scale = residual_scale;
    second.message = "Huber threshold widened to " + FormatNumber(threshold * residual_scale) +
                     " sigma (residual spread " + FormatNumber(residual_scale) + " sigma) after " +
                     std::to_string(first_iterations) + " iterations; " + second.message;
    summary = second;  // its costs are those of the wider loss
    out.summary.extra_iterations = first_iterations;
  }

  EstimateSummary& s = out.summary;
  s.iterations = static_cast<int>(summary.iterations.size()) - 1 + s.extra_iterations;
  s.initial_cost = summary.initial_cost;
  s.final_cost = summary.final_cost;
  s.message = summary.message;
  s.num_observations = static_cast<int>(observations.size());
  s.observations_per_camera = CountPerCamera(observations, model.cameras.size());
  s.converged = summary.termination_type == ceres::CONVERGENCE;
  out.state = parameterization.State(p);
  out.log_drag_factor = q;
  if (!summary.IsSolutionUsable()) {
    s.failure = "solver failed: " + summary.message;
    return out;
  }
  if (!s.converged) {
    s.failure = "no convergence after " + std::to_string(s.iterations) + " iterations: " + summary.message;
  }

  // Residuals and the Jacobian at the solution, from one propagation.
  cache.PrepareForEvaluation(true, true);
  double sum_px = 0.0, sum_w = 0.0;
  out.residuals_px.resize(observations.size());
  for (size_t i = 0; i < observations.size(); ++i) {
    const Observation& o = observations[i];
    double pixel[2];
    if (!PredictPixel(model.cameras[static_cast<size_t>(o.camera_index)], o.t_s, cache.state(i),
                      model.dynamics, model.los, pixel, std::exp(q))) {
      s.failure = "the fitted target is behind camera " + model.cameras[static_cast<size_t>(o.camera_index)].id;
      return out;
    }
    const Eigen::Vector2d r = Eigen::Vector2d(pixel[0], pixel[1]) - o.pixel;
    out.residuals_px[i] = r;
    sum_px += r.squaredNorm();
    sum_w += (SqrtInformation(o.covariance) * r).squaredNorm();
  }
  const double n_axes = 2.0 * static_cast<double>(observations.size());
  s.rms_residual_px = std::sqrt(sum_px / n_axes);
  s.rms_normalized = std::sqrt(sum_w / n_axes);

  // Geometry: condition of the Fisher information of the state (scaled
  // parameters; with q estimated, of the state and q with q's prior).
  const Eigen::MatrixXd j = CachedWhitenedJacobian(observations, model, cache, p, &q);
  Matrix7d fisher7 = j.transpose() * j;
  if (fit_drag) fisher7(6, 6) += 1.0 / (options.drag_log_sigma * options.drag_log_sigma);
  const Eigen::MatrixXd fisher = fit_drag ? Eigen::MatrixXd(fisher7) : Eigen::MatrixXd(fisher7.topLeftCorner<6, 6>());
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(fisher);
  const double max_ev = eig.eigenvalues().maxCoeff(), min_ev = eig.eigenvalues().minCoeff();
  s.reciprocal_condition = max_ev > 0.0 ? std::max(min_ev, 0.0) / max_ev : 0.0;
  if (!(s.reciprocal_condition > options.min_reciprocal_condition)) {
    s.failure = "degenerate geometry: the Fisher information is singular (reciprocal condition " +
                std::to_string(s.reciprocal_condition) + "); the cameras cannot fix the state";
    return out;
  }

  // Covariance of the scaled parameters from Ceres, mapped to [m, m/s]
  // (Ceres evaluates the problem itself, through the cache's callback).
  ceres::Covariance::Options covariance_options;
  covariance_options.algorithm_type = ceres::DENSE_SVD;
  covariance_options.null_space_rank = -1;
  covariance_options.min_reciprocal_condition_number = options.min_reciprocal_condition;
  covariance_options.num_threads = 1;
  ceres::Covariance covariance(covariance_options);
  std::vector<std::pair<const double*, const double*>> blocks = {{p, p}};
  if (fit_drag) {
    blocks.push_back({p, &q});
    blocks.push_back({&q, &q});
  }
  double cov_pp[36], cov_pq[6], cov_qq = 0.0;
  if (!covariance.Compute(blocks, problem.get()) || !covariance.GetCovarianceBlock(p, p, cov_pp) ||
      (fit_drag && (!covariance.GetCovarianceBlock(p, &q, cov_pq) ||
                    !covariance.GetCovarianceBlock(&q, &q, &cov_qq)))) {
    s.failure = "covariance could not be computed (degenerate geometry)";
    return out;
  }
  Matrix7d cp = Matrix7d::Zero();
  cp.topLeftCorner<6, 6>() = Eigen::Map<const Eigen::Matrix<double, 6, 6, Eigen::RowMajor>>(cov_pp);
  if (fit_drag) {
    cp.block<6, 1>(0, 6) = Eigen::Map<const Eigen::Matrix<double, 6, 1>>(cov_pq);
    cp.block<1, 6>(6, 0) = cp.block<6, 1>(0, 6).transpose();
    cp(6, 6) = cov_qq;
  }
  const Eigen::Matrix<double, 7, 1> scale = ScaleVector(parameterization);
  out.covariance = scale.asDiagonal() * cp * scale.asDiagonal();
  out.white_covariance = out.covariance;

  if (correlated_errors && options.error_model == EstimateOptions::ErrorModelKind::kGaussMarkov) {
    std::vector<double> row_weights(observations.size(), 1.0);
    for (size_t i = 0; i < observations.size(); ++i) {
      // Ceres' Huber weight on the block's squared norm, as the white fit used it.
      const double norm = (SqrtInformation(observations[i].covariance) * out.residuals_px[i]).norm();
      const double k = options.robust_loss_sigma * out.summary.robust_scale;  // as the fit used it
      if (robust && k > 0.0 && norm > k) row_weights[i] = std::sqrt(k / norm);
    }
    // The white fit's whitened Jacobian and residuals, Huber-weighted, at
    // its solution: per observation, or per normal point.
    Eigen::VectorXd r_white;
    Eigen::MatrixXd j_white = CachedWhitenedJacobian(observations, model, cache, p, &q, &r_white);
    for (Eigen::Index i = 0; i < j_white.rows(); ++i) {
      const double w = row_weights[static_cast<size_t>(i / 2)];
      j_white.row(i) *= w;
      r_white[i] *= w;
    }
    const Eigen::Index n_cols = fit_drag ? 7 : 6;
    const double normal_point_s = NormalPointLength(observations, options.error_model_options);
    std::optional<NormalPoints> normal_points;
    if (normal_point_s > 0.0) {
      normal_points = MakeNormalPoints(observations, normal_point_s);
      Eigen::MatrixXd rows(j_white.rows(), n_cols + 1);
      rows << j_white.leftCols(n_cols), r_white;
      const Eigen::MatrixXd compressed = CompressToNormalPoints(*normal_points, rows);
      j_white = compressed.leftCols(n_cols);
      r_white = compressed.col(n_cols);
    } else {
      j_white = j_white.leftCols(n_cols).eval();
    }
    const std::vector<Observation>& sequence = normal_points ? normal_points->points : observations;
    std::vector<Eigen::Vector2d> z(sequence.size());
    for (size_t i = 0; i < sequence.size(); ++i) z[i] = r_white.segment<2>(2 * static_cast<Eigen::Index>(i));
    const ErrorModel moments =
        EstimateErrorModel(sequence, z, static_cast<int>(model.cameras.size()), options.error_model_options);
    // REML at the white solution (the linearized problem): the moment fit
    // misses what the trajectory absorbed of the slow errors.
    Eigen::MatrixXd prior_rows(fit_drag ? 1 : 0, n_cols + 1);
    if (fit_drag) {
      prior_rows.setZero();
      prior_rows(0, 6) = 1.0 / options.drag_log_sigma;
      prior_rows(0, 7) = q / options.drag_log_sigma;
    }
    out.error_model =
        RefineErrorModelReml(sequence, j_white, r_white, prior_rows, moments, options.error_model_options);
    if (!out.error_model.IsWhite()) out.error_model.normal_point_s = normal_point_s;
    double white_p[6];
    std::copy(p, p + 6, white_p);
    const double white_q = q;
    const std::optional<Matrix7d> gls =
        RefineCorrelated(observations, model, options, out.error_model, row_weights, j_white,
                         normal_points ? &*normal_points : nullptr, fit_drag, cache, p, &q, &s.gls_iterations);
    if (!gls) {
      // The white fit stands: restore it and say the model was not used.
      for (int i = 0; i < 6; ++i) p[i] = white_p[i];
      q = white_q;
      out.error_model = ErrorModel{};
      s.message += "; correlated error model not applied (singular normal matrix or target behind a camera)";
      s.solve_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      return out;
    }
    out.covariance = scale.asDiagonal() * *gls * scale.asDiagonal();
    out.state = parameterization.State(p);
    out.log_drag_factor = q;
    cache.PrepareForEvaluation(false, true);
    double sum_gls_px = 0.0, sum_gls_w = 0.0;
    for (size_t i = 0; i < observations.size(); ++i) {
      const Observation& o = observations[i];
      double pixel[2];
      if (!PredictPixel(model.cameras[static_cast<size_t>(o.camera_index)], o.t_s, cache.state(i),
                        model.dynamics, model.los, pixel, std::exp(q))) {
        s.failure = "the fitted target is behind camera " + model.cameras[static_cast<size_t>(o.camera_index)].id;
        return out;
      }
      out.residuals_px[i] = Eigen::Vector2d(pixel[0], pixel[1]) - o.pixel;
      sum_gls_px += out.residuals_px[i].squaredNorm();
      sum_gls_w += (SqrtInformation(o.covariance) * out.residuals_px[i]).squaredNorm();
    }
    s.rms_residual_px = std::sqrt(sum_gls_px / n_axes);
    s.rms_normalized = std::sqrt(sum_gls_w / n_axes);
  }
  s.solve_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

TrajectoryEstimate MakeEstimate(const std::string& method, const ProblemModel& model,
                                const std::vector<Observation>& observations, FitResult fit) {
  TrajectoryEstimate e;
  e.method = method;
  e.epoch_s = model.epoch_s;
  e.state = fit.state;
  e.log_drag_factor = fit.log_drag_factor;
  e.full_covariance = fit.covariance;
  e.covariance = fit.covariance.topLeftCorner<6, 6>();
  e.white_covariance = fit.white_covariance;
  e.error_model = std::move(fit.error_model);
  e.summary = std::move(fit.summary);
  e.observations = observations;
  e.residuals_px = std::move(fit.residuals_px);
  return e;
}

// Checks that the observations can fix the state and finds where to start
// (`initial`, else the triangulation). Returns a failed estimate with the
// reason when either is impossible, nullopt when *start is set.
std::optional<TrajectoryEstimate> PrepareStart(const std::string& method,
                                               const std::vector<Observation>& observations,
                                               const ProblemModel& model, const EstimateOptions& options,
                                               const sim::Vector6<double>* initial, sim::Vector6<double>* start) {
  TrajectoryEstimate failed;
  failed.method = method;
  failed.epoch_s = model.epoch_s;
  failed.observations = observations;
  failed.summary.num_observations = static_cast<int>(observations.size());
  failed.summary.observations_per_camera = CountPerCamera(observations, model.cameras.size());
  if (std::string why = Precheck(observations, model, options); !why.empty()) {
    failed.summary.failure = why;
    return failed;
  }
  if (initial != nullptr) {
    *start = *initial;
    return std::nullopt;
  }
  try {
    *start = InitialState(observations, model, options.initial);
  } catch (const RuntimeFailure& e) {
    failed.summary.failure = e.what();
    return failed;
  }
  return std::nullopt;
}

}  // namespace

void EstimateOptions::Validate() const {
  IRTRACK_CHECK(max_iterations > 0) << "max_iterations " << max_iterations;
  IRTRACK_CHECK(min_observations_per_camera >= 2) << "min_observations_per_camera";
  IRTRACK_CHECK(initial.sample_step_s > 0.0) << "initial.sample_step_s";
}

std::string EstimateSummary::BriefReport() const {
  std::ostringstream out;
  out << (IsUsable() ? "usable" : "FAILED: " + failure) << "; " << num_observations << " observations, "
      << iterations << " iterations, cost " << initial_cost << " -> " << final_cost << ", rms "
      << rms_residual_px << " px (" << rms_normalized << " sigma), rcond " << reciprocal_condition;
  if (robust_scale != 1.0) out << "; Huber threshold widened " << robust_scale << "x to the residuals' spread";
  return out.str();
}

Eigen::MatrixXd WhitenedJacobian(const std::vector<Observation>& observations, const ProblemModel& model,
                                 const sim::Vector6<double>& state, double log_drag_factor,
                                 const StateParameterization& parameterization,
                                 std::vector<sim::Vector6<double>>* states) {
  const sim::Vector6<double> p_state = parameterization.Parameters(state);
  double p[6];
  for (int i = 0; i < 6; ++i) p[i] = p_state[i];
  double q = log_drag_factor;
  TrajectoryCache cache(&model, &parameterization, Times(observations), p, &q);
  cache.PrepareForEvaluation(true, true);
  if (states != nullptr) {
    states->resize(observations.size());
    for (size_t i = 0; i < observations.size(); ++i) (*states)[i] = cache.state(i);
  }
  return CachedWhitenedJacobian(observations, model, cache, p, &q);
}

Matrix7d CramerRaoBound(const std::vector<Observation>& observations, const ProblemModel& model,
                        const sim::Vector6<double>& state, double drag_log_sigma,
                        const ErrorModel* error_model) {
  StateParameterization parameterization;
  parameterization.reference = state;
  Eigen::MatrixXd j = WhitenedJacobian(observations, model, state, 0.0, parameterization);
  if (error_model != nullptr) j = ApplyErrorModel(*error_model, observations, j);
  Matrix7d fisher = j.transpose() * j;
  Matrix7d bound_scaled = Matrix7d::Zero();
  const bool with_drag = model.dynamics.drag.enabled && drag_log_sigma > 0.0;
  if (with_drag) {
    fisher(6, 6) += 1.0 / (drag_log_sigma * drag_log_sigma);
    bound_scaled = fisher.completeOrthogonalDecomposition().pseudoInverse();
  } else {
    const Eigen::Matrix<double, 6, 6> f6 = fisher.topLeftCorner<6, 6>();
    bound_scaled.topLeftCorner<6, 6>() = f6.completeOrthogonalDecomposition().pseudoInverse();
  }
  const Eigen::Matrix<double, 7, 1> scale = ScaleVector(parameterization);
  return scale.asDiagonal() * bound_scaled * scale.asDiagonal();
}

TrajectoryEstimate EstimateTrajectory(const std::vector<Observation>& observations, const ProblemModel& model,
                                      const EstimateOptions& options, const sim::Vector6<double>* initial) {
  options.Validate();
  sim::Vector6<double> start;
  if (auto failed = PrepareStart("subpixel", observations, model, options, initial, &start)) return *failed;
  return MakeEstimate("subpixel", model, observations, RunFit(observations, model, options, start, true, true));
}

TrajectoryEstimate EstimatePaperMethod(const std::vector<Observation>& observations, const ProblemModel& model,
                                       const EstimateOptions& options, const PaperMethodOptions& paper,
                                       const sim::Vector6<double>* initial) {
  options.Validate();
  IRTRACK_CHECK(paper.polynomial_degree >= 1 && paper.polynomial_degree <= 12) << "polynomial degree";
  // Integer pixels, smoothed per camera and axis by a polynomial in time.
  std::vector<Observation> smoothed = observations;
  for (size_t c = 0; c < model.cameras.size(); ++c) {
    std::vector<size_t> idx;
    for (size_t i = 0; i < observations.size(); ++i) {
      if (observations[i].camera_index == static_cast<int>(c)) idx.push_back(i);
    }
    const int terms = paper.polynomial_degree + 1;
    if (static_cast<int>(idx.size()) <= terms) continue;
    const double t_lo = observations[idx.front()].t_s, t_hi = observations[idx.back()].t_s;
    const double mid = 0.5 * (t_lo + t_hi), half = std::max(0.5 * (t_hi - t_lo), 1e-9);
    Eigen::MatrixXd a(static_cast<Eigen::Index>(idx.size()), terms);
    Eigen::MatrixXd b(static_cast<Eigen::Index>(idx.size()), 2);
    for (size_t k = 0; k < idx.size(); ++k) {
      const double tau = (observations[idx[k]].t_s - mid) / half;
      // Legendre polynomials keep the fit well conditioned at high degree.
      double p_prev = 1.0, p = tau;
      a(static_cast<Eigen::Index>(k), 0) = 1.0;
      if (terms > 1) a(static_cast<Eigen::Index>(k), 1) = tau;
      for (int n = 1; n + 1 < terms; ++n) {
        const double next = ((2 * n + 1) * tau * p - n * p_prev) / (n + 1);
        p_prev = p;
        p = next;
        a(static_cast<Eigen::Index>(k), n + 1) = p;
      }
      b(static_cast<Eigen::Index>(k), 0) = std::round(observations[idx[k]].pixel.x());
      b(static_cast<Eigen::Index>(k), 1) = std::round(observations[idx[k]].pixel.y());
    }
    const Eigen::MatrixXd coefficients = a.colPivHouseholderQr().solve(b);
    const Eigen::MatrixXd fitted = a * coefficients;
    for (size_t k = 0; k < idx.size(); ++k) {
      smoothed[idx[k]].pixel = fitted.row(static_cast<Eigen::Index>(k)).transpose();
      smoothed[idx[k]].covariance = Eigen::Matrix2d::Identity();  // unweighted
    }
  }
  sim::Vector6<double> start;
  if (auto failed = PrepareStart("paper", smoothed, model, options, initial, &start)) return *failed;
  FitResult fit = RunFit(smoothed, model, options, start, false, false);
  // Unweighted fit: scale the covariance by the residual variance (the
  // drag prior, if any, is not unweighted: this is the paper's own rule,
  // applied as it would be).
  const double dof = std::max(1.0, 2.0 * static_cast<double>(smoothed.size()) - 6.0);
  fit.covariance *= 2.0 * fit.summary.final_cost / dof;
  fit.white_covariance = fit.covariance;
  return MakeEstimate("paper", model, smoothed, std::move(fit));
}

}  // namespace irtrack::estimate
