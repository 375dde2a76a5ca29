// SPDX-License-Identifier: MIT
#include "estimate/initial_guess.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <optional>

#include "core/error.h"
#include "core/units.h"

namespace irtrack::estimate {

namespace {

// The camera's pixel at t by linear interpolation between its observations.
std::optional<Observation> Interpolate(const std::vector<const Observation*>& track, double t,
                                       double max_gap_s) {
  const auto it = std::lower_bound(track.begin(), track.end(), t,
                                   [](const Observation* o, double value) { return o->t_s < value; });
  if (it == track.end() || it == track.begin()) {
    if (it != track.end() && (*it)->t_s == t) return **it;
    return std::nullopt;
  }
  const Observation& b = **it;
  const Observation& a = **(it - 1);
  if (b.t_s - a.t_s > max_gap_s) return std::nullopt;
  const double f = (t - a.t_s) / (b.t_s - a.t_s);
  Observation o = a;
  o.t_s = t;
  o.pixel = a.pixel + f * (b.pixel - a.pixel);
  return o;
}

// Point residual against the trajectory cache: L^-1 (x(t) - X).
class PointResidual : public ceres::SizedCostFunction<3, 6, 1> {
 public:
  PointResidual(const TrajectoryCache* cache, size_t index, const TriangulatedPoint& point)
      : cache_(cache), index_(index), point_(point) {
    const Eigen::LLT<Eigen::Matrix3d> llt(point.covariance);
    whitening_ = Eigen::Matrix3d(llt.matrixL()).inverse();
  }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    IRTRACK_CHECK(cache_->IsAt(parameters[0], parameters[1])) << "trajectory cache is not at the evaluation point";
    const sim::Vector6<double>& x = cache_->state(index_);
    Eigen::Map<Eigen::Vector3d> r(residuals);
    r = whitening_ * (x.head<3>() - point_.position_ecef);
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 3, 6, Eigen::RowMajor>> jacobian(jacobians[0]);
      jacobian = whitening_ * cache_->sensitivity(index_).topLeftCorner<3, 6>();
    }
    if (jacobians != nullptr && jacobians[1] != nullptr) {
      Eigen::Map<Eigen::Vector3d> jacobian(jacobians[1]);
      jacobian = whitening_ * cache_->sensitivity(index_).block<3, 1>(0, 6);
    }
    return true;
  }

 private:
  const TrajectoryCache* cache_;
  size_t index_;
  TriangulatedPoint point_;
  Eigen::Matrix3d whitening_;
};

}  // namespace

std::vector<TriangulatedPoint> TriangulateTracks(const std::vector<Observation>& observations,
                                                 const std::vector<sim::SatelliteCamera>& cameras,
                                                 const InitialGuessOptions& options) {
  std::vector<std::vector<const Observation*>> per_camera(cameras.size());
  for (const Observation& o : observations) per_camera[static_cast<size_t>(o.camera_index)].push_back(&o);
  double t_begin = std::numeric_limits<double>::infinity(), t_end = -t_begin;
  for (const auto& track : per_camera) {
    if (track.empty()) continue;
    t_begin = std::min(t_begin, track.front()->t_s);
    t_end = std::max(t_end, track.back()->t_s);
  }
  std::vector<TriangulatedPoint> points;
  if (!(t_end > t_begin)) return points;
  const int steps = static_cast<int>(std::floor((t_end - t_begin) / options.sample_step_s));
  for (int k = 0; k <= steps; ++k) {
    const double t = t_begin + k * options.sample_step_s;
    Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
    Eigen::Vector3d b = Eigen::Vector3d::Zero();
    Eigen::Matrix3d a_unweighted = Eigen::Matrix3d::Zero();
    Eigen::Vector3d b_unweighted = Eigen::Vector3d::Zero();
    std::vector<std::pair<Eigen::Vector3d, double>> rays;  // direction, angular variance
    std::vector<size_t> used;
    for (size_t c = 0; c < cameras.size(); ++c) {
      const auto o = Interpolate(per_camera[c], t, options.max_gap_s);
      if (!o) continue;
      const sim::SatelliteCamera& cam = cameras[c];
      Eigen::Vector3d d = cam.DirectionFromPixel(o->pixel);
      d = (d - cam.InertialVelocityEcef() / kSpeedOfLight).normalized();  // undo aberration
      const double sigma_px = std::sqrt(0.5 * o->covariance.trace());
      const double sigma_rad = sigma_px / std::sqrt(cam.intrinsics[0] * cam.intrinsics[1]);
      const Eigen::Matrix3d projector = Eigen::Matrix3d::Identity() - d * d.transpose();
      a_unweighted += projector;
      b_unweighted += projector * cam.position_ecef;
      rays.push_back({d, sigma_rad * sigma_rad});
      used.push_back(c);
    }
    if (used.size() < 2) continue;
    double widest = 0.0;  // the largest angle between any two rays
    for (size_t i = 0; i < rays.size(); ++i) {
      for (size_t k = i + 1; k < rays.size(); ++k) {
        widest = std::max(widest, std::acos(std::clamp(rays[i].first.dot(rays[k].first), -1.0, 1.0)));
      }
    }
    if (widest < options.min_ray_angle_rad) continue;
    const Eigen::Vector3d x0 = a_unweighted.ldlt().solve(b_unweighted);
    for (size_t i = 0; i < used.size(); ++i) {
      const sim::SatelliteCamera& cam = cameras[used[i]];
      const Eigen::Vector3d& d = rays[i].first;
      const double rho2 = (x0 - cam.position_ecef).squaredNorm();
      const Eigen::Matrix3d projector = Eigen::Matrix3d::Identity() - d * d.transpose();
      a += projector / (rays[i].second * rho2);
      b += projector * cam.position_ecef / (rays[i].second * rho2);
    }
    TriangulatedPoint p;
    p.position_ecef = a.ldlt().solve(b);
    p.covariance = a.inverse();
    double range = 0.0;
    for (size_t c : used) range += (p.position_ecef - cameras[c].position_ecef).norm();
    p.t_s = t - range / static_cast<double>(used.size()) / kSpeedOfLight;
    points.push_back(p);
  }
  return points;
}

