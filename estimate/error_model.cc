// SPDX-License-Identifier: MIT
#include "estimate/error_model.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>

#include <ceres/gradient_problem.h>
#include <ceres/gradient_problem_solver.h>

#include <Eigen/Dense>

#include "core/error.h"

namespace irtrack::estimate {

namespace {

struct LagBin {
  double sum_product = 0.0;
  double sum_lag = 0.0;
  long long count = 0;
};

AxisErrorModel FitAxis(const std::vector<Observation>& observations, const std::vector<Eigen::Vector2d>& z,
                       const std::vector<size_t>& sequence, int axis, const ErrorModelOptions& options) {
  AxisErrorModel m;
  if (sequence.size() < 20) return m;
  const double span = observations[sequence.back()].t_s - observations[sequence.front()].t_s;
  double min_step = std::numeric_limits<double>::infinity();
  for (size_t k = 1; k < sequence.size(); ++k) {
    const double dt = observations[sequence[k]].t_s - observations[sequence[k - 1]].t_s;
    if (dt > 0.0) min_step = std::min(min_step, dt);
  }
  const double max_lag = std::min(options.max_lag_s, options.max_lag_fraction * span);
  double c0 = 0.0;
  for (size_t i : sequence) c0 += z[i][axis] * z[i][axis];
  c0 /= static_cast<double>(sequence.size());
  if (!std::isfinite(min_step) || !(max_lag > 2.0 * min_step)) {
    m.white_variance = std::max(c0, options.min_white_variance);
    return m;
  }
  // Geometric lag bins from half the frame step: even the lag-1 products
  // get a bin of their own, long lags are pooled.
  const double lo = 0.5 * min_step, ratio = 1.2;
  const int num_bins = static_cast<int>(std::ceil(std::log(max_lag / lo) / std::log(ratio)));
  std::vector<LagBin> bins(static_cast<size_t>(num_bins));
  for (size_t a = 0; a < sequence.size(); ++a) {
    const double ta = observations[sequence[a]].t_s;
    const double za = z[sequence[a]][axis];
    for (size_t b = a + 1; b < sequence.size(); ++b) {
      const double lag = observations[sequence[b]].t_s - ta;
      if (lag > max_lag) break;
      if (lag < lo) continue;
      const int bin = std::min(num_bins - 1, static_cast<int>(std::log(lag / lo) / std::log(ratio)));
      LagBin& lb = bins[static_cast<size_t>(bin)];
      lb.sum_product += za * z[sequence[b]][axis];
      lb.sum_lag += lag;
      lb.count += 1;
    }
  }
  // c(lag) = rho2 exp(-lag / tau): rho2 in closed form for each tau of a
  // log grid, the tau of least weighted squared misfit kept.
  double best_sse = std::numeric_limits<double>::infinity();
  const double tau_lo = std::max(options.min_correlation_time_s, min_step);
  const double tau_hi = std::max(options.max_correlation_time_s, 2.0 * tau_lo);
  const int grid = 160;
  for (int g = 0; g < grid; ++g) {
    const double tau = tau_lo * std::pow(tau_hi / tau_lo, g / (grid - 1.0));
    double see = 0.0, sme = 0.0;
    for (const LagBin& b : bins) {
      if (b.count == 0) continue;
      const double n = static_cast<double>(b.count);
      const double e = std::exp(-(b.sum_lag / n) / tau);
      see += n * e * e;
      sme += b.sum_product * e;  // n * mean * e
    }
    if (!(see > 0.0)) continue;
    const double rho2 = std::clamp(sme / see, 0.0, std::max(0.0, c0 - options.min_white_variance));
    double sse = 0.0;
    long long pairs = 0;
    for (const LagBin& b : bins) {
      if (b.count == 0) continue;
      const double n = static_cast<double>(b.count);
      const double d = b.sum_product / n - rho2 * std::exp(-(b.sum_lag / n) / tau);
      sse += n * d * d;
      pairs += b.count;
    }
    if (sse < best_sse) {
      best_sse = sse;
      m.correlated_variance = rho2;
      m.correlation_time_s = tau;
      m.pairs = pairs;
    }
  }
  m.white_variance = std::max(options.min_white_variance, c0 - m.correlated_variance);
  return m;
}

}  // namespace

ErrorModel EstimateErrorModel(const std::vector<Observation>& observations,
                              const std::vector<Eigen::Vector2d>& whitened_residuals, int num_cameras,
                              const ErrorModelOptions& options) {
  IRTRACK_CHECK(whitened_residuals.size() == observations.size()) << "one residual per observation";
  ErrorModel model;
  for (const std::vector<size_t>& sequence : SequencesByCamera(observations, num_cameras)) {
    CameraErrorModel m;
    for (int axis = 0; axis < 2; ++axis) {
      m.axis(axis) = FitAxis(observations, whitened_residuals, sequence, axis, options);
    }
    model.cameras.push_back(m);
  }
  return model;
}

void WhitenSequences(const ErrorModel& model, const std::vector<Observation>& observations,
                     Eigen::Ref<Eigen::MatrixXd> rows, double* log_det_sigma) {
  if (log_det_sigma != nullptr) *log_det_sigma = 0.0;
  if (model.IsWhite()) return;
  IRTRACK_CHECK(rows.rows() == 2 * static_cast<Eigen::Index>(observations.size())) << "two rows per observation";
  const std::vector<std::vector<size_t>> sequences =
      SequencesByCamera(observations, static_cast<int>(model.cameras.size()));
  struct Step {
    Eigen::Index row;
    double phi, gain, inverse_sigma;
  };
  std::vector<Step> steps;
  for (size_t c = 0; c < sequences.size(); ++c) {
    for (int axis = 0; axis < 2; ++axis) {
      const AxisErrorModel& m = model.cameras[c].axis(axis);
      const double r = m.white_variance;
      const double q = m.correlated_variance;
      // Scalar Kalman filter of the Gauss-Markov part c; innovations / their
      // sigma are Sigma^-1/2 applied to the sequence. The gains depend on the
      // times only, so they are computed once and every column shares them.
      steps.clear();
      double p = q;  // prior variance of c at the first time
      for (size_t k = 0; k < sequences[c].size(); ++k) {
        const size_t i = sequences[c][k];
        double phi = 0.0;
        if (k > 0) {
          phi = q > 0.0 ? std::exp(-(observations[i].t_s - observations[sequences[c][k - 1]].t_s) /
                                   m.correlation_time_s)
                        : 0.0;
          p = phi * phi * p + q * (1.0 - phi * phi);
        }
        const double s = p + r;
        const double gain = p / s;
        p = (1.0 - gain) * p;
        steps.push_back({2 * static_cast<Eigen::Index>(i) + axis, phi, gain, 1.0 / std::sqrt(s)});
        if (log_det_sigma != nullptr) *log_det_sigma += std::log(s);
      }
      for (Eigen::Index col = 0; col < rows.cols(); ++col) {
        double* x = rows.col(col).data();
        const Eigen::Index stride = rows.innerStride();
        double mean = 0.0;
        for (const Step& step : steps) {
          double& value = x[step.row * stride];
          mean *= step.phi;
          const double innovation = value - mean;
          mean += step.gain * innovation;
          value = innovation * step.inverse_sigma;
        }
      }
    }
  }
}

double NormalPointLength(const std::vector<Observation>& observations, const ErrorModelOptions& options) {
  if (!(options.normal_point_s > 0.0)) return 0.0;
  const int min_points = std::max(1, options.min_normal_points);
  double length = options.normal_point_s, step = 0.0;
  for (const std::vector<size_t>& sequence : SequencesByCamera(observations, CameraCount(observations))) {
    if (static_cast<int>(sequence.size()) < std::max(2, min_points)) continue;
    const double span = observations[sequence.back()].t_s - observations[sequence.front()].t_s;
    length = std::min(length, span / min_points);
    step = std::max(step, span / static_cast<double>(sequence.size() - 1));  // mean frame step
  }
  return std::max(length, step);
}

NormalPoints MakeNormalPoints(const std::vector<Observation>& observations, double block_s) {
  IRTRACK_CHECK(block_s >= 0.0) << "normal point length " << block_s;
  struct Block {
    double first_t, sum_t;
    int camera;
    std::vector<size_t> members;
  };
  std::vector<Block> blocks;
  for (const std::vector<size_t>& sequence : SequencesByCamera(observations, CameraCount(observations))) {
    for (const size_t i : sequence) {
      const Observation& o = observations[i];
      if (blocks.empty() || blocks.back().camera != o.camera_index || !(o.t_s - blocks.back().first_t < block_s)) {
        blocks.push_back({o.t_s, 0.0, o.camera_index, {}});
      }
      blocks.back().sum_t += o.t_s;
      blocks.back().members.push_back(i);
    }
  }
  // Time order across cameras (each camera's points stay in time order).
  std::stable_sort(blocks.begin(), blocks.end(), [](const Block& a, const Block& b) { return a.first_t < b.first_t; });
  NormalPoints out;
  for (Block& b : blocks) {
    Observation p;
    p.camera_index = b.camera;
    p.t_s = b.sum_t / static_cast<double>(b.members.size());
    out.points.push_back(p);
    out.members.push_back(std::move(b.members));
  }
  return out;
}

Eigen::MatrixXd CompressToNormalPoints(const NormalPoints& normal_points, const Eigen::Ref<const Eigen::MatrixXd>& rows) {
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(2 * static_cast<Eigen::Index>(normal_points.points.size()), rows.cols());
  for (size_t p = 0; p < normal_points.members.size(); ++p) {
    const std::vector<size_t>& members = normal_points.members[p];
    for (const size_t i : members) {
      IRTRACK_CHECK(2 * static_cast<Eigen::Index>(i) + 1 < rows.rows()) << "two rows per observation";
      out.middleRows<2>(2 * static_cast<Eigen::Index>(p)) += rows.middleRows<2>(2 * static_cast<Eigen::Index>(i));
    }
    out.middleRows<2>(2 * static_cast<Eigen::Index>(p)) /= std::sqrt(static_cast<double>(members.size()));
  }
  return out;
}

Eigen::MatrixXd ApplyErrorModel(const ErrorModel& model, const std::vector<Observation>& observations,
                                const Eigen::Ref<const Eigen::MatrixXd>& rows) {
  if (model.IsWhite()) return rows;
  if (model.normal_point_s > 0.0) {
    const NormalPoints np = MakeNormalPoints(observations, model.normal_point_s);
    Eigen::MatrixXd compressed = CompressToNormalPoints(np, rows);
    WhitenSequences(model, np.points, compressed);
    return compressed;
  }
  Eigen::MatrixXd out = rows;
  WhitenSequences(model, observations, out);
  return out;
}

namespace {

// -2 log of the restricted likelihood (constants dropped) as a function of
// (log white variance, log correlated variance, log tau) per camera and
// axis; the
// gradient by central differences (each evaluation is one O(N) filter pass).
class RemlObjective final : public ceres::FirstOrderFunction {
 public:
  RemlObjective(const std::vector<Observation>& observations, const Eigen::MatrixXd& jacobian,
                const Eigen::VectorXd& residuals, const Eigen::MatrixXd& prior_rows, int num_cameras,
                const ErrorModelOptions& options)
      : observations_(observations), prior_rows_(prior_rows), num_cameras_(num_cameras), options_(options),
        rows_(jacobian.rows(), jacobian.cols() + 1), work_(rows_.rows(), rows_.cols()) {
    rows_ << jacobian, residuals;
  }

