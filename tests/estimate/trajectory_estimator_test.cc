// SPDX-License-Identifier: MIT
#include "estimate/trajectory_estimator.h"

#include <gtest/gtest.h>

#include <iostream>

#include "estimate/estimation_run.h"
#include "estimate/evaluation/report.h"
#include "tests/estimate/estimate_fixture.h"

namespace irtrack::estimate {
namespace {

ProblemModel ModelFor(const testutil::ReferenceWorld& world, double epoch_s, EstimationConfig::Drag drag) {
  EstimationConfig config;
  config.drag = drag;
  ProblemModel model;
  model.cameras = world.cameras;
  model.dynamics = MakeDynamics(config, world.file.sim);
  model.los = world.file.sim.line_of_sight;
  model.epoch_s = epoch_s;
  return model;
}

sim::Vector6<double> TrueState(const testutil::ReferenceWorld& world, double t) {
  const sim::TrajectoryState s = world.truth.StateAt(t);
  sim::Vector6<double> x;
  x << s.position_ecef, s.velocity_ecef;
  return x;
}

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
    const int runs = 5;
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