sim::Vector6<double> InitialState(const std::vector<Observation>& observations,
                                  const ProblemModel& model, const InitialGuessOptions& options) {
  const std::vector<TriangulatedPoint> points = TriangulateTracks(observations, model.cameras, options);
  if (points.size() < 4) {
    throw RuntimeFailure("cannot initialise: only " + std::to_string(points.size()) +
                         " instants are seen by two cameras at an angle of at least " +
                         std::to_string(options.min_ray_angle_rad) +
                         " rad (need 4; is one camera blind, or are the cameras co-located?)");
  }
  // Quadratic fit per axis over the first polynomial_span_s, time from the epoch.
  const double t_first = points.front().t_s;
  Eigen::MatrixXd design(0, 3);
  std::vector<const TriangulatedPoint*> early;
  for (const TriangulatedPoint& p : points) {
    if (p.t_s <= t_first + options.polynomial_span_s) early.push_back(&p);
  }
  if (early.size() < 4) early.clear();
  if (early.empty()) {
    for (const TriangulatedPoint& p : points) early.push_back(&p);
  }
  design.resize(static_cast<Eigen::Index>(early.size()), 3);
  Eigen::MatrixXd rhs(static_cast<Eigen::Index>(early.size()), 3);
  for (size_t i = 0; i < early.size(); ++i) {
    const double dt = early[i]->t_s - model.epoch_s;
    design.row(static_cast<Eigen::Index>(i)) << 1.0, dt, 0.5 * dt * dt;
    rhs.row(static_cast<Eigen::Index>(i)) = early[i]->position_ecef.transpose();
  }
  const Eigen::MatrixXd coefficients = design.colPivHouseholderQr().solve(rhs);
  sim::Vector6<double> x0;
  x0.head<3>() = coefficients.row(0).transpose();
  x0.tail<3>() = coefficients.row(1).transpose();

  // Refine with the propagator against all points.
  StateParameterization parameterization;
  parameterization.reference = x0;
  double p[6] = {0, 0, 0, 0, 0, 0};
  double q = 0.0;  // the drag model is taken as it is here
  std::vector<double> times;
  for (const TriangulatedPoint& pt : points) times.push_back(pt.t_s);
  TrajectoryCache cache(&model, &parameterization, times, p, &q);
  ceres::Problem::Options problem_options;
  problem_options.evaluation_callback = &cache;
  ceres::Problem problem(problem_options);
  for (size_t i = 0; i < points.size(); ++i) {
    problem.AddResidualBlock(new PointResidual(&cache, i, points[i]), new ceres::HuberLoss(3.0), p, &q);
  }
  problem.SetParameterBlockConstant(&q);
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_QR;
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.num_threads = 1;
  solver_options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  if (!summary.IsSolutionUsable()) {
    throw RuntimeFailure("initial fit to triangulated points failed: " + summary.message);
  }
  return parameterization.State(p);
}

}  // namespace irtrack::estimate
