// SPDX-License-Identifier: MIT
#include "estimate/trajectory_estimator.h"

#include <gtest/gtest.h>

#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <fstream>
#include <iostream>

#include "estimate/estimate_io.h"
#include "estimate/estimation_run.h"
#include "estimate/evaluation/report.h"
#include "tests/estimate/estimate_fixture.h"

namespace irtrack::estimate {
namespace {

using testutil::ModelFor;
using testutil::TrueState;

TEST(TrajectoryEstimator, PerfectMeasurementsRecoverTheState) {
  const testutil::ReferenceWorld& world = testutil::PaperWorld();
  const double epoch = world.truth.BurnoutTime() + 3.0;
  const std::vector<Track> tracks = testutil::SyntheticTracks(world, epoch, epoch + 200.0, 0.0, nullptr);
  const ProblemModel model = ModelFor(world, epoch, EstimationConfig::Drag::kVehicle);
  const std::vector<Observation> observations = SelectObservations(tracks, model.cameras, epoch, epoch + 200.0);
  const sim::Vector6<double> truth = TrueState(world, epoch);
  EstimateOptions options;
  options.robust_loss_sigma = 0.0;
  const TrajectoryEstimate est = EstimateTrajectory(observations, model, options);
  ASSERT_TRUE(est.summary.IsUsable()) << est.summary.BriefReport();
  const sim::Vector6<double> e = est.state - truth;
  std::cout << est.summary.BriefReport() << "\nposition error " << e.head<3>().transpose()
            << " m, velocity error " << e.tail<3>().transpose() << " m/s\n";
  EXPECT_LT(e.head<3>().norm(), 1.0);
  EXPECT_LT(e.tail<3>().norm(), 1e-3);
  EXPECT_LT(est.summary.rms_residual_px, 1e-6);
}

}  // namespace
}  // namespace irtrack::estimate

namespace irtrack::estimate {
namespace {

TEST(TrajectoryEstimator, NoisyMeasurementsTruthWithinThreeSigma) {
  const testutil::ReferenceWorld& world = testutil::PaperWorld();
  EstimationConfig config;
  config.drag = EstimationConfig::Drag::kVehicle;
  const BurnoutEstimate burnout{world.truth.BurnoutTime(), 0.05};
  for (const char* window : {"ballistic", "first:60"}) {
    config.window = WindowOptions::Parse(window, "test");
    double nees_sum = 0.0;
    const int runs = 3;
    for (int seed = 0; seed < runs; ++seed) {
      std::mt19937_64 rng(1000 + seed);
      const std::vector<Track> tracks = testutil::SyntheticTracks(world, 0.0, 1e9, 0.1, &rng);
      const EstimationResult result = RunEstimation(tracks, world.cameras, burnout, config, world.file.sim, "subpixel");
      ASSERT_TRUE(result.IsUsable()) << result.Failure();
      const Report report = MakeReport(world.truth, result, result.estimate.observations);
      std::cout << window << " seed " << seed << ": impact error " << report.impact_error_km
                << " km, CEP50 " << report.ellipse.cep50_m / 1e3 << " km, CRLB CEP50 "
                << report.crlb_cep50_km << " km, NEES " << report.nees << ", rms "
                << report.rms_residual_px << " px, obs " << report.num_observations << ", t "
                << result.run_time_s << " s, window end " << result.window_end_s << "\n";
      for (int i = 0; i < 6; ++i) {
        const double sigma = std::sqrt(result.estimate.covariance(i, i));
        const double err = i < 3 ? report.position_error_m[i] : report.velocity_error_mps[i - 3];
        EXPECT_LT(std::abs(err), 3.5 * sigma) << window << " component " << i;
      }
      nees_sum += report.nees;
    }
    std::cout << window << ": mean NEES " << nees_sum / runs << "\n";
  }
}

}  // namespace
}  // namespace irtrack::estimate

