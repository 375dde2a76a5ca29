// SPDX-License-Identifier: MIT
// The generic powered-flight model and the boost-phase fit: integration
// convergence, a fit to the model's own observations (exact recovery), a
// fit to the truth simulator's plume track (the generic model against a
// vehicle it has never seen: lift, attitude lag, a Mach-dependent C_D and
// back-pressure that the model does not have), honest covariances over
// noisy draws, and no oracle (the scenario's vehicle does not enter).
#include "estimate/boost_estimator.h"

#include <gtest/gtest.h>

#include <random>

#include "core/units.h"
#include "estimate/boost_observations.h"
#include "estimate/boost_run.h"
#include "estimate/measurement_model.h"
#include "tests/estimate/estimate_fixture.h"

namespace irtrack::estimate {
namespace {

using testutil::PaperWorld;

// A flight of the generic model close to paper.yaml's vehicle.
BoostVector ReferenceParameters() {
  BoostVector phi;
  phi[kLaunchNorth] = 2000.0;
  phi[kLaunchEast] = -3000.0;
  phi[kLaunchTime] = 1.5;
  phi[kAzimuth] = DegToRad(45.0);
  phi[kVerticalRise] = 8.0;
  phi[kKickAngle] = DegToRad(35.0);
  phi[kDepletionTime] = 1.5 + 2550.0 / 24.0;  // a0 = 24 m/s^2
  phi[kExhaustVelocity] = 2550.0;
  phi[kBurnoutTime] = 81.5;
  phi[kPlumeOffset] = 1500.0;
  phi[kPlumeOffsetSlope] = 0.0;  // the generic prior holds it at 0
  phi[kLogBeta0] = std::log(5e4);
  phi[kSeaLevelLoss] = 0.1;
  phi[kPlumeShortening] = 0.4;   // seen in clear air here (depth 0): the prior's mean
  return phi;
}

BoostModelConfig PaperPadModel() {
  BoostModelConfig model;
  model.reference = sim::GeodeticFromDegrees(36.0, 2.0, 0.0);
  return model;
}

// Observations of both paper cameras at their frame times in [t0, t1].
std::vector<Observation> FrameObservations(double t0, double t1, double sigma_px) {
  std::vector<Observation> out;
  const auto& world = PaperWorld();
  for (size_t c = 0; c < world.cameras.size(); ++c) {
    const sim::SatelliteCamera& camera = world.cameras[c];
    for (long long k = 0; k < camera.num_frames; ++k) {
      const double t = camera.FrameTime(k);
      if (t < t0 || t > t1) continue;
      Observation o;
      o.camera_index = static_cast<int>(c);
      o.t_s = t;
      o.covariance = sigma_px * sigma_px * Eigen::Matrix2d::Identity();
      out.push_back(o);
    }
  }
  std::stable_sort(out.begin(), out.end(), [](const Observation& a, const Observation& b) { return a.t_s < b.t_s; });
  return out;
}

TEST(BoostFlight, IntegrationConvergesAtTheDefaultStep) {
  const BoostVector phi = ReferenceParameters();
  std::array<double, kNumBoostParams> values;
  for (int i = 0; i < kNumBoostParams; ++i) values[static_cast<size_t>(i)] = phi[i];
  BoostModelConfig coarse = PaperPadModel();
  BoostModelConfig fine = coarse;
  fine.max_step_s = 0.02;
  const std::vector<double> times = {30.0, 60.0, 81.0, 84.0};
  std::vector<BodyKinematics<double>> a, b;
  sim::Vector6<double> bo_a, bo_b;
  ASSERT_TRUE(BoostFlight<double>(coarse, values).Kinematics(times, &a, &bo_a));
  ASSERT_TRUE(BoostFlight<double>(fine, values).Kinematics(times, &b, &bo_b));
  for (size_t i = 0; i < times.size(); ++i) {
    // RK4 at 0.5 s against 0.02 s (measured: 9 mm, 2.2e-4 m/s at burn-out):
    // 1e-5 px at GEO, far below any centroid error.
    EXPECT_LT((a[i].position - b[i].position).norm(), 2e-2) << "t = " << times[i];
    EXPECT_LT((a[i].velocity - b[i].velocity).norm(), 1e-3) << "t = " << times[i];
  }
  EXPECT_LT((bo_a - bo_b).head<3>().norm(), 2e-2);
  // A plausible boost: burn-out above 50 km at a few km/s.
  EXPECT_GT(sim::EllipsoidHeightApprox(sim::Vector3<double>(bo_a.head<3>())), 50e3);
  EXPECT_GT(bo_a.tail<3>().norm(), 2500.0);
}

TEST(BoostFlight, RejectsFlightsThatRunOutOfPropellant) {
  BoostVector phi = ReferenceParameters();
  phi[kDepletionTime] = 70.0;  // the mass would run out before the 81.5 s cut-off
  std::array<double, kNumBoostParams> values;
  for (int i = 0; i < kNumBoostParams; ++i) values[static_cast<size_t>(i)] = phi[i];
  std::vector<BodyKinematics<double>> k;
  EXPECT_FALSE(BoostFlight<double>(PaperPadModel(), values).Kinematics({50.0}, &k));
}

// Observations made by the model itself, with noise of sigma_px.
std::vector<Observation> ModelObservations(const BoostVector& phi, double sigma_px, std::mt19937_64* rng) {
  std::vector<Observation> obs = FrameObservations(38.0, 84.0, sigma_px);
  const std::vector<PlumeSight> shares(obs.size());
  std::vector<Eigen::Vector2d> pixels;
  EXPECT_TRUE(PredictBoostPixel(PaperPadModel(), phi, PaperWorld().cameras, PaperWorld().file.sim.line_of_sight,
                                obs, shares, &pixels));
  std::normal_distribution<double> noise(0.0, sigma_px);
  for (size_t i = 0; i < obs.size(); ++i) {
    obs[i].pixel = pixels[i];
    if (sigma_px > 0.0) obs[i].pixel += Eigen::Vector2d(noise(*rng), noise(*rng));
  }
  return obs;
}

BoostOptions TestOptions() {
  BoostOptions options;
  options.drag_log_sigma = 0.3;
  return options;
}

sim::BallisticModel ImpactDynamics() {
  sim::BallisticModel model;
  model.drag = sim::DragModel::FromBallisticCoefficient(12000.0);
  return model;
}

TEST(EstimateBoost, RecoversTheModelsOwnFlightFromPerfectObservations) {
  const BoostVector truth = ReferenceParameters();
  std::mt19937_64 rng(1);
  std::vector<Observation> obs = ModelObservations(truth, 0.0, &rng);
  for (Observation& o : obs) o.covariance = 0.05 * 0.05 * Eigen::Matrix2d::Identity();
  const std::vector<PlumeSight> shares(obs.size());
  // Priors centred on the truth: the plume offset and the lift-off time
  // are nearly one direction (a centroid behind the body is the body a
  // little earlier), which the priors settle, so only priors at the truth
  // let perfect data give the truth back exactly.
  BoostOptions options = TestOptions();
  for (int i = 0; i < kNumBoostParams; ++i) {
    if (options.priors.sigma[i] > 0.0) options.priors.mean[i] = truth[i];
  }
  options.priors.initial_accel_mean_mps2 = 24.0;
  // The detector's burn-out (reception time: one light time late).
  const BoostEstimate e = EstimateBoost(obs, shares, PaperWorld().cameras, PaperWorld().file.sim.line_of_sight,
                                        ImpactDynamics(), truth[kBurnoutTime] + 0.125, 0.03, options);
  ASSERT_TRUE(e.summary.IsUsable()) << e.summary.failure;
  EXPECT_LT(e.summary.rms_residual_px, 1e-4);
  // The pad: the fit's reference differs from the test's, so compare the
  // geodetic points.
  double lat = 0.0, lon = 0.0;
  PadLatLon(PaperPadModel(), truth[kLaunchNorth], truth[kLaunchEast], &lat, &lon);
  const sim::Geodetic true_pad{lat, lon, 0.0};
  EXPECT_LT(sim::GeodesicInverse(e.launch, true_pad).distance_m, 5.0);
  EXPECT_NEAR(e.launch_time_s, truth[kLaunchTime], 0.02);
  EXPECT_NEAR(e.burnout_time_s, truth[kBurnoutTime], 2e-3);
  EXPECT_NEAR(e.parameters[kPlumeOffset], truth[kPlumeOffset], 20.0);
  std::array<double, kNumBoostParams> values;
  for (int i = 0; i < kNumBoostParams; ++i) values[static_cast<size_t>(i)] = truth[i];
  std::vector<BodyKinematics<double>> unused;
  sim::Vector6<double> bo;
  ASSERT_TRUE(BoostFlight<double>(PaperPadModel(), values).Kinematics({84.0}, &unused, &bo));
  EXPECT_LT((e.burnout_state - bo).head<3>().norm(), 10.0);
  EXPECT_LT((e.burnout_state - bo).tail<3>().norm(), 0.1);
  EXPECT_TRUE(e.impact.valid);
}

TEST(EstimateBoost, CovarianceIsHonestOverNoisyDraws) {
  const BoostVector truth = ReferenceParameters();
  std::array<double, kNumBoostParams> values;
  for (int i = 0; i < kNumBoostParams; ++i) values[static_cast<size_t>(i)] = truth[i];
  std::vector<BodyKinematics<double>> unused;
  sim::Vector6<double> bo;
  ASSERT_TRUE(BoostFlight<double>(PaperPadModel(), values).Kinematics({84.0}, &unused, &bo));
  BoostOptions options = TestOptions();
  options.scale_covariance_by_residuals = false;
  constexpr int kDraws = 8;
  double nees_sum = 0.0;
  for (int draw = 0; draw < kDraws; ++draw) {
    std::mt19937_64 rng(100 + draw);
    const std::vector<Observation> obs = ModelObservations(truth, 0.1, &rng);
    const std::vector<PlumeSight> shares(obs.size());
    const BoostEstimate e = EstimateBoost(obs, shares, PaperWorld().cameras, PaperWorld().file.sim.line_of_sight,
                                          ImpactDynamics(), truth[kBurnoutTime] + 0.125, 0.03, options);
    ASSERT_TRUE(e.summary.IsUsable()) << e.summary.failure;
    const sim::Vector6<double> err = e.burnout_state - bo;
    nees_sum += err.dot(e.burnout_covariance.topLeftCorner<6, 6>().ldlt().solve(err));
    EXPECT_NEAR(e.summary.rms_normalized, 1.0, 0.1);
  }
  // Mean of 8 chi-square(6) draws: 6 +- 1.7 (1 sigma); [2.9, 10.5] is the
  // two-sided 99.9 % interval of the mean (chi-square(48) / 8).
  const double mean = nees_sum / kDraws;
  EXPECT_GT(mean, 2.9);
  EXPECT_LT(mean, 10.5);
}

// The truth simulator's plume: the body moved 1.85 km back along -velocity
// (the renderer's exponential plume of 2 km e-folding, cut at 4 lengths).
std::vector<Observation> TruthPlumeObservations(double sigma_px, bool with_axis = false) {
  const auto& world = PaperWorld();
  std::vector<Observation> obs;
  for (const Observation& frame : FrameObservations(0.0, world.truth.BurnoutTime() + 3.0, sigma_px)) {
    // The state at the reception time: PredictPixelFromKinematics steps it
    // back by the light time.
    const sim::TrajectoryState s = world.truth.StateAt(frame.t_s);
    if (sim::EllipsoidHeight(s.position_ecef) < 18e3) continue;  // below the burn-through
    Observation o = frame;
    const Eigen::Vector3d plume = s.position_ecef - 1850.0 * s.velocity_ecef.normalized();
    double px[2];
    EXPECT_TRUE(PredictPixelFromKinematics(world.cameras[static_cast<size_t>(o.camera_index)], o.t_s,
                                           Eigen::Vector3d(plume), Eigen::Vector3d(s.velocity_ecef),
                                           Eigen::Vector3d(s.acceleration_ecef), world.file.sim.line_of_sight, px));
    o.pixel = Eigen::Vector2d(px[0], px[1]);
    if (with_axis && frame.t_s < world.truth.BurnoutTime()) {
      // The detector's plume axis: the image of one 2 km e-folding length.
      const Eigen::Vector3d tail = s.position_ecef - 2000.0 * s.velocity_ecef.normalized();
      double pb[2], pt[2];
      EXPECT_TRUE(PredictPixelFromKinematics(world.cameras[static_cast<size_t>(o.camera_index)], o.t_s,
                                             Eigen::Vector3d(s.position_ecef), Eigen::Vector3d(s.velocity_ecef),
                                             Eigen::Vector3d(s.acceleration_ecef), world.file.sim.line_of_sight, pb));
      EXPECT_TRUE(PredictPixelFromKinematics(world.cameras[static_cast<size_t>(o.camera_index)], o.t_s, tail,
                                             Eigen::Vector3d(s.velocity_ecef), Eigen::Vector3d(s.acceleration_ecef),
                                             world.file.sim.line_of_sight, pt));
      o.plume_axis_px = Eigen::Vector2d(pt[0] - pb[0], pt[1] - pb[1]);
    }
    obs.push_back(o);
  }
  return obs;
}

TEST(EstimateBoost, GenericModelFitsTheTruthVehicleItHasNeverSeen) {
  const auto& world = PaperWorld();
  const std::vector<Observation> obs = TruthPlumeObservations(0.05);
  const std::vector<PlumeSight> shares(obs.size());
  const double t_bo = world.truth.BurnoutTime();
  EstimationConfig config = ParseEstimationConfig(ConfigReader::FromFile(testutil::DataPath("scenarios/paper.yaml")));
  const BoostEstimate e = EstimateBoost(obs, shares, world.cameras, world.file.sim.line_of_sight,
                                        MakeDynamics(config, world.file.sim), t_bo + 0.125, 0.01, TestOptions());
  ASSERT_TRUE(e.summary.IsUsable()) << e.summary.failure;
  const sim::Geodetic pad = sim::GeodeticFromEcef(world.truth.Event("launch").state.position_ecef);
  const double launch_error_m = sim::GeodesicInverse(e.launch, pad).distance_m;
  const sim::TrajectoryState bo = world.truth.Event("burnout").state;
  const double bo_position_error_m = (e.burnout_state.head<3>() - bo.position_ecef).norm();
  const double bo_velocity_error_mps = (e.burnout_state.tail<3>() - bo.velocity_ecef).norm();
  const sim::Geodetic impact = sim::GeodeticFromEcef(world.truth.Event("impact").state.position_ecef);
  const double impact_error_m = sim::GeodesicInverse(e.impact.geodetic, impact).distance_m;
  std::printf("generic model vs truth (noise-free plume): launch %.0f m, t0 %.2f s, burn-out %.1f m %.2f m/s, "
              "impact %.0f m; rms %.4f px; CEP50 %.0f m\n",
              launch_error_m, e.launch_time_s, bo_position_error_m, bo_velocity_error_mps, impact_error_m,
              e.summary.rms_residual_px, e.impact.ellipse.cep50_m);
  // The model's own error (lift, attitude lag, C_D(Mach) it does not have)
  // is below what 0.05 px centroids leave uncertain: each error inside 3
  // sigma of the estimate's covariance. Measured: launch 178 m (sigma
  // ~200 m), lift-off 2.2 s (1.7 s), impact 1.4 km (CEP50 3.3 km); the fit
  // reproduces the noise-free track to 0.0004 px.
  EXPECT_LT(e.summary.rms_residual_px, 0.002);
  EXPECT_LT(launch_error_m, 3.0 * e.launch_ellipse.a_m);
  EXPECT_LT(std::abs(e.launch_time_s), 3.0 * e.launch_time_sigma_s);
  const Eigen::Vector2d miss = EastNorthOffset(e.impact.geodetic, world.truth.Event("impact").state.position_ecef);
  EXPECT_LT(miss.dot(e.impact.covariance_en.ldlt().solve(miss)), ChiSquareQuantile(2.0, 0.997));
  EXPECT_LT(impact_error_m, 3.0 * e.impact.ellipse.cep50_m);
}

// One track per camera of PaperWorld() holding the observations as
// detections, each with the flux flux_at(t).
template <typename Flux>
std::vector<Track> TracksFromObservations(const std::vector<Observation>& obs, Flux flux_at) {
  const auto& world = PaperWorld();
  std::vector<Track> tracks(world.cameras.size());
  for (size_t c = 0; c < world.cameras.size(); ++c) {
    tracks[c].track_id = static_cast<int>(c) + 1;
    tracks[c].camera_id = world.cameras[c].id;
  }
  for (const Observation& o : obs) {
    Detection d;
    d.camera_id = world.cameras[static_cast<size_t>(o.camera_index)].id;
    d.t_s = o.t_s;
    d.pixel = o.pixel;
    d.pixel_covariance = o.covariance;
    d.flux_e = flux_at(o.t_s);
    tracks[static_cast<size_t>(o.camera_index)].detections.push_back(d);
  }
  return tracks;
}

// The plume axis measures the plume's length: the offset the centroids
// alone trade with the time along the track (prior 1000 +- 2000 m) comes
// out at the truth's 1851 m (an exponential of 2 km cut at 4 lengths), and
// the body at burn-out with it.
TEST(EstimateBoost, PlumeAxisMeasuresTheOffset) {
  const auto& world = PaperWorld();
  const std::vector<Observation> obs = TruthPlumeObservations(0.05, true);
  const std::vector<PlumeSight> shares(obs.size());
  const double t_bo = world.truth.BurnoutTime();
  EstimationConfig config = ParseEstimationConfig(ConfigReader::FromFile(testutil::DataPath("scenarios/paper.yaml")));
  BoostOptions with = TestOptions(), without = TestOptions();
  without.plume_axis = false;
  const sim::TrajectoryState bo = world.truth.Event("burnout").state;
  double error_m[2];
  for (int k = 0; k < 2; ++k) {
    const BoostEstimate e = EstimateBoost(obs, shares, world.cameras, world.file.sim.line_of_sight,
                                          MakeDynamics(config, world.file.sim), t_bo + 0.125, 0.003,
                                          k == 0 ? with : without);
    ASSERT_TRUE(e.summary.IsUsable()) << e.summary.failure;
    error_m[k] = (e.burnout_state.head<3>() - bo.position_ecef).norm();
    std::printf("plume axis %s: offset %.1f +- %.1f m, burn-out position error %.1f m, %d axes\n",
                k == 0 ? "on" : "off", e.parameters[kPlumeOffset], std::sqrt(e.covariance(kPlumeOffset, kPlumeOffset)),
                error_m[k], e.summary.num_plume_axes);
    if (k == 0) {
      EXPECT_GT(e.summary.num_plume_axes, 100);
      EXPECT_NEAR(e.parameters[kPlumeOffset], 1851.0, 30.0);
    } else {
      EXPECT_EQ(e.summary.num_plume_axes, 0);
    }
  }
  EXPECT_LT(error_m[0], 60.0);
}

// The plume's sight of each detection: during boost the optical depth
// -ln(F / plateau) of the air it climbs out of; after the cut-off the
// plume's share of a tail that fades (0.5 s) into a body glowing at 2 % of
// the plateau and dimming as it climbs (0.3 / s), from the fitted tail.
TEST(SelectBoostObservations, PlumeDepthAndShareFromTheFluxes) {
  const auto& world = PaperWorld();
  const std::vector<Observation> obs = TruthPlumeObservations(0.05);
  const double kCutS = world.truth.BurnoutTime() + 0.125;  // frame clock
  constexpr double kPlateauE = 7e6, kGlowE = 1.4e5;
  auto depth_at = [](double t) { return t < 60.0 ? 0.1 * (60.0 - t) : 0.0; };
  auto plume_at = [&](double t) { return t < kCutS ? kPlateauE * std::exp(-depth_at(t)) : kPlateauE * std::exp(-(t - kCutS) / 0.5); };
  auto glow_at = [&](double t) { return t < kCutS ? 0.0 : kGlowE * std::exp(-0.3 * (t - kCutS)); };
  const std::vector<Track> tracks =
      TracksFromObservations(obs, [&](double t) { return plume_at(t) + glow_at(t); });
  BoostOptions options;
  options.min_flux_fraction = 0.0;
  std::vector<PlumeSight> sights;
  const std::vector<Observation> kept = SelectBoostObservations(tracks, world.cameras, kCutS, options, &sights);
  ASSERT_EQ(kept.size(), sights.size());
  int boost = 0, tail = 0;
  for (size_t i = 0; i < kept.size(); ++i) {
    const double t = kept[i].t_s;
    EXPECT_LE(t, kCutS + options.tail_s + 0.1);
    if (t < kCutS - 0.1) {
      ++boost;
      EXPECT_NEAR(sights[i].depth, depth_at(t), 0.01) << t;
      EXPECT_EQ(sights[i].share, 1.0);
    } else if (t > kCutS + 0.1) {
      ++tail;
      const double truth = plume_at(t) / (plume_at(t) + glow_at(t));
      EXPECT_NEAR(sights[i].share, truth, 0.01) << t;
      EXPECT_EQ(sights[i].depth, 0.0);
    }
  }
  EXPECT_GT(boost, 100);
  EXPECT_GT(tail, 10);
}

TEST(RunBoostEstimation, DoesNotReadTheVehicle) {
  const auto& world = PaperWorld();
  const std::vector<Observation> obs = TruthPlumeObservations(0.05);
  const std::vector<Track> tracks = TracksFromObservations(obs, [](double) { return 1e6; });
  EstimationConfig config = ParseEstimationConfig(ConfigReader::FromFile(testutil::DataPath("scenarios/paper.yaml")));
  BurnoutEstimate burnout{world.truth.BurnoutTime() + 0.125, 0.03};
  const BoostRunResult a = RunBoostEstimation(tracks, world.cameras, burnout, config, world.file.sim);
  sim::Scenario other = world.file.sim;
  other.vehicle.thrust_vac_n *= 1.3;
  other.vehicle.burn_time_s *= 0.8;
  other.vehicle.launch_mass_kg *= 2.0;
  other.pitch_program.kick_angle_rad *= 0.5;
  other.launch.azimuth_rad += 1.0;
  const BoostRunResult b = RunBoostEstimation(tracks, world.cameras, burnout, config, other);
  ASSERT_TRUE(a.IsUsable()) << a.Failure();
  EXPECT_TRUE((a.estimate.parameters.array() == b.estimate.parameters.array()).all());
  EXPECT_TRUE((a.estimate.burnout_state.array() == b.estimate.burnout_state.array()).all());
  EXPECT_TRUE((a.estimate.covariance.array() == b.estimate.covariance.array()).all());
  EXPECT_EQ(a.estimate.impact.geodetic.latitude_rad, b.estimate.impact.geodetic.latitude_rad);
  EXPECT_EQ(a.estimate.impact.geodetic.longitude_rad, b.estimate.impact.geodetic.longitude_rad);
}

}  // namespace
}  // namespace irtrack::estimate

