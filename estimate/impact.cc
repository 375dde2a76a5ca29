// SPDX-License-Identifier: MIT
#include "estimate/impact.h"

#include <ceres/jet.h>

#include <Eigen/Dense>
#include <boost/math/distributions/chi_squared.hpp>
#include <cmath>

#include "core/units.h"

namespace irtrack::estimate {

namespace {

double Height(const sim::Vector6<double>& x) {
  return sim::EllipsoidHeightApprox(sim::Vector3<double>(x.head<3>()));
}

}  // namespace

double ChiSquareQuantile(double dof, double probability) {
  return boost::math::quantile(boost::math::chi_squared_distribution<double>(dof), probability);
}

double ProbabilityWithinRadius(const Eigen::Matrix2d& covariance, double radius) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(covariance);
  const double l1 = std::max(eig.eigenvalues()[0], 1e-300), l2 = std::max(eig.eigenvalues()[1], 1e-300);
  // P(R) = 1/(2 pi sqrt(l1 l2)) int_0^{2pi} (1 - exp(-R^2 q/2)) / q dtheta,
  // q = cos^2/l1 + sin^2/l2. The integrand is smooth and periodic: the
  // trapezoid rule converges geometrically.
  constexpr int kSteps = 512;
  double sum = 0.0;
  for (int k = 0; k < kSteps; ++k) {
    const double theta = 2.0 * kPi * k / kSteps;
    const double c = std::cos(theta), s = std::sin(theta);
    const double q = c * c / l1 + s * s / l2;
    sum += -std::expm1(-0.5 * radius * radius * q) / q;
  }
  return sum / (kSteps * std::sqrt(l1 * l2));
}

GroundEllipse EllipseFromCovariance(const Eigen::Matrix2d& covariance) {
  GroundEllipse e;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(covariance);
  const Eigen::Vector2d major = eig.eigenvectors().col(1);  // (east, north)
  e.a_m = std::sqrt(std::max(eig.eigenvalues()[1], 0.0));
  e.b_m = std::sqrt(std::max(eig.eigenvalues()[0], 0.0));
  double az = std::atan2(major.x(), major.y());
  if (az < 0.0) az += kPi;
  if (az >= kPi) az -= kPi;
  e.azimuth_rad = az;
  auto radius_for = [&](double p) {
    double lo = 0.0, hi = 10.0 * (e.a_m + e.b_m) + 1e-9;
    for (int i = 0; i < 100; ++i) {
      const double mid = 0.5 * (lo + hi);
      (ProbabilityWithinRadius(covariance, mid) < p ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
  };
  e.cep50_m = radius_for(0.5);
  e.cep90_m = radius_for(0.9);
  return e;
}

Eigen::Vector2d EastNorthOffset(const sim::Geodetic& origin, const Eigen::Vector3d& point) {
  const Eigen::Matrix3d enu = sim::EnuFromEcef(origin.latitude_rad, origin.longitude_rad);
  const Eigen::Vector3d d = enu * (point - sim::EcefFromGeodetic(origin));
  return d.head<2>();
}

ImpactPrediction PredictImpact(double epoch_s, const sim::Vector6<double>& state, double log_drag_factor,
                               const Eigen::Matrix<double, 7, 7>& covariance,
                               const sim::BallisticModel& model, double max_flight_s) {
  const double drag_factor = std::exp(log_drag_factor);
  ImpactPrediction out;
  if (Height(state) <= 0.0) {
    out.failure = "the epoch state is below the ground";
    return out;
  }
  // March in steps of the model's limit until the height turns negative.
  double t = epoch_s;
  sim::Vector6<double> x = state;
  double step = 0.0;
  while (true) {
    step = sim::StepLimit(model, x);
    const sim::Vector6<double> next = sim::Rk4Step(model, x, step, drag_factor);
    if (Height(next) <= 0.0) break;
    x = next;
    t += step;
    if (t - epoch_s > max_flight_s) {
      out.failure = "no impact within " + std::to_string(max_flight_s) + " s of the epoch";
      return out;
    }
  }
  // Bisection on the length of the last step.
  double lo = 0.0, hi = step;
  for (int i = 0; i < 60 && hi - lo > 1e-7; ++i) {
    const double mid = 0.5 * (lo + hi);
    (Height(sim::Rk4Step(model, x, mid, drag_factor)) > 0.0 ? lo : hi) = mid;
  }
  out.t_s = t + 0.5 * (lo + hi);

  // Sensitivities by autodiff of the same propagation.
  using Jet = ceres::Jet<double, 7>;
  sim::Vector6<Jet> xj;
  for (int i = 0; i < 6; ++i) xj[i] = Jet(state[i], i);
  const Jet drag_jet = exp(Jet(log_drag_factor, 6));
  const sim::Vector6<Jet> at = sim::PropagateTo(model, epoch_s, xj, out.t_s, drag_jet);
  Eigen::Matrix<double, 3, 7> j_r;
  for (int i = 0; i < 3; ++i) {
    out.position_ecef[i] = at[i].a;
    out.velocity_ecef[i] = at[3 + i].a;
    j_r.row(i) = at[i].v.transpose();
  }
  out.geodetic = sim::GeodeticFromEcef(out.position_ecef);
  const Eigen::Matrix3d enu = sim::EnuFromEcef(out.geodetic.latitude_rad, out.geodetic.longitude_rad);
  const Eigen::Vector3d n = enu.row(2).transpose();
  const double n_dot_v = n.dot(out.velocity_ecef);
  if (!(n_dot_v < 0.0)) {
    out.failure = "the predicted trajectory does not descend through the surface";
    return out;
  }
  const Eigen::Matrix3d surface = Eigen::Matrix3d::Identity() - out.velocity_ecef * n.transpose() / n_dot_v;
  out.ground_jacobian = enu.topRows<2>() * surface * j_r;
  out.time_jacobian = -(n.transpose() * j_r) / n_dot_v;
  out.covariance_en = out.ground_jacobian * covariance * out.ground_jacobian.transpose();
  out.sigma_t_s = std::sqrt(std::max(0.0, (out.time_jacobian * covariance * out.time_jacobian.transpose())(0, 0)));
  out.ellipse = EllipseFromCovariance(out.covariance_en);
  out.valid = true;
  return out;
}

}  // namespace irtrack::estimate