  ErrorModel ModelAt(const double* x) const {
    ErrorModel m;
    for (int c = 0; c < num_cameras_; ++c) {
      CameraErrorModel cm;
      for (int axis = 0; axis < 2; ++axis) {
        const double* y = x + 3 * (2 * c + axis);
        AxisErrorModel& am = cm.axis(axis);
        am.white_variance = std::max(std::exp(y[0]), options_.min_white_variance);
        am.correlated_variance = std::exp(std::min(y[1], 10.0));
        am.correlation_time_s = std::clamp(std::exp(y[2]), options_.min_correlation_time_s,
                                           options_.max_correlation_time_s);
        am.pairs = 1;
      }
      m.cameras.push_back(cm);
    }
    return m;
  }

  double Value(const double* x) const {
    work_ = rows_;
    double log_det = 0.0;
    WhitenSequences(ModelAt(x), observations_, work_, &log_det);
    const Eigen::Index n = rows_.cols() - 1;
    Eigen::MatrixXd a = work_.leftCols(n).transpose() * work_.leftCols(n);
    Eigen::VectorXd g = work_.leftCols(n).transpose() * work_.col(n);
    double rr = work_.col(n).squaredNorm();
    if (prior_rows_.rows() > 0) {
      a += prior_rows_.leftCols(n).transpose() * prior_rows_.leftCols(n);
      g += prior_rows_.leftCols(n).transpose() * prior_rows_.col(n);
      rr += prior_rows_.col(n).squaredNorm();
    }
    const Eigen::LLT<Eigen::MatrixXd> llt(a);
    if (llt.info() != Eigen::Success) return std::numeric_limits<double>::infinity();
    const double log_det_a = 2.0 * llt.matrixLLT().diagonal().array().log().sum();
    return log_det + rr - g.dot(llt.solve(g)) + log_det_a;
  }

