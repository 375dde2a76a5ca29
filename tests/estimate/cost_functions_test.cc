// SPDX-License-Identifier: MIT
#include "estimate/cost_functions.h"

#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include "tests/estimate/estimate_fixture.h"

namespace irtrack::estimate {
namespace {

struct ResidualSetup {
  ProblemModel model;
  StateParameterization parameterization;
  std::vector<Observation> observations;
};

ResidualSetup MakeSetup() {
  const testutil::ReferenceWorld& world = testutil::PaperWorld();
  ResidualSetup s;
  EstimationConfig config;
  config.drag = EstimationConfig::Drag::kBallisticCoefficient;
  config.ballistic_coefficient_kgpm2 = 12000.0;
  s.model.cameras = world.cameras;
  s.model.dynamics = MakeDynamics(config, world.file.sim);
  s.model.los = world.file.sim.line_of_sight;
  s.model.epoch_s = world.truth.BurnoutTime() + 3.0;
  const sim::TrajectoryState x = world.truth.StateAt(s.model.epoch_s);
  s.parameterization.reference << x.position_ecef, x.velocity_ecef;
  // A few observations spread over the flight, both cameras, with a
  // correlated covariance so that the whitening is exercised.
  for (const double dt : {0.0, 7.3, 61.0, 250.5, 460.0}) {
    for (int c = 0; c < 2; ++c) {
      Observation o;
      o.camera_index = c;
      o.t_s = s.model.epoch_s + dt + 0.043 * c;
      o.pixel = {600.0 + dt, 500.0 - 0.5 * dt};
      o.covariance << 0.04, 0.01, 0.01, 0.09;
      s.observations.push_back(o);
    }
  }
  return s;
}

TEST(DirectPixelResidual, AutoDiffMatchesNumericDiff) {
  const ResidualSetup s = MakeSetup();
  for (const Observation& o : s.observations) {
    std::unique_ptr<ceres::CostFunction> cost(DirectPixelResidual::Create(&s.model, &s.parameterization, o));
    // Away from the reference, and with a non-zero drag parameter.
    double p[6] = {0.3, -0.2, 0.5, 1.5, -0.7, 0.2};
    double q = 0.1;
    const double* parameters[] = {p, &q};
    // Early in the flight the drag parameter moves a ~1e3-sigma residual
    // by ~1e-6 per unit: a central difference needs a step well above the
    // default 1e-6 relative to resolve that (truncation stays ~h^2 = 1e-8).
    ceres::NumericDiffOptions numeric;
    numeric.relative_step_size = 1e-4;
    const std::vector<const ceres::Manifold*>* euclidean = nullptr;
    ceres::GradientChecker checker(cost.get(), euclidean, numeric);
    ceres::GradientChecker::ProbeResults results;
    checker.Probe(parameters, 1e-5, &results);
    ASSERT_TRUE(results.return_value) << results.error_log;
    // Compare entry by entry against the scale of the row: the drag
    // parameter's column is ~1e-6 of the state's early in the flight, and
    // the piecewise-exponential density above 86 km has small jumps at its
    // layer bases that finite differences see and derivatives cannot, so a
    // per-entry relative test would judge noise. 1e-6 of the row scale
    // still catches any wrong chain-rule term (those are O(1) wrong).
    for (size_t block = 0; block < results.jacobians.size(); ++block) {
      const Eigen::MatrixXd& analytic = results.jacobians[block];
      const Eigen::MatrixXd& numeric_j = results.numeric_jacobians[block];
      for (int row = 0; row < analytic.rows(); ++row) {
        const double scale = std::max(results.jacobians[0].row(row).cwiseAbs().maxCoeff(), 1e-12);
        for (int col = 0; col < analytic.cols(); ++col) {
          EXPECT_NEAR(analytic(row, col), numeric_j(row, col), 1e-6 * scale)
              << "t = " << o.t_s << " block " << block << " row " << row << " col " << col;
        }
      }
    }
  }
}

TEST(PixelResidual, CachedJacobianEqualsDirectAutodiff) {
  const ResidualSetup s = MakeSetup();
  double p[6] = {0.3, -0.2, 0.5, 1.5, -0.7, 0.2};
  double q = -0.05;
  std::vector<double> times;
  for (const Observation& o : s.observations) times.push_back(o.t_s);
  TrajectoryCache cache(&s.model, &s.parameterization, times, p, &q);
  cache.PrepareForEvaluation(true, true);
  for (size_t i = 0; i < s.observations.size(); ++i) {
    PixelResidual fast(&s.model, &cache, i, s.observations[i]);
    std::unique_ptr<ceres::CostFunction> direct(
        DirectPixelResidual::Create(&s.model, &s.parameterization, s.observations[i]));
    const double* parameters[] = {p, &q};
    double r_fast[2], r_direct[2], jp_fast[12], jp_direct[12], jq_fast[2], jq_direct[2];
    double* j_fast[] = {jp_fast, jq_fast};
    double* j_direct[] = {jp_direct, jq_direct};
    ASSERT_TRUE(fast.Evaluate(parameters, r_fast, j_fast));
    ASSERT_TRUE(direct->Evaluate(parameters, r_direct, j_direct));
    for (int k = 0; k < 2; ++k) {
      // Same propagation steps up to the observation times: equal to rounding.
      EXPECT_NEAR(r_fast[k], r_direct[k], 1e-7) << "observation " << i;
      EXPECT_NEAR(jq_fast[k], jq_direct[k], 1e-6 * (1.0 + std::abs(jq_direct[k])));
    }
    for (int k = 0; k < 12; ++k) {
      EXPECT_NEAR(jp_fast[k], jp_direct[k], 1e-6 * (1.0 + std::abs(jp_direct[k]))) << "observation " << i;
    }
  }
}

TEST(PixelResidual, RejectsAStaleCache) {
  const ResidualSetup s = MakeSetup();
  double p[6] = {0, 0, 0, 0, 0, 0};
  double q = 0.0;
  TrajectoryCache cache(&s.model, &s.parameterization, {s.observations[0].t_s}, p, &q);
  cache.PrepareForEvaluation(false, true);
  PixelResidual residual(&s.model, &cache, 0, s.observations[0]);
  double moved[6] = {1, 0, 0, 0, 0, 0};
  const double* parameters[] = {moved, &q};
  double r[2];
  EXPECT_THROW(residual.Evaluate(parameters, r, nullptr), std::logic_error);
}

TEST(PredictPixel, DoubleAndJetAgree) {
  const ResidualSetup s = MakeSetup();
  const sim::Vector6<double> x = s.parameterization.reference;
  double pixel[2];
  ASSERT_TRUE(PredictPixel(s.model.cameras[0], s.model.epoch_s, x, s.model.dynamics, s.model.los, pixel));
  using Jet = ceres::Jet<double, 6>;
  sim::Vector6<Jet> xj;
  for (int i = 0; i < 6; ++i) xj[i] = Jet(x[i], i);
  Jet pixel_jet[2];
  ASSERT_TRUE(PredictPixel(s.model.cameras[0], s.model.epoch_s, xj, s.model.dynamics, s.model.los, pixel_jet));
  // Jet arithmetic is not bit-identical to double (it evaluates the same
  // formulas, but e.g. pow and hypot take other paths): 1e-9 px.
  EXPECT_NEAR(pixel[0], pixel_jet[0].a, 1e-9);
  EXPECT_NEAR(pixel[1], pixel_jet[1].a, 1e-9);
}

TEST(PredictPixel, BehindTheCameraIsReported) {
  const ResidualSetup s = MakeSetup();
  sim::Vector6<double> x = s.parameterization.reference;
  // Mirror the target through the satellite: it is now behind the camera.
  x.head<3>() = 2.0 * s.model.cameras[0].position_ecef - x.head<3>();
  double pixel[2];
  EXPECT_FALSE(PredictPixel(s.model.cameras[0], s.model.epoch_s, x, s.model.dynamics, s.model.los, pixel));
}

TEST(SqrtInformation, WhitensTheCovariance) {
  Eigen::Matrix2d c;
  c << 0.04, 0.01, 0.01, 0.09;
  const Eigen::Matrix2d w = SqrtInformation(c);
  EXPECT_TRUE((w * c * w.transpose()).isIdentity(1e-12));
}

}  // namespace
}  // namespace irtrack::estimate
