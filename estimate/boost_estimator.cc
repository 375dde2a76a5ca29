// SPDX-License-Identifier: MIT
#include "estimate/boost_estimator.h"

#include <ceres/ceres.h>

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <numeric>
#include <sstream>

#include "core/error.h"
#include "core/statistics.h"
#include "core/units.h"
#include "estimate/boost_costs.h"
#include "estimate/measurement_model.h"

namespace irtrack::estimate {

using namespace boost_detail;  // the cost functions (estimate/boost_costs.h)

const std::array<std::string, kNumBoostParams>& BoostParamNames() {
  static const std::array<std::string, kNumBoostParams> names = {
      "launch_north_m",     "launch_east_m",        "launch_time_s",  "azimuth_rad",
      "vertical_rise_s",    "kick_angle_rad",       "depletion_time_s", "exhaust_velocity_mps",
      "burnout_time_s",     "plume_offset_m",       "plume_offset_slope_m_per_km", "log_beta0",
      "sea_level_loss",     "plume_shortening"};
  return names;
}

BoostVector BoostParameterization::DefaultScale() {
  // Steps of O(1) move the plume by a fraction of a pixel (~1 km at GEO).
  BoostVector s;
  s << 1000.0, 1000.0, 1.0, 0.01, 1.0, 0.01, 1.0, 10.0, 0.01, 100.0, 1.0, 0.1, 0.01, 0.1;
  return s;
}

BoostPriors BoostPriors::Generic() {
  // Single-stage ballistic missiles of 300-3000 km range (solid or liquid):
  // vertical rise 4-15 s; kick angles 20-60 deg; lift-off thrust-to-weight
  // 1.5-3; vacuum Isp 220-300 s (ve 2.2-2.9 km/s); lift-off m0 / (C_D S)
  // ~1e4-1e5 kg/m^2; back-pressure loss 0-15 % of vacuum thrust at sea
  // level; a plume centroid ~0-3 km behind the body. Pad, lift-off time and
  // azimuth carry no prior: the data place them.
  BoostPriors p;
  p.mean.setZero();
  p.sigma.setZero();
  p.mean[kVerticalRise] = 8.0;
  p.sigma[kVerticalRise] = 4.0;
  p.mean[kKickAngle] = DegToRad(40.0);
  p.sigma[kKickAngle] = DegToRad(15.0);
  p.initial_accel_mean_mps2 = 2.2 * 9.80665;
  p.initial_accel_sigma_mps2 = 0.7 * 9.80665;
  p.mean[kExhaustVelocity] = 2500.0;
  p.sigma[kExhaustVelocity] = 400.0;
  p.mean[kPlumeOffset] = 1000.0;
  p.sigma[kPlumeOffset] = 2000.0;
  // The slope is nearly degenerate with the lift-off time and the velocity
  // (a centroid further behind is the body earlier), and the absorption's
  // shortening (kPlumeShortening) models the offset's change with height
  // where it is large: held at 0 (0.01 m/km). On 10 seeds of
  // paper_dark_body.yaml (docs/boost.md) a 2 m/km prior gave a median
  // impact error of 30 km, 0.01 m/km 6.3 km; on paper.yaml at 0.05 px, 20
  // m/km gave a CEP50 of 19 km, 0 2.2 km.
  p.mean[kPlumeOffsetSlope] = 0.0;
  p.sigma[kPlumeOffsetSlope] = 0.01;
  p.mean[kLogBeta0] = std::log(4e4);
  p.sigma[kLogBeta0] = 1.0;
  p.mean[kSeaLevelLoss] = 0.08;
  p.sigma[kSeaLevelLoss] = 0.05;
  // k = L sin(g) / H (boost_model.h): plumes of 0.5-3 km, flight-path
  // angles of 30-90 deg and absorber scale heights of 3-8 km give 0.03-1.
  p.mean[kPlumeShortening] = 0.4;
  p.sigma[kPlumeShortening] = 0.4;
  return p;
}

void BoostOptions::Validate() const {
  auto check = [](bool ok, const std::string& what) {
    if (!ok) throw ConfigError("boost estimator: " + what);
  };
  check(std::isfinite(tail_s) && tail_s >= 0.0 && tail_s <= 60.0, "tail_s must be in [0, 60] s");
  check(std::isfinite(tail_skip_s) && tail_skip_s >= 0.0 && tail_skip_s <= 10.0, "tail_skip_s must be in [0, 10] s");
  check(std::isfinite(tail_fit_extra_s) && tail_fit_extra_s >= 0.0 && tail_fit_extra_s <= 60.0,
        "tail_fit_extra_s must be in [0, 60] s");
  check(std::isfinite(max_cutoff_drop_gap_s) && max_cutoff_drop_gap_s >= 0.0,
        "max_cutoff_drop_gap_s must be >= 0");
  check(std::isfinite(min_flux_fraction) && min_flux_fraction >= 0.0 && min_flux_fraction < 1.0,
        "min_flux_fraction must be in [0, 1)");
  check(std::isfinite(body_flux_begin_s) && std::isfinite(body_flux_end_s) && body_flux_begin_s >= 0.0 &&
            body_flux_end_s > body_flux_begin_s,
        "body flux window must be 0 <= begin < end");
  check(std::isfinite(min_burnout_sigma_s) && min_burnout_sigma_s > 0.0, "min_burnout_sigma_s must be > 0");
  check(std::isfinite(trusted_burnout_sigma_s) && trusted_burnout_sigma_s >= 0.0,
        "trusted_burnout_sigma_s must be >= 0");
  check(std::isfinite(plume_axis_profile_lengths) && plume_axis_profile_lengths > 0.0,
        "plume_axis_profile_lengths must be > 0");
  check(std::isfinite(plume_axis_min_sigma_px) && plume_axis_min_sigma_px > 0.0, "plume_axis_min_sigma_px must be > 0");
  check(std::isfinite(model.kick_duration_s) && model.kick_duration_s > 0.0, "kick_duration_s must be > 0");
  check(std::isfinite(model.max_step_s) && model.max_step_s > 0.0 && model.max_step_s <= 5.0,
        "max_step_s must be in (0, 5] s");
  check(max_iterations > 0, "max_iterations must be > 0");
  check(min_observations_per_camera >= 3, "min_observations_per_camera must be >= 3");
  check(std::isfinite(drag_log_sigma) && drag_log_sigma >= 0.0, "drag_log_sigma must be >= 0");
  for (int i = 0; i < kNumBoostParams; ++i) {
    check(std::isfinite(priors.mean[i]) && std::isfinite(priors.sigma[i]) && priors.sigma[i] >= 0.0,
          "prior of " + BoostParamNames()[static_cast<size_t>(i)] + " must be finite with sigma >= 0");
  }
}

namespace {

using Clock = std::chrono::steady_clock;

// W = L^-1 with covariance = L L^T (W^T W = covariance^-1).
Eigen::Matrix3d SqrtInformationOf3(const Eigen::Matrix3d& covariance) {
  const Eigen::Matrix3d l = covariance.llt().matrixL();
  return l.inverse();
}

// Triangulated points against the model's plume centroid (initialisation).
struct PointFitCost {
  const BoostModelConfig* model;
  const BoostParameterization* parameterization;
  std::vector<double> times;
  std::vector<PlumeSight> shares;
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Matrix3d> whitening;