namespace irtrack::estimate {
namespace {

class EstimatorFailures : public ::testing::Test {
 protected:
  void SetUp() override {
    const testutil::ReferenceWorld& world = testutil::PaperWorld();
    epoch_ = world.truth.BurnoutTime() + 3.0;
    tracks_ = testutil::SyntheticTracks(world, epoch_, epoch_ + 60.0, 0.0, nullptr);
    model_.cameras = world.cameras;
    model_.los = world.file.sim.line_of_sight;
    model_.epoch_s = epoch_;
  }
  TrajectoryEstimate Fit(const std::vector<Track>& tracks, const EstimateOptions& options = {}) {
    return EstimateTrajectory(SelectObservations(tracks, model_.cameras, epoch_, epoch_ + 60.0), model_, options);
  }
  double epoch_ = 0.0;
  std::vector<Track> tracks_;
  ProblemModel model_;
};

TEST_F(EstimatorFailures, OneCameraBlindIsReportedNotGuessed) {
  const std::vector<Track> one = {tracks_[0]};
  const TrajectoryEstimate e = Fit(one);
  EXPECT_FALSE(e.summary.IsUsable());
  EXPECT_NE(e.summary.failure.find("too few observations"), std::string::npos) << e.summary.failure;
  EXPECT_NE(e.summary.failure.find(model_.cameras[1].id), std::string::npos) << e.summary.failure;
}

TEST_F(EstimatorFailures, TooFewObservations) {
  std::vector<Track> few = tracks_;
  for (Track& t : few) t.detections.resize(4);
  const TrajectoryEstimate e = Fit(few);
  EXPECT_FALSE(e.summary.IsUsable());
  EXPECT_NE(e.summary.failure.find("too few observations"), std::string::npos) << e.summary.failure;
}

TEST_F(EstimatorFailures, CoLocatedCamerasAreADegenerateGeometry) {
  model_.cameras[1].position_ecef = model_.cameras[0].position_ecef;
  model_.cameras[1].cam_from_ecef = model_.cameras[0].cam_from_ecef;
  std::vector<Track> same = tracks_;
  same[1].detections = tracks_[0].detections;
  for (Detection& d : same[1].detections) d.camera_id = model_.cameras[1].id;
  same[1].camera_id = model_.cameras[1].id;
  const TrajectoryEstimate e = Fit(same);
  EXPECT_FALSE(e.summary.IsUsable());
  EXPECT_NE(e.summary.failure.find("co-located"), std::string::npos) << e.summary.failure;
}

TEST_F(EstimatorFailures, NoConvergenceIsAFailure) {
  EstimateOptions options;
  options.max_iterations = 1;
  options.function_tolerance = 0.0;
  options.gradient_tolerance = 0.0;
  options.parameter_tolerance = 0.0;
  // Start 2 km and 20 m/s off so one iteration cannot finish the job.
  const testutil::ReferenceWorld& world = testutil::PaperWorld();
  const sim::TrajectoryState s = world.truth.StateAt(epoch_);
  sim::Vector6<double> start;
  start << s.position_ecef + Eigen::Vector3d(2000, -1500, 800), s.velocity_ecef + Eigen::Vector3d(20, 10, -5);
  const TrajectoryEstimate e = EstimateTrajectory(SelectObservations(tracks_, model_.cameras, epoch_, epoch_ + 60.0),
                                                  model_, options, &start);
  EXPECT_FALSE(e.summary.IsUsable());
  EXPECT_NE(e.summary.failure.find("no convergence"), std::string::npos) << e.summary.failure;
}

TEST(PaperMethod, IntegerPixelsCostAccuracyOnTheSameData) {
  const testutil::ReferenceWorld& world = testutil::PaperWorld();
  EstimationConfig config = world.file.estimate;
  config.window = WindowOptions::Parse("first:60", "test");
  const BurnoutEstimate burnout{world.truth.BurnoutTime(), 0.05};
  double subpixel_sum = 0.0, paper_sum = 0.0;
  const int runs = 8;
  for (int seed = 0; seed < runs; ++seed) {
    std::mt19937_64 rng(77 + seed);
    // 0.05 px centroids: what the detector reaches at SNR ~40.
    const std::vector<Track> tracks = testutil::SyntheticTracks(world, 0.0, 1e9, 0.05, &rng);
    const EstimationResult sub = RunEstimation(tracks, world.cameras, burnout, config, world.file.sim, "subpixel");
    const EstimationResult paper = RunEstimation(tracks, world.cameras, burnout, config, world.file.sim, "paper");
    ASSERT_TRUE(sub.IsUsable()) << sub.Failure();
    ASSERT_TRUE(paper.IsUsable()) << paper.Failure();
    const double e_sub = MakeReport(world.truth, sub, sub.estimate.observations).impact_error_km;
    const double e_paper = MakeReport(world.truth, paper, sub.estimate.observations).impact_error_km;
    std::cout << "seed " << seed << ": subpixel " << e_sub << " km, paper " << e_paper << " km\n";
    subpixel_sum += e_sub;
    paper_sum += e_paper;
  }
  std::cout << "mean impact error: subpixel " << subpixel_sum / runs << " km, paper " << paper_sum / runs
            << " km, ratio " << paper_sum / subpixel_sum << "\n";
  EXPECT_GT(paper_sum, 3.0 * subpixel_sum);
}

}  // namespace
}  // namespace irtrack::estimate

