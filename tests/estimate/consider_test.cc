// SPDX-License-Identifier: MIT
// Consider covariance of the cameras' pose errors: the pose Jacobian is the
// image motion of a real pose error, and over drawn pose errors the fit of
// perfect detections (made with the true pose, fitted with the erroneous
// one) has the covariance ConsiderCovariance predicts.
#include "estimate/consider.h"

#include <gtest/gtest.h>

#include <iostream>
#include <random>

#include "estimate/estimation_run.h"
#include "tests/estimate/estimate_fixture.h"
#include "tests/testutil/numeric_diff.h"

namespace irtrack::estimate {
namespace {

using testutil::ModelFor;
using testutil::TrueState;

TEST(PoseJacobian, PredictsTheImageMotionOfAPoseError) {
  const testutil::ReferenceWorld& world = testutil::PaperWorld();
  const double t = world.truth.BurnoutTime() + 100.0;
  const ProblemModel model = ModelFor(world, t);
  const sim::Vector6<double> x = TrueState(world, t);
  const sim::SatelliteCamera& camera = model.cameras[0];
  const Eigen::Matrix<double, 2, 6> j = PoseJacobian(camera, t, x, model.dynamics, model.los, 1.0);
  // A tilt moves the image by ~f per radian; 1 m of satellite position by
  // about f / range (36,000 km: ~1e-3 px).
  EXPECT_NEAR(j.col(1).norm(), camera.intrinsics[0], 0.01 * camera.intrinsics[0]);
  EXPECT_GT(j.rightCols<3>().norm(), 3e-4);
  EXPECT_LT(j.rightCols<3>().norm(), 3e-3);
  sim::PoseError error;
  error.rotation_rad = Eigen::Vector3d(3e-6, -2e-6, 5e-6);
  error.position_m = Eigen::Vector3d(80.0, -40.0, 120.0);
  double base[2], moved[2];
  ASSERT_TRUE(PredictPixel(camera, t, x, model.dynamics, model.los, base));
  ASSERT_TRUE(PredictPixel(sim::WithPoseError(camera, error), t, x, model.dynamics, model.los, moved));
  Eigen::Matrix<double, 6, 1> c;
  c << error.rotation_rad, error.position_m;
  const Eigen::Vector2d predicted = j * c;
  const Eigen::Vector2d actual(moved[0] - base[0], moved[1] - base[1]);
  EXPECT_LT((predicted - actual).norm(), 1e-4 * actual.norm())
      << "predicted " << predicted.transpose() << " actual " << actual.transpose();
}

TEST(ConsiderCovariance, IsZeroWhenThePoseIsExact) {
  const testutil::ReferenceWorld& world = testutil::PaperWorld();
  const double epoch = world.truth.BurnoutTime() + 3.0;
  const std::vector<Track> tracks = testutil::SyntheticTracks(world, epoch, epoch + 30.0, 0.0, nullptr);
  const ProblemModel model = ModelFor(world, epoch);
  const std::vector<Observation> observations = SelectObservations(tracks, model.cameras, epoch, epoch + 30.0);
  const Matrix7d c = ConsiderCovariance(observations, model, TrueState(world, epoch), 0.0, 0.0, ErrorModel{},
                                        std::vector<CameraKnowledge>(model.cameras.size()));
  EXPECT_EQ(c, Matrix7d::Zero());
}

// Perfect detections from the true pose, fitted with poses off by drawn
// errors: the fit errors are what the consider covariance says, mean NEES
// ~6 over the draws (12 draws: the mean of chi^2(6) within [2.9, 9.7] at
// 3 sigma), and zero without pose errors.
TEST(ConsiderCovariance, DescribesTheFitErrorsOfDrawnPoseErrors) {
  const testutil::ReferenceWorld& world = testutil::PaperWorld();
  const double epoch = world.truth.BurnoutTime() + 3.0;
  const double span = 60.0;
  const std::vector<Track> tracks = testutil::SyntheticTracks(world, epoch, epoch + span, 0.0, nullptr);
  const ProblemModel true_model = ModelFor(world, epoch);
  const sim::Vector6<double> truth = TrueState(world, epoch);
  std::vector<CameraKnowledge> knowledge(true_model.cameras.size());
  for (CameraKnowledge& k : knowledge) {
    k.pointing_sigma_rad = 3e-6;
    k.position_sigma_m = 100.0;
  }
  EstimateOptions options;
  options.robust_loss_sigma = 0.0;
  std::mt19937_64 rng(20261214);
  std::normal_distribution<double> normal(0.0, 1.0);
  double nees_sum = 0.0;
  const int draws = 12;
  for (int d = 0; d < draws; ++d) {
    ProblemModel model = true_model;
    for (size_t c = 0; c < model.cameras.size(); ++c) {
      sim::PoseError e;
      for (int a = 0; a < 3; ++a) e.rotation_rad[a] = knowledge[c].pointing_sigma_rad * normal(rng);
      for (int a = 0; a < 3; ++a) e.position_m[a] = knowledge[c].position_sigma_m * normal(rng);
      model.cameras[c] = sim::WithPoseError(true_model.cameras[c], e);
    }
    const std::vector<Observation> observations =
        SelectObservations(tracks, model.cameras, epoch, epoch + span);
    const TrajectoryEstimate fit = EstimateTrajectory(observations, model, options, &truth);
    ASSERT_TRUE(fit.summary.IsUsable()) << fit.summary.BriefReport();
    const Matrix7d consider =
        ConsiderCovariance(observations, model, fit.state, 0.0, 0.0, ErrorModel{}, knowledge);
    const Eigen::Matrix<double, 6, 6> p = consider.topLeftCorner<6, 6>();
    const sim::Vector6<double> error = fit.state - truth;
    const double nees = error.dot(p.ldlt().solve(error));
    if (d == 0) {
      testutil::PrintFigure("consider position sigma (rms axis), 3 urad + 100 m per camera",
                            std::sqrt(p.topLeftCorner<3, 3>().trace() / 3.0), "m");
      testutil::PrintFigure("position error of the first draw", error.head<3>().norm(), "m");
    }
    nees_sum += nees;
  }
  const double mean_nees = nees_sum / draws;
  testutil::PrintFigure("mean NEES of the fits over 12 drawn pose errors", mean_nees, "");
  EXPECT_GT(mean_nees, 2.9);
  EXPECT_LT(mean_nees, 9.7);
}

// A pose error of 10 urad (0.37 px) makes the residuals ~6 detector sigmas
// wide over the whole arc: with a 3 sigma Huber loss every observation
// would sit in its linear part and the fit crawl (no convergence in 100
// iterations on a paper.yaml seed). The threshold follows the residuals'
// spread, and the fit converges with the consider covariance covering the
// error.
TEST(RobustFit, WidensItsThresholdToSystematicResiduals) {
  const testutil::ReferenceWorld& world = testutil::PaperWorld();
  const double epoch = world.truth.BurnoutTime() + 3.0;
  const double span = 60.0;
  std::mt19937_64 rng(5);
  const std::vector<Track> tracks = testutil::SyntheticTracks(world, epoch, epoch + span, 0.03, &rng);
  ProblemModel model = ModelFor(world, epoch);
  sim::PoseError error;
  error.rotation_rad = Eigen::Vector3d(10e-6, -10e-6, 0.0);
  model.cameras[0] = sim::WithPoseError(model.cameras[0], error);
  const std::vector<Observation> observations = SelectObservations(tracks, model.cameras, epoch, epoch + span);
  EstimateOptions options;  // Huber at 3 sigma
  const sim::Vector6<double> truth = TrueState(world, epoch);
  const TrajectoryEstimate fit = EstimateTrajectory(observations, model, options, &truth);
  std::cout << fit.summary.BriefReport() << "\n";
  ASSERT_TRUE(fit.summary.IsUsable()) << fit.summary.BriefReport();
  EXPECT_GT(fit.summary.robust_scale, 2.0);
  // Exact pose: the threshold stays.
  const ProblemModel exact = ModelFor(world, epoch);
  const TrajectoryEstimate clean = EstimateTrajectory(
      SelectObservations(tracks, exact.cameras, epoch, epoch + span), exact, options, &truth);
  ASSERT_TRUE(clean.summary.IsUsable()) << clean.summary.BriefReport();
  EXPECT_EQ(clean.summary.robust_scale, 1.0);
}

}  // namespace
}  // namespace irtrack::estimate