  template <typename T>
  bool operator()(const T* p, T* residuals) const {
    std::vector<BodyKinematics<T>> k;
    if (!PlumeKinematics(*model, *parameterization, p, times, shares, &k)) return false;
    for (size_t i = 0; i < points.size(); ++i) {
      const sim::Vector3<T> e = whitening[i].cast<T>() * (k[i].position - points[i].cast<T>());
      for (int r = 0; r < 3; ++r) residuals[3 * i + static_cast<size_t>(r)] = e[r];
    }
    return true;
  }
};

// The generic nominal flight placed through the first triangulated point.
BoostVector PlaceNominalFlight(const std::vector<TriangulatedPoint>& points, const BoostPriors& priors,
                               double burnout_time_s, BoostModelConfig* model) {
  const sim::Geodetic first = sim::GeodeticFromEcef(points.front().position_ecef);
  model->reference = sim::Geodetic{first.latitude_rad, first.longitude_rad, model->pad_height_m};
  const Eigen::Matrix3d enu = sim::EnuFromEcef(first.latitude_rad, first.longitude_rad);
  // The ground track's heading: the points' horizontal motion (first to last
  // third, robust to the noisy depth of single points).
  const size_t n = points.size();
  Eigen::Vector3d early = Eigen::Vector3d::Zero(), late = Eigen::Vector3d::Zero();
  const size_t third = std::max<size_t>(1, n / 3);
  for (size_t i = 0; i < third; ++i) early += points[i].position_ecef / static_cast<double>(third);
  for (size_t i = n - third; i < n; ++i) late += points[i].position_ecef / static_cast<double>(third);
  const Eigen::Vector3d move = enu * (late - early);
  BoostVector phi = priors.mean;
  phi[kLaunchNorth] = 0.0;
  phi[kLaunchEast] = 0.0;
  phi[kLaunchTime] = 0.0;
  phi[kAzimuth] = std::atan2(move.x(), move.y());
  phi[kBurnoutTime] = burnout_time_s;
  // The nominal mass depletion after lift-off: ve / a0 of the priors' means,
  // at least 1.25 burn times (a flight that has propellant to burn).
  const double depletion_tau_s =
      std::max(priors.mean[kExhaustVelocity] / priors.initial_accel_mean_mps2, 1.25 * burnout_time_s);
  // The nominal flight from the reference pad at t0 = 0 until it reaches
  // the first point's height (sampled every 0.5 s up to the burn-out).
  std::array<double, kNumBoostParams> values;
  for (int i = 0; i < kNumBoostParams; ++i) values[static_cast<size_t>(i)] = phi[i];
  // Two passes: the first with lift-off at t = 0, the second with the
  // lift-off the first placed (the burn-out comes that much sooner after it).
  double tau_star = 0.5 * burnout_time_s;
  double launch_guess_s = 0.0;
  Eigen::Vector2d offset_en = Eigen::Vector2d::Zero();
  for (int pass = 0; pass < 2; ++pass) {
    const double tau_burnout = burnout_time_s - launch_guess_s;
    values[kLaunchTime] = 0.0;
    values[kBurnoutTime] = tau_burnout;
    values[kDepletionTime] = depletion_tau_s;
    const BoostFlight<double> flight(*model, values);
    std::vector<double> times;
    for (double t = 1.0; t < tau_burnout; t += 0.5) times.push_back(t);
    std::vector<BodyKinematics<double>> k;
    if (times.empty() || !flight.Kinematics(times, &k)) break;
    const Eigen::Vector3d pad = flight.pad().position;
    for (size_t i = 0; i < k.size(); ++i) {
      if (sim::EllipsoidHeightApprox(k[i].position) >= first.height_m || i + 1 == k.size()) {
        tau_star = times[i];
        offset_en = (enu * (k[i].position - pad)).head<2>();
        break;
      }
    }
    launch_guess_s = points.front().t_s - tau_star;
  }
  phi[kLaunchTime] = points.front().t_s - tau_star;
  phi[kDepletionTime] = phi[kLaunchTime] + depletion_tau_s;
  phi[kLaunchEast] = -offset_en.x();
  phi[kLaunchNorth] = -offset_en.y();
  phi[kBurnoutTime] = burnout_time_s;
  return phi;
}

// Adds the boost prior, sets up and solves a problem with one block.
void SolveWith(ceres::Problem* problem, int max_iterations, ceres::Solver::Summary* summary) {
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = max_iterations;
  options.function_tolerance = 1e-10;
  options.gradient_tolerance = 1e-12;
  options.parameter_tolerance = 1e-10;
  options.num_threads = 1;
  options.logging_type = ceres::SILENT;
  ceres::Solve(options, problem, summary);
}

// The triangulated-point fit of step 1 (placement, then everything).
BoostVector FitToPoints(const std::vector<TriangulatedPoint>& points, const BoostVector& start,
                        const BoostOptions& options, const BoostModelConfig& model,
                        const BoostParameterization& parameterization) {
  auto* cost = new PointFitCost;
  cost->model = &model;
  cost->parameterization = &parameterization;
  for (const TriangulatedPoint& point : points) {
    cost->times.push_back(point.t_s);
    cost->shares.push_back(PlumeSight{});  // clear air: a start only
    cost->points.push_back(point.position_ecef);
    cost->whitening.push_back(SqrtInformationOf3(point.covariance));
  }
  BoostVector p = parameterization.Parameters(start);
  ceres::Problem problem;
  problem.AddResidualBlock(
      new ceres::AutoDiffCostFunction<PointFitCost, ceres::DYNAMIC, kNumBoostParams>(
          cost, 3 * static_cast<int>(points.size())),
      nullptr, p.data());
  problem.AddResidualBlock(new BoostPriorResidual(options.priors, parameterization), nullptr, p.data());
  AddInitialAccelPrior(&problem, options.priors, &parameterization, p.data());
  ceres::Solver::Summary summary;
  // Placement only: pad, lift-off time and azimuth.
  std::vector<int> fixed;
  for (int i = 0; i < kNumBoostParams; ++i) {
    if (i != kLaunchNorth && i != kLaunchEast && i != kLaunchTime && i != kAzimuth) fixed.push_back(i);
  }
  problem.SetManifold(p.data(), new ceres::SubsetManifold(kNumBoostParams, fixed));
  SolveWith(&problem, options.initial.max_iterations, &summary);
  problem.SetManifold(p.data(), nullptr);
  SolveWith(&problem, options.initial.max_iterations, &summary);
  return parameterization.reference + parameterization.scale.cwiseProduct(p);
}

// Inverse of a symmetric positive semi-definite matrix through its
// eigen-decomposition (near-zero eigenvalues dropped) and its reciprocal
// condition number.
BoostMatrix SymmetricInverse(const BoostMatrix& h, double* reciprocal_condition) {
  Eigen::SelfAdjointEigenSolver<BoostMatrix> eig(h);
  const BoostVector values = eig.eigenvalues();
  const double largest = values.maxCoeff();
  *reciprocal_condition = largest > 0.0 ? std::max(0.0, values.minCoeff()) / largest : 0.0;
  BoostVector inverse = BoostVector::Zero();
  for (int i = 0; i < kNumBoostParams; ++i) {
    if (values[i] > 1e-15 * largest) inverse[i] = 1.0 / values[i];
  }
  return eig.eigenvectors() * inverse.asDiagonal() * eig.eigenvectors().transpose();
}

}  // namespace

bool PredictBoostPixel(const BoostModelConfig& model, const BoostVector& phi,
                       const std::vector<sim::SatelliteCamera>& cameras, const sim::LosOptions& los,
                       const std::vector<Observation>& observations, const std::vector<PlumeSight>& plume_share,
                       std::vector<Eigen::Vector2d>* pixels) {
  std::vector<size_t> order(observations.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return observations[a].t_s < observations[b].t_s; });
  std::vector<double> times;
  std::vector<PlumeSight> shares;
  for (const size_t i : order) {
    times.push_back(observations[i].t_s);
    shares.push_back(plume_share[i]);
  }
  BoostParameterization identity;
  identity.reference.setZero();
  identity.scale.setOnes();
  std::vector<BodyKinematics<double>> k;
  if (!PlumeKinematics(model, identity, phi.data(), times, shares, &k)) return false;
  pixels->assign(observations.size(), Eigen::Vector2d::Zero());
  for (size_t j = 0; j < order.size(); ++j) {
    const Observation& o = observations[order[j]];
    double px[2];
    if (!PredictPixelFromKinematics(cameras[static_cast<size_t>(o.camera_index)], o.t_s, k[j].position,
                                    k[j].velocity, k[j].acceleration, los, px)) {
      return false;
    }
    (*pixels)[order[j]] = Eigen::Vector2d(px[0], px[1]);
  }
  return true;
}

