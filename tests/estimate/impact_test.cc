// SPDX-License-Identifier: MIT
#include "estimate/impact.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/units.h"
#include "tests/estimate/estimate_fixture.h"

namespace irtrack::estimate {
namespace {

TEST(ProbabilityWithinRadius, CircularGaussianIsRayleigh) {
  const double sigma = 120.0;
  const Eigen::Matrix2d c = sigma * sigma * Eigen::Matrix2d::Identity();
  for (const double r : {10.0, 100.0, 141.0, 300.0}) {
    EXPECT_NEAR(ProbabilityWithinRadius(c, r), 1.0 - std::exp(-0.5 * r * r / (sigma * sigma)), 1e-12);
  }
}

TEST(EllipseFromCovariance, AxesAzimuthAndCeps) {
  // Major axis 300 m towards azimuth 30 deg (clockwise from north), minor 100 m.
  const double az = DegToRad(30.0);
  const Eigen::Vector2d major(std::sin(az), std::cos(az));  // (east, north)
  const Eigen::Vector2d minor(std::cos(az), -std::sin(az));
  const Eigen::Matrix2d c = 300.0 * 300.0 * major * major.transpose() + 100.0 * 100.0 * minor * minor.transpose();
  const GroundEllipse e = EllipseFromCovariance(c);
  EXPECT_NEAR(e.a_m, 300.0, 1e-9);
  EXPECT_NEAR(e.b_m, 100.0, 1e-9);
  EXPECT_NEAR(RadToDeg(e.azimuth_rad), 30.0, 1e-9);
  EXPECT_NEAR(ProbabilityWithinRadius(c, e.cep50_m), 0.5, 1e-9);
  EXPECT_NEAR(ProbabilityWithinRadius(c, e.cep90_m), 0.9, 1e-9);
  // Circular limit: CEP50 = 1.1774 sigma.
  const GroundEllipse circle = EllipseFromCovariance(100.0 * 100.0 * Eigen::Matrix2d::Identity());
  EXPECT_NEAR(circle.cep50_m, 100.0 * std::sqrt(2.0 * std::log(2.0)), 1e-6);
}

TEST(ChiSquareQuantile, KnownValues) {
  EXPECT_NEAR(ChiSquareQuantile(2.0, 0.9), -2.0 * std::log(0.1), 1e-9);
  EXPECT_NEAR(ChiSquareQuantile(6.0, 0.5), 5.348120627, 1e-6);
}

class PaperImpact : public ::testing::Test {
 protected:
  void SetUp() override {
    const testutil::ReferenceWorld& world = testutil::PaperWorld();
    EstimationConfig config;
    config.drag = EstimationConfig::Drag::kVehicle;  // the truth's own aerodynamics
    model_ = MakeDynamics(config, world.file.sim);
    epoch_ = world.truth.BurnoutTime() + 3.0;
    const sim::TrajectoryState s = world.truth.StateAt(epoch_);
    state_ << s.position_ecef, s.velocity_ecef;
  }
  sim::BallisticModel model_;
  double epoch_ = 0.0;
  sim::Vector6<double> state_;
};

// drag_model: vehicle is the oracle: the table the truth flew, this seed's
// C_D dispersion included; the observer's ballistic coefficient does not
// depend on the draw.
TEST(MakeDynamics, TheVehicleOracleFliesTheTruthsDispersedTable) {
  const testutil::ReferenceWorld& world = testutil::PaperWorld();
  const double scale = world.truth.cd_scale();
  ASSERT_NE(scale, 1.0) << "paper.yaml's seed draws a dispersion";
  EstimationConfig config;
  config.drag = EstimationConfig::Drag::kVehicle;
  const sim::BallisticModel oracle = MakeDynamics(config, world.file.sim);
  ASSERT_EQ(oracle.drag.cd.size(), world.file.sim.vehicle.cd.size());
  for (size_t i = 0; i < oracle.drag.cd.size(); ++i) {
    EXPECT_DOUBLE_EQ(oracle.drag.cd[i], scale * world.file.sim.vehicle.cd[i]);
  }
  config.drag = EstimationConfig::Drag::kBallisticCoefficient;
  config.ballistic_coefficient_kgpm2 = 12000.0;
  EXPECT_EQ(MakeDynamics(config, world.file.sim).drag.cd, sim::DragModel::FromBallisticCoefficient(12000.0).cd);
}

TEST_F(PaperImpact, TrueStateLandsOnTheTrueImpact) {
  const testutil::ReferenceWorld& world = testutil::PaperWorld();
  const ImpactPrediction p = PredictImpact(epoch_, state_, 0.0, Eigen::Matrix<double, 7, 7>::Zero(), model_);
  ASSERT_TRUE(p.valid) << p.failure;
  const sim::FlightEvent& impact = world.truth.Event("impact");
  // Same physics but for the height formula of the drag (0.3 m at 60 km)
  // and RK4 against Dormand-Prince: a metre is the right scale.
  EXPECT_LT((p.position_ecef - impact.state.position_ecef).norm(), 2.0);
  EXPECT_NEAR(p.t_s, impact.state.t_s, 2e-3);
  EXPECT_NEAR(p.geodetic.height_m, 0.0, 1e-3);
}

TEST_F(PaperImpact, GroundJacobianMatchesFiniteDifferences) {
  const ImpactPrediction p = PredictImpact(epoch_, state_, 0.0, Eigen::Matrix<double, 7, 7>::Zero(), model_);
  ASSERT_TRUE(p.valid);
  const double steps[7] = {10.0, 10.0, 10.0, 0.01, 0.01, 0.01, 1e-3};
  for (int k = 0; k < 7; ++k) {
    sim::Vector6<double> plus = state_, minus = state_;
    double q_plus = 0.0, q_minus = 0.0;
    if (k < 6) {
      plus[k] += steps[k];
      minus[k] -= steps[k];
    } else {
      q_plus = steps[k];
      q_minus = -steps[k];
    }
    const ImpactPrediction a = PredictImpact(epoch_, plus, q_plus, Eigen::Matrix<double, 7, 7>::Zero(), model_);
    const ImpactPrediction b = PredictImpact(epoch_, minus, q_minus, Eigen::Matrix<double, 7, 7>::Zero(), model_);
    const Eigen::Vector2d numeric =
        (EastNorthOffset(p.geodetic, a.position_ecef) - EastNorthOffset(p.geodetic, b.position_ecef)) /
        (2.0 * steps[k]);
    // The offsets are taken in the tangent plane while the points lie on
    // the curved surface: a second-order effect, 1e-3 relative at these steps.
    EXPECT_NEAR(numeric.x(), p.ground_jacobian(0, k), 2e-3 * p.ground_jacobian.col(k).norm() + 1e-9) << k;
    EXPECT_NEAR(numeric.y(), p.ground_jacobian(1, k), 2e-3 * p.ground_jacobian.col(k).norm() + 1e-9) << k;
    EXPECT_NEAR((a.t_s - b.t_s) / (2.0 * steps[k]), p.time_jacobian(0, k),
                2e-3 * std::abs(p.time_jacobian(0, k)) + 1e-6) << k;
  }
}

TEST_F(PaperImpact, AStateBelowTheGroundFails) {
  sim::Vector6<double> x = state_;
  x.head<3>() *= 0.98;  // ~130 km lower: below the ground
  const ImpactPrediction p = PredictImpact(epoch_, x, 0.0, Eigen::Matrix<double, 7, 7>::Zero(), model_);
  EXPECT_FALSE(p.valid);
  EXPECT_FALSE(p.failure.empty());
}

}  // namespace
}  // namespace irtrack::estimate
