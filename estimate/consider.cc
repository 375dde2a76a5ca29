// SPDX-License-Identifier: MIT
#include "estimate/consider.h"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <cmath>

#include "core/error.h"

namespace irtrack::estimate {

namespace {

// Steps of the central differences: the pixel is linear in the pose error
// far beyond them, and they are far above double rounding of a pixel.
constexpr double kRotationStepRad = 1e-6;
constexpr double kPositionStepM = 10.0;

Eigen::Vector2d Pixel(const sim::SatelliteCamera& camera, double t_s, const sim::Vector6<double>& state,
                      const sim::BallisticModel& dynamics, const sim::LosOptions& los, double drag_factor) {
  double pixel[2];
  if (!PredictPixel(camera, t_s, state, dynamics, los, pixel, drag_factor)) {
    throw RuntimeFailure("target behind camera " + camera.id + " while evaluating the pose Jacobian");
  }
  return Eigen::Vector2d(pixel[0], pixel[1]);
}

}  // namespace

Eigen::Matrix<double, 2, 6> PoseJacobian(const sim::SatelliteCamera& camera, double t_s,
                                         const sim::Vector6<double>& state,
                                         const sim::BallisticModel& dynamics,
                                         const sim::LosOptions& los, double drag_factor) {
  Eigen::Matrix<double, 2, 6> j;
  for (int k = 0; k < 6; ++k) {
    const bool rotation = k < 3;
    const double h = rotation ? kRotationStepRad : kPositionStepM;
    Eigen::Vector2d side[2];
    for (int s = 0; s < 2; ++s) {
      const double step = s == 0 ? h : -h;
      sim::SatelliteCamera moved = camera;
      if (rotation) {
        moved.cam_from_ecef =
            Eigen::AngleAxisd(step, Eigen::Vector3d::Unit(k)).toRotationMatrix() * camera.cam_from_ecef;
      } else {
        moved.position_ecef[k - 3] += step;
      }
      side[s] = Pixel(moved, t_s, state, dynamics, los, drag_factor);
    }
    j.col(k) = (side[0] - side[1]) / (2.0 * h);
  }
  return j;
}

Matrix7d ConsiderCovariance(const std::vector<Observation>& observations, const ProblemModel& model,
                            const sim::Vector6<double>& state, double log_drag_factor,
                            double drag_log_sigma, const ErrorModel& error_model,
                            const std::vector<CameraKnowledge>& knowledge) {
  IRTRACK_CHECK(knowledge.size() == model.cameras.size())
      << knowledge.size() << " knowledge entries for " << model.cameras.size() << " cameras";
  // The consider parameters: six per camera whose pose is not exact.
  std::vector<int> first_column(model.cameras.size(), -1);
  std::vector<double> variance;
  for (size_t c = 0; c < knowledge.size(); ++c) {
    if (knowledge[c].IsExact()) continue;
    first_column[c] = static_cast<int>(variance.size());
    for (int k = 0; k < 3; ++k) variance.push_back(knowledge[c].pointing_sigma_rad * knowledge[c].pointing_sigma_rad);
    for (int k = 0; k < 3; ++k) variance.push_back(knowledge[c].position_sigma_m * knowledge[c].position_sigma_m);
  }
  if (variance.empty() || observations.empty()) return Matrix7d::Zero();
  const Eigen::Index n_c = static_cast<Eigen::Index>(variance.size());

  StateParameterization parameterization;
  parameterization.reference = state;
  const Eigen::Index rows = 2 * static_cast<Eigen::Index>(observations.size());
  Eigen::MatrixXd a(rows, kNumParameters + n_c);
  // With the target at each observation time, as the fit has it.
  std::vector<sim::Vector6<double>> states;
  a.leftCols(kNumParameters) =
      WhitenedJacobian(observations, model, state, log_drag_factor, parameterization, &states);
  a.rightCols(n_c).setZero();
  const double drag_factor = std::exp(log_drag_factor);
  for (size_t i = 0; i < observations.size(); ++i) {
    const Observation& o = observations[i];
    const int column = first_column[static_cast<size_t>(o.camera_index)];
    if (column < 0) continue;
    const Eigen::Matrix<double, 2, 6> pose =
        PoseJacobian(model.cameras[static_cast<size_t>(o.camera_index)], o.t_s, states[i], model.dynamics,
                     model.los, drag_factor);
    a.block(2 * static_cast<Eigen::Index>(i), kNumParameters + column, 2, 6) =
        ResidualWhitening(o) * pose;
  }
  if (!error_model.IsWhite()) a = ApplyErrorModel(error_model, observations, a);

  const bool with_drag = model.dynamics.drag.enabled && drag_log_sigma > 0.0;
  const int n = with_drag ? kNumParameters : 6;
  const Eigen::MatrixXd aj = a.leftCols(n);
  Eigen::MatrixXd fisher = aj.transpose() * aj;
  if (with_drag) fisher(6, 6) += 1.0 / (drag_log_sigma * drag_log_sigma);
  const Eigen::MatrixXd cross = aj.transpose() * a.rightCols(n_c);
  // S = F^-1 A' A_c, through a decomposition that tolerates the poorly
  // observed depth of a narrow baseline.
  const Eigen::MatrixXd s = fisher.completeOrthogonalDecomposition().solve(cross);
  const Eigen::VectorXd c = Eigen::Map<const Eigen::VectorXd>(variance.data(), n_c);
  const Eigen::MatrixXd added = s * c.asDiagonal() * s.transpose();
  Matrix7d scaled = Matrix7d::Zero();
  scaled.topLeftCorner(n, n) = added;
  Eigen::Matrix<double, 7, 1> scale;
  scale << parameterization.scale, 1.0;
  return scale.asDiagonal() * scaled * scale.asDiagonal();
}

}  // namespace irtrack::estimate