BoostEstimate EstimateBoost(const std::vector<Observation>& observations_in,
                            const std::vector<PlumeSight>& plume_share_in,
                            const std::vector<sim::SatelliteCamera>& cameras, const sim::LosOptions& los,
                            const sim::BallisticModel& impact_dynamics, double burnout_time_s,
                            double burnout_sigma_s, const BoostOptions& options_in) {
  options_in.Validate();
  IRTRACK_CHECK(plume_share_in.size() == observations_in.size()) << "one plume share per observation";
  const auto t_start = Clock::now();
  BoostEstimate out;
  BoostOptions options = options_in;
  // The burn-out prior: its mean, one light time before the detector's
  // time, once the track is triangulated (below).
  options.priors.sigma[kBurnoutTime] = std::max(burnout_sigma_s, options.min_burnout_sigma_s);

  // Time order (the cache walks the flight forward).
  std::vector<size_t> order(observations_in.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return observations_in[a].t_s < observations_in[b].t_s; });
  for (const size_t i : order) {
    out.observations.push_back(observations_in[i]);
    out.plume_share.push_back(plume_share_in[i]);
  }
  const std::vector<Observation>& observations = out.observations;
  BoostSummary& summary = out.summary;
  summary.num_observations = static_cast<int>(observations.size());
  summary.observations_per_camera = CountPerCamera(observations, cameras.size());
  auto fail = [&](const std::string& why) {
    summary.failure = why;
    summary.solve_time_s = std::chrono::duration<double>(Clock::now() - t_start).count();
    return out;
  };
  int seeing = 0;
  for (const int n : summary.observations_per_camera) seeing += n >= options.min_observations_per_camera ? 1 : 0;
  if (seeing < 2) {
    return fail("too few plume observations: need at least " + std::to_string(options.min_observations_per_camera) +
                " in each of two cameras before burn-out + " + std::to_string(options.tail_s) + " s");
  }

  // 1. Triangulation and the start.
  InitialGuessOptions triangulation = options.initial;
  const std::vector<TriangulatedPoint> points = TriangulateTracks(observations, cameras, triangulation);
  if (points.size() < 5) {
    return fail("the plume track triangulates to " + std::to_string(points.size()) +
                " points (need 5: the cameras must see the boost at the same time)");
  }
  // The detector saw the cut-off one light time (~0.125 s from GEO) after
  // it happened; the model's times are the target's own.
  double light_time_s = 0.0;
  for (const sim::SatelliteCamera& camera : cameras) {
    light_time_s += (camera.position_ecef - points.back().position_ecef).norm() / kSpeedOfLight /
                    static_cast<double>(cameras.size());
  }
  const double burnout_emit_s = burnout_time_s - light_time_s;
  options.priors.mean[kBurnoutTime] = burnout_emit_s;
  BoostModelConfig& model = out.model;
  model = options.model;
  BoostVector start = PlaceNominalFlight(points, options.priors, burnout_emit_s, &model);
  BoostParameterization parameterization;
  parameterization.reference = start;
  try {
    start = FitToPoints(points, start, options, model, parameterization);
  } catch (const std::exception& e) {
    return fail(std::string("initialisation failed: ") + e.what());
  }
  parameterization.reference = start;

  // 2. The pixel fit, twice: first with the burn-out time loose
  // (release_burnout_sigma_s: the track's kinematics place the cut-off),
  // then with the detector's prior if the two agree (within
  // release_burnout_z of their combined sigma). A detector that timed the
  // drop of a plume into a glowing body late does not drag the fit away.
  std::vector<double> times;
  std::vector<PlumeSight> shares;
  for (size_t i = 0; i < observations.size(); ++i) {
    times.push_back(observations[i].t_s);
    shares.push_back(out.plume_share[i]);
  }
  // The plume's measured length (the detector's plume axis): the offset's
  // own measurement, which the centroids alone trade with the time along
  // the track.
  const double lbar = TruncatedExponentialMean(options.plume_axis_profile_lengths);
  const std::vector<double> axis_sigma =
      options.plume_axis ? AxisSigmas(observations, out.plume_share, cameras.size(), options.plume_axis_min_sigma_px)
                         : std::vector<double>(cameras.size(), 0.0);
  auto uses_axis = [&](size_t i) {
    return HasBoostAxis(observations[i], out.plume_share[i]) &&
           axis_sigma[static_cast<size_t>(observations[i].camera_index)] > 0.0;
  };
  auto axis_residual = [&](size_t i, const BoostTrajectoryCache* cache) {
    const Observation& o = observations[i];
    return new BoostAxisResidual(&cameras[static_cast<size_t>(o.camera_index)], &los, cache, &model, &parameterization,
                                 i, o, out.plume_share[i], lbar, axis_sigma[static_cast<size_t>(o.camera_index)]);
  };
  auto solve = [&](const BoostPriors& priors, ceres::Solver::Summary* solver_summary) {
    BoostVector p = BoostVector::Zero();
    BoostTrajectoryCache cache(&model, &parameterization, times, shares, p.data());
    ceres::Problem::Options problem_options;
    problem_options.evaluation_callback = &cache;
    ceres::Problem problem(problem_options);
    for (size_t i = 0; i < observations.size(); ++i) {
      const Observation& o = observations[i];
      auto* residual = new BoostPixelResidual(&cameras[static_cast<size_t>(o.camera_index)], &los, &cache, i, o);
      ceres::LossFunction* loss =
          options.robust_loss_sigma > 0.0 ? new ceres::HuberLoss(options.robust_loss_sigma) : nullptr;
      problem.AddResidualBlock(residual, loss, p.data());
      if (uses_axis(i)) {
        problem.AddResidualBlock(
            axis_residual(i, &cache),
            options.robust_loss_sigma > 0.0 ? new ceres::HuberLoss(options.robust_loss_sigma) : nullptr, p.data());
      }
    }
    problem.AddResidualBlock(new BoostPriorResidual(priors, parameterization), nullptr, p.data());
    AddInitialAccelPrior(&problem, priors, &parameterization, p.data());
    SolveWith(&problem, options.max_iterations, solver_summary);
    double burnout_sigma_s = 0.0;
    if (solver_summary->IsSolutionUsable()) {
      // The cut-off's sigma at the solution (robustified Jacobian, priors
      // included).
      ceres::CRSMatrix crs;
      double cost = 0.0;
      if (problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, nullptr, &crs)) {
        Eigen::MatrixXd j = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
        for (int r = 0; r < crs.num_rows; ++r) {
          for (int k = crs.rows[static_cast<size_t>(r)]; k < crs.rows[static_cast<size_t>(r) + 1]; ++k) {
            j(r, crs.cols[static_cast<size_t>(k)]) = crs.values[static_cast<size_t>(k)];
          }
        }
        double rcond = 0.0;
        const BoostMatrix c = SymmetricInverse(j.transpose() * j, &rcond);
        burnout_sigma_s = parameterization.scale[kBurnoutTime] * std::sqrt(std::max(0.0, c(kBurnoutTime, kBurnoutTime)));
      }
      parameterization.reference = parameterization.reference + parameterization.scale.cwiseProduct(p);
    }
    return burnout_sigma_s;
  };
  BoostPriors loose = options.priors;
  loose.sigma[kBurnoutTime] = std::max(options.release_burnout_sigma_s, options.priors.sigma[kBurnoutTime]);
  // A cut-off the detector timed inside its frame (sigma <= trusted_burnout_
  // sigma_s) is held from the start: the kinematics' disagreement with it
  // is then the model's error (the plume offset trades with the time along
  // the track), not the detector's.
  const bool trusted = burnout_sigma_s <= options.trusted_burnout_sigma_s;
  const BoostPriors& first = trusted ? options.priors : loose;
  ceres::Solver::Summary solver_summary;
  double kinematic_sigma_s = solve(first, &solver_summary);
  int iterations = static_cast<int>(solver_summary.iterations.size()) - 1;
  summary.initial_cost = solver_summary.initial_cost;
  if (!solver_summary.IsSolutionUsable()) return fail("the boost fit failed: " + solver_summary.message);
  // Variance components: a saturated plume's centroid sigmas are the
  // detector's noise alone, not the errors the fit sees (its shape, the
  // smear). Each camera's whitened residuals' robust spread (1.4826 x
  // median |r|), when above 1, scales that camera's covariances, and the
  // loose fit is repeated: the Huber threshold is in sigmas that mean
  // something, and the covariance counts what the residuals show.
  summary.camera_sigma_scale.assign(cameras.size(), 1.0);
  if (options.scale_covariance_by_residuals) {
    std::vector<Eigen::Vector2d> pixels;
    if (PredictBoostPixel(model, parameterization.reference, cameras, los, observations, out.plume_share, &pixels)) {
      bool scaled = false;
      for (size_t c = 0; c < cameras.size(); ++c) {
        std::vector<double> r;
        for (size_t i = 0; i < observations.size(); ++i) {
          if (observations[i].camera_index != static_cast<int>(c)) continue;
          const Eigen::Vector2d w = ResidualWhitening(observations[i]) * (pixels[i] - observations[i].pixel);
          r.push_back(std::abs(w[0]));
          r.push_back(std::abs(w[1]));
        }
        if (r.size() < 10) continue;
        const double spread = 1.4826 * UpperMedian(r);
        if (spread > 1.0) {
          summary.camera_sigma_scale[c] = spread;
          for (Observation& o : out.observations) {
            if (o.camera_index == static_cast<int>(c)) o.covariance *= spread * spread;
          }
          scaled = true;
        }
      }
      if (scaled) {
        kinematic_sigma_s = solve(first, &solver_summary);
        iterations += static_cast<int>(solver_summary.iterations.size()) - 1;
        if (!solver_summary.IsSolutionUsable()) return fail("the boost fit failed: " + solver_summary.message);
      }
    }
  }
  const double kinematic_burnout_s = parameterization.reference[kBurnoutTime];
  // The loose fit's cut-off still leans on its loose prior; its sigma is
  // that of the kinematics (and the prior), against the detector's.
  const double z = (kinematic_burnout_s - options.priors.mean[kBurnoutTime]) /
                   std::hypot(options.priors.sigma[kBurnoutTime], kinematic_sigma_s);
  BoostPriors used = options.priors;
  if (trusted) {
    // Solved with the detector's prior above.
  } else if (std::abs(z) <= options.release_burnout_z) {
    solve(options.priors, &solver_summary);
    iterations += static_cast<int>(solver_summary.iterations.size()) - 1;
    if (!solver_summary.IsSolutionUsable()) return fail("the boost fit failed: " + solver_summary.message);
  } else {
    used = loose;
    char note[256];
    std::snprintf(note, sizeof(note),
                  "the detector's burn-out (%.3f s, target time) is %.1f sigma from the track's kinematics "
                  "(%.3f s): its prior was released to %.2f s",
                  options.priors.mean[kBurnoutTime], z, kinematic_burnout_s, loose.sigma[kBurnoutTime]);
    summary.burnout_note = note;
  }
  summary.iterations = iterations;
  summary.final_cost = solver_summary.final_cost;
  summary.message = solver_summary.message + (summary.burnout_note.empty() ? "" : "; " + summary.burnout_note);
  summary.converged = solver_summary.termination_type == ceres::CONVERGENCE;
  options.priors = used;
  BoostVector p = BoostVector::Zero();
  BoostTrajectoryCache cache(&model, &parameterization, times, shares, p.data());

  // 3. Jacobian, residuals and covariance at the estimate.
  cache.PrepareForEvaluation(true, true);
  if (!cache.valid()) return fail("the boost fit ended on parameters that make no flight");
  Eigen::Index n_axes = 0;
  for (size_t i = 0; i < observations.size(); ++i) n_axes += uses_axis(i) ? 1 : 0;
  const Eigen::Index n_rows = 2 * static_cast<Eigen::Index>(observations.size());
  Eigen::MatrixXd jacobian(n_rows + 2 * n_axes, kNumBoostParams);
  double chi2 = 0.0, sum_px2 = 0.0, axis_chi2 = 0.0;
  // Whitened residual sequences per camera and component (pixel u, v and
  // axis u, v), in time order, for their correlation time.
  std::vector<std::array<std::vector<double>, 4>> sequences(cameras.size());
  for (size_t i = 0, row = static_cast<size_t>(n_rows); i < observations.size(); ++i) {
    if (!uses_axis(i)) continue;
    std::unique_ptr<BoostAxisResidual> residual(axis_residual(i, &cache));
    double r[2];
    double j[2 * kNumBoostParams];
    double* jacobians[1] = {j};
    const double* parameters[1] = {p.data()};
    if (!residual->Evaluate(parameters, r, jacobians)) return fail("target behind a camera at the estimate");
    jacobian.block(static_cast<Eigen::Index>(row), 0, 2, kNumBoostParams) =
        Eigen::Map<Eigen::Matrix<double, 2, kNumBoostParams, Eigen::RowMajor>>(j);
    axis_chi2 += r[0] * r[0] + r[1] * r[1];
    auto& seq = sequences[static_cast<size_t>(observations[i].camera_index)];
    seq[2].push_back(r[0]);
    seq[3].push_back(r[1]);
    row += 2;
  }
  summary.num_plume_axes = static_cast<int>(n_axes);
  summary.plume_axis_rms_normalized = n_axes > 0 ? std::sqrt(axis_chi2 / static_cast<double>(2 * n_axes)) : 0.0;
  out.residuals_px.resize(observations.size());
  for (size_t i = 0; i < observations.size(); ++i) {
    BoostPixelResidual residual(&cameras[static_cast<size_t>(observations[i].camera_index)], &los, &cache, i,
                                observations[i]);
    double r[2];
    double j[2 * kNumBoostParams];
    double* jacobians[1] = {j};
    const double* parameters[1] = {p.data()};
    if (!residual.Evaluate(parameters, r, jacobians)) return fail("target behind a camera at the estimate");
    jacobian.block(2 * static_cast<Eigen::Index>(i), 0, 2, kNumBoostParams) =
        Eigen::Map<Eigen::Matrix<double, 2, kNumBoostParams, Eigen::RowMajor>>(j);
    chi2 += r[0] * r[0] + r[1] * r[1];
    auto& seq = sequences[static_cast<size_t>(observations[i].camera_index)];
    seq[0].push_back(r[0]);
    seq[1].push_back(r[1]);
    const Eigen::Matrix2d w = ResidualWhitening(observations[i]);
    out.residuals_px[i] = w.inverse() * Eigen::Vector2d(r[0], r[1]);
    sum_px2 += out.residuals_px[i].squaredNorm();
  }
  const double dof = std::max(1.0, static_cast<double>(n_rows + 2 * n_axes - kNumBoostParams));
  summary.rms_residual_px = std::sqrt(sum_px2 / static_cast<double>(n_rows));
  summary.rms_normalized = std::sqrt(chi2 / static_cast<double>(n_rows));
  summary.reduced_chi2 = (chi2 + axis_chi2) / dof;
  BoostMatrix information = jacobian.transpose() * jacobian;
  for (int i = 0; i < kNumBoostParams; ++i) {
    if (options.priors.sigma[i] > 0.0) {
      const double s = parameterization.scale[i] / options.priors.sigma[i];
      information(i, i) += s * s;
    }
  }
  {
    const Eigen::Matrix<double, 1, kNumBoostParams> row = InitialAccelPriorRow(options.priors, &parameterization, p.data());
    information += row.transpose() * row;
  }
  const BoostMatrix crlb_scaled = SymmetricInverse(information, &summary.reciprocal_condition);
  if (summary.reciprocal_condition < 1e-16) {
    return fail("degenerate geometry: the boost fit's information has reciprocal condition " +
                std::to_string(summary.reciprocal_condition));
  }
  // A model that is not the truth's leaves residuals correlated in time:
  // n of them carry the information of n / tau independent ones. The
  // covariance is scaled by the row-weighted mean of the sequences'
  // correlation times (when above 1), besides the reduced chi-square.
  double weighted_tau = 0.0, weight = 0.0;
  for (const auto& camera_sequences : sequences) {
    for (const std::vector<double>& x : camera_sequences) {
      weighted_tau += static_cast<double>(x.size()) * std::max(1.0, IntegratedCorrelationTime(x));
      weight += static_cast<double>(x.size());
    }
  }
  summary.correlation_time_samples = weight > 0.0 ? weighted_tau / weight : 1.0;
  summary.covariance_scale =
      options.scale_covariance_by_residuals ? std::max(1.0, summary.reduced_chi2) : 1.0;
  if (options.scale_covariance_by_correlation) summary.covariance_scale *= summary.correlation_time_samples;
  const BoostMatrix scale = parameterization.scale.asDiagonal();
  out.crlb = scale * crlb_scaled * scale;
  out.covariance = summary.covariance_scale * out.crlb;
  out.parameters = parameterization.reference + parameterization.scale.cwiseProduct(p);

  // 4. Launch point, burn-out state and impact.
  const BoostVector& phi = out.parameters;
  double lat = 0.0, lon = 0.0;
  PadLatLon(model, phi[kLaunchNorth], phi[kLaunchEast], &lat, &lon);
  out.launch = sim::Geodetic{lat, lon, model.pad_height_m};
  // East, north order for the ground ellipse.
  Eigen::Matrix2d en;
  en << out.covariance(kLaunchEast, kLaunchEast), out.covariance(kLaunchEast, kLaunchNorth),
      out.covariance(kLaunchNorth, kLaunchEast), out.covariance(kLaunchNorth, kLaunchNorth);
  out.launch_covariance_en = en;
  out.launch_ellipse = EllipseFromCovariance(en);
  out.launch_time_s = phi[kLaunchTime];
  out.launch_time_sigma_s = std::sqrt(out.covariance(kLaunchTime, kLaunchTime));
  out.burnout_time_s = phi[kBurnoutTime];
  out.burnout_time_sigma_s = std::sqrt(out.covariance(kBurnoutTime, kBurnoutTime));

  BoostJet pj[kNumBoostParams];
  for (int i = 0; i < kNumBoostParams; ++i) pj[i] = BoostJet(p[i], i);
  std::vector<BodyKinematics<BoostJet>> unused;
  sim::Vector6<BoostJet> burnout;
  if (!PlumeKinematics(model, parameterization, pj, times, shares, &unused, &burnout)) {
    return fail("the boost fit ended on parameters that make no flight");
  }
  Eigen::Matrix<double, 6, kNumBoostParams> g;
  for (int r = 0; r < 6; ++r) {
    out.burnout_state[r] = burnout[r].a;
    g.row(r) = burnout[r].v.transpose();
  }
  out.burnout_covariance.setZero();
  out.burnout_crlb.setZero();
  out.burnout_covariance.topLeftCorner<6, 6>() = summary.covariance_scale * g * crlb_scaled * g.transpose();
  out.burnout_crlb.topLeftCorner<6, 6>() = g * crlb_scaled * g.transpose();
  const double q_variance = options.drag_log_sigma * options.drag_log_sigma;
  out.burnout_covariance(6, 6) = q_variance;
  out.burnout_crlb(6, 6) = q_variance;
  out.impact = PredictImpact(out.burnout_time_s, out.burnout_state, 0.0, out.burnout_covariance, impact_dynamics);
  if (out.impact.valid) {
    out.crlb_impact_ellipse = EllipseFromCovariance(out.impact.ground_jacobian * out.burnout_crlb *
                                                    out.impact.ground_jacobian.transpose());
  }
  summary.solve_time_s = std::chrono::duration<double>(Clock::now() - t_start).count();
  if (!out.impact.valid) summary.failure = "no impact from the burn-out state: " + out.impact.failure;
  return out;
}

}  // namespace irtrack::estimate