namespace irtrack::estimate {
namespace {

// Detections whose errors are partly correlated in time (as clutter and
// PRNU make them), with covariances that say only the white part, as a
// detector's do: the white model is overconfident, the Gauss-Markov model
// fitted to the residuals is not.
TEST(TrajectoryEstimator, CorrelatedErrorsAreCountedOnceNotPerFrame) {
  const testutil::ReferenceWorld& world = testutil::PaperWorld();
  EstimationConfig gauss_markov;
  gauss_markov.drag = EstimationConfig::Drag::kVehicle;
  // 5 s normal points (not the default 10 s): half the 10 s correlation
  // time drawn below, so the points resolve it and the check of the fitted
  // variance below is exact.
  gauss_markov.solver.error_model_options.normal_point_s = 5.0;
  EstimationConfig white = gauss_markov;
  white.solver.error_model = EstimateOptions::ErrorModelKind::kWhite;
  const BurnoutEstimate burnout{world.truth.BurnoutTime(), 0.05};
  const int runs = 4;
  double nees_white = 0.0, nees_gm = 0.0, nees_gm_white_cov = 0.0, variance_ratio = 0.0;
  for (int seed = 0; seed < runs; ++seed) {
    std::mt19937_64 rng(2000 + seed);
    const std::vector<Track> tracks = testutil::SyntheticTracks(world, 0.0, 1e9, 0.05, &rng, 0.03, 10.0);
    const EstimationResult w = RunEstimation(tracks, world.cameras, burnout, white, world.file.sim, "subpixel");
    const EstimationResult g = RunEstimation(tracks, world.cameras, burnout, gauss_markov, world.file.sim, "subpixel");
    ASSERT_TRUE(w.IsUsable()) << w.Failure();
    ASSERT_TRUE(g.IsUsable()) << g.Failure();
    EXPECT_TRUE(w.estimate.error_model.IsWhite());
    ASSERT_EQ(g.estimate.error_model.cameras.size(), world.cameras.size());
    const Report rw = MakeReport(world.truth, w, w.estimate.observations);
    const Report rg = MakeReport(world.truth, g, g.estimate.observations);
    std::cout << "seed " << seed << ": white NEES " << rw.nees << " impact " << rw.impact_error_km
              << " km CEP50 " << rw.ellipse.cep50_m / 1e3 << "; gauss-markov NEES " << rg.nees << " (white cov "
              << rg.nees_white << ") impact " << rg.impact_error_km << " km CEP50 " << rg.ellipse.cep50_m / 1e3
              << " km, correlated-model CRLB " << rg.crlb_correlated_cep50_km << " km, GN steps "
              << g.estimate.summary.gls_iterations << ", " << rg.error_model << ", t " << g.run_time_s << " s\n";
    // Truth, in units of the stated 0.05 px: white 1, correlated 0.36, tau
    // 10 s, per frame at 10 Hz, the same on both image axes (so on the
    // motion axes too). The model is of 5 s normal points (50 frames summed
    // / sqrt(50)): their variance is 1 + 0.36 (1/50) sum_ij phi^|i-j|,
    // phi = exp(-0.1 / 10), and they stay correlated over ~tau.
    EXPECT_DOUBLE_EQ(g.estimate.error_model.normal_point_s, 5.0);
    const double phi = std::exp(-0.1 / 10.0);
    const int per_point = 50;
    double sum = 0.0;
    for (int i = 0; i < per_point; ++i) {
      for (int j = 0; j < per_point; ++j) sum += std::pow(phi, std::abs(i - j));
    }
    const double point_variance = 1.0 + 0.36 * sum / per_point;
    // Each camera axis is fitted on its own ~100 points, ~25 correlation
    // times: its variance has a ~30 % sampling error; the mean of the 16
    // fits (4 seeds, 2 cameras, 2 axes) is checked tightly below.
    for (const CameraErrorModel& cm : g.estimate.error_model.cameras) {
      for (int a = 0; a < 2; ++a) {
        const AxisErrorModel& m = cm.axis(a);
        const double ratio = (m.white_variance + m.correlated_variance) / point_variance;
        EXPECT_GT(ratio, 0.45);
        EXPECT_LT(ratio, 2.0);
        EXPECT_GT(m.correlated_variance, 0.4 * point_variance);
        EXPECT_GT(m.correlation_time_s, 4.0);
        EXPECT_LT(m.correlation_time_s, 25.0);
        variance_ratio += ratio / (4.0 * runs);
      }
    }
    nees_white += rw.nees / runs;
    nees_gm += rg.nees / runs;
    nees_gm_white_cov += rg.nees_white / runs;
  }
  std::cout << "mean NEES: white " << nees_white << ", gauss-markov " << nees_gm
            << "; fitted / true normal-point variance, mean of the axes: " << variance_ratio << "\n";
  EXPECT_NEAR(variance_ratio, 1.0, 0.2);
  EXPECT_GT(nees_white, 3.0 * nees_gm);
  EXPECT_LT(nees_gm, 12.0);
}

// estimate.yaml keeps each camera's along and across models, and still
// reads the files written before them (one model per camera, both axes).
TEST(EstimateYaml, ErrorModelRoundTripsPerAxisAndReadsTheOneModelFormat) {
  const testutil::ReferenceWorld& world = testutil::PaperWorld();
  EstimationConfig config;
  config.drag = EstimationConfig::Drag::kVehicle;
  std::mt19937_64 rng(31);
  const std::vector<Track> tracks = testutil::SyntheticTracks(world, 0.0, 1e9, 0.05, &rng, 0.03, 10.0);
  const EstimationResult r = RunEstimation(tracks, world.cameras, {world.truth.BurnoutTime(), 0.05}, config,
                                           world.file.sim, "subpixel");
  ASSERT_TRUE(r.IsUsable()) << r.Failure();
  ASSERT_FALSE(r.estimate.error_model.IsWhite());
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / "estimate_yaml_round_trip";
  std::filesystem::create_directories(dir);
  const std::string text = EstimateYaml(r);
  {
    std::ofstream(dir / "new.yaml") << text;
  }
  const StoredEstimate stored = ReadEstimateYaml(dir / "new.yaml");
  ASSERT_EQ(stored.error_model.cameras.size(), r.estimate.error_model.cameras.size());
  EXPECT_EQ(stored.error_model.normal_point_s, r.estimate.error_model.normal_point_s);
  for (size_t c = 0; c < stored.error_model.cameras.size(); ++c) {
    for (int a = 0; a < 2; ++a) {
      const AxisErrorModel& got = stored.error_model.cameras[c].axis(a);
      const AxisErrorModel& want = r.estimate.error_model.cameras[c].axis(a);
      EXPECT_NEAR(got.white_variance, want.white_variance, 1e-9 * want.white_variance);
      EXPECT_NEAR(got.correlated_variance, want.correlated_variance, 1e-9 * want.correlated_variance + 1e-15);
      EXPECT_NEAR(got.correlation_time_s, want.correlation_time_s, 1e-9 * want.correlation_time_s);
    }
  }
  // The one-model format: each camera's along model as its flat keys.
  YAML::Node node = YAML::Load(text);
  for (YAML::Node camera : node["error_model"]["cameras"]) {
    for (const char* key : {"white_sigma", "correlated_sigma", "correlation_time_s"}) camera[key] = camera["along"][key];
    camera.remove("along");
    camera.remove("across");
  }
  {
    std::ofstream(dir / "old.yaml") << YAML::Dump(node);
  }
  const StoredEstimate old = ReadEstimateYaml(dir / "old.yaml");
  ASSERT_EQ(old.error_model.cameras.size(), r.estimate.error_model.cameras.size());
  for (size_t c = 0; c < old.error_model.cameras.size(); ++c) {
    const AxisErrorModel& along = r.estimate.error_model.cameras[c].along;
    for (int a = 0; a < 2; ++a) {
      EXPECT_NEAR(old.error_model.cameras[c].axis(a).white_variance, along.white_variance, 1e-9 * along.white_variance);
    }
  }
}

}  // namespace
}  // namespace irtrack::estimate