  bool Evaluate(const double* x, double* cost, double* gradient) const override {
    *cost = Value(x);
    if (!std::isfinite(*cost)) return false;
    if (gradient != nullptr) {
      std::vector<double> y(x, x + NumParameters());
      const double h = 1e-4;
      for (int i = 0; i < NumParameters(); ++i) {
        y[static_cast<size_t>(i)] = x[i] + h;
        const double up = Value(y.data());
        y[static_cast<size_t>(i)] = x[i] - h;
        const double down = Value(y.data());
        y[static_cast<size_t>(i)] = x[i];
        gradient[i] = (up - down) / (2.0 * h);
      }
    }
    return true;
  }
  int NumParameters() const override { return 6 * num_cameras_; }

 private:
  const std::vector<Observation>& observations_;
  const Eigen::MatrixXd& prior_rows_;
  int num_cameras_;
  ErrorModelOptions options_;
  Eigen::MatrixXd rows_;
  mutable Eigen::MatrixXd work_;
};

}  // namespace

ErrorModel RefineErrorModelReml(const std::vector<Observation>& observations, const Eigen::MatrixXd& jacobian,
                                const Eigen::VectorXd& residuals, const Eigen::MatrixXd& prior_rows,
                                const ErrorModel& start, const ErrorModelOptions& options) {
  if (start.IsWhite()) return start;
  IRTRACK_CHECK(jacobian.rows() == residuals.size() && jacobian.rows() == 2 * static_cast<Eigen::Index>(observations.size()))
      << "two rows per observation";
  IRTRACK_CHECK(prior_rows.rows() == 0 || prior_rows.cols() == jacobian.cols() + 1) << "prior rows [J | r]";
  const int num_cameras = static_cast<int>(start.cameras.size());
  std::vector<double> x;
  for (const CameraErrorModel& cm : start.cameras) {
    for (int axis = 0; axis < 2; ++axis) {
      const AxisErrorModel& m = cm.axis(axis);
      // A correlated part the moment fit found no trace of starts small, not at 0 (log).
      x.push_back(std::log(std::max(m.white_variance, options.min_white_variance)));
      x.push_back(std::log(std::max(m.correlated_variance, 1e-3 * m.white_variance)));
      x.push_back(std::log(std::clamp(m.correlation_time_s, options.min_correlation_time_s,
                                      options.max_correlation_time_s)));
    }
  }
  auto* objective = new RemlObjective(observations, jacobian, residuals, prior_rows, num_cameras, options);
  const ceres::GradientProblem problem(objective);
  ceres::GradientProblemSolver::Options solver_options;
  solver_options.max_num_iterations = options.max_reml_iterations;
  solver_options.logging_type = ceres::SILENT;
  solver_options.function_tolerance = 1e-8;
  solver_options.gradient_tolerance = 1e-6;
  ceres::GradientProblemSolver::Summary summary;
  ceres::Solve(solver_options, problem, x.data(), &summary);
  if (!summary.IsSolutionUsable()) return start;
  ErrorModel refined = objective->ModelAt(x.data());
  for (size_t c = 0; c < refined.cameras.size(); ++c) {
    for (int axis = 0; axis < 2; ++axis) refined.cameras[c].axis(axis).pairs = start.cameras[c].axis(axis).pairs;
  }
  return refined;
}

std::string DescribeErrorModel(const ErrorModel& model, const std::vector<std::string>& camera_ids) {
  if (model.IsWhite()) return "white (the detector's covariances)";
  std::ostringstream out;
  out.precision(3);
  for (size_t c = 0; c < model.cameras.size(); ++c) {
    out << (c ? "; " : "") << (c < camera_ids.size() ? camera_ids[c] : std::to_string(c)) << ":";
    for (int axis = 0; axis < 2; ++axis) {
      const AxisErrorModel& m = model.cameras[c].axis(axis);
      out << (axis ? ", across " : " along ") << std::sqrt(m.white_variance) << " sigma white + "
          << std::sqrt(m.correlated_variance) << " correlated, tau " << m.correlation_time_s << " s";
    }
  }
  if (model.normal_point_s > 0.0) out << " (on " << model.normal_point_s << " s normal points)";
  return out.str();
}

}  // namespace irtrack::estimate
