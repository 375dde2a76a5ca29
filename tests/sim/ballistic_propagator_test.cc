// SPDX-License-Identifier: MIT
// Ballistic propagator: against the adaptive truth integrator on the same
// physics (vacuum, and with the same drag), its own step convergence,
// forward-backward reversibility, double == Jet, and the Jet state
// transition matrix against numeric differences.
#include "sim/ballistic_propagator.h"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <cmath>

#include "sim/flight.h"
#include "tests/sim/sim_fixtures.h"
#include "tests/testutil/numeric_diff.h"
#include "tests/testutil/testutil.h"

namespace irtrack::sim {
namespace {

using testing::FlyPaperVehicle;
using testing::PaperScenario;
using testing::PaperTruth;
using testutil::EigenNear;
using testutil::PrintFigure;

Vector6<double> StateOf(const TrajectoryState& s) {
  Vector6<double> x;
  x << s.position_ecef, s.velocity_ecef;
  return x;
}

// The truth's state just after cut-off (the thrust-off copy of the sample).
TrajectoryState BurnoutState(const TruthTrajectory& truth) { return truth.Event("burnout").state; }

const TruthTrajectory& VacuumTruth() {
  static const TruthTrajectory truth = [] {
    FlightOptions options;
    options.atmosphere = false;
    return FlyPaperVehicle(options);
  }();
  return truth;
}

std::vector<double> TimesAfter(double t0, double span_s, double step_s) {
  std::vector<double> times;
  for (double k = 1; k * step_s <= span_s + 1e-9; ++k) times.push_back(t0 + k * step_s);
  return times;
}

TEST(PropagateToTimes, MatchesTheAdaptiveTruthInVacuumOver500s) {
  const TruthTrajectory& truth = VacuumTruth();
  const TrajectoryState burnout = BurnoutState(truth);
  ASSERT_GT(truth.ImpactTime() - burnout.t_s, 500.0);
  BallisticModel model;  // Wgs84Zonals(8), rotating, no drag
  model.gravity = Wgs84Zonals(8);
  const std::vector<double> times = TimesAfter(burnout.t_s, 500.0, 0.5);
  const std::vector<Vector6<double>> states = PropagateToTimes(model, burnout.t_s, StateOf(burnout), times);
  double max_dp = 0.0, max_dv = 0.0;
  for (size_t i = 0; i < times.size(); ++i) {
    const TrajectoryState s = truth.StateAt(times[i]);
    max_dp = std::max(max_dp, (states[i].head<3>() - s.position_ecef).norm());
    max_dv = std::max(max_dv, (states[i].tail<3>() - s.velocity_ecef).norm());
  }
  PrintFigure("propagator (RK4 1 s, J2..J8) vs truth (DOPRI5, normal gravity), vacuum, 500 s: max position", max_dp, "m");
  PrintFigure("  ... max velocity", max_dv, "m/s");
  EXPECT_LT(max_dp, 1.0);   // the requirement
  EXPECT_LT(max_dp, 1e-2);  // what the physics allows: both models agree to 1e-12 in g
  EXPECT_LT(max_dv, 1e-4);
}

TEST(PropagateTo, OneSecondStepsAreConverged) {
  // RK4's global error scales as h^4: the 1 s and 0.5 s runs differ by
  // 15/16 of the 1 s run's own error.
  const TrajectoryState burnout = BurnoutState(VacuumTruth());
  BallisticModel coarse, fine;
  fine.max_step_s = 0.5;
  const double t1 = burnout.t_s + 500.0;
  const Vector6<double> a = PropagateTo(coarse, burnout.t_s, StateOf(burnout), t1);
  const Vector6<double> b = PropagateTo(fine, burnout.t_s, StateOf(burnout), t1);
  const double error = (a.head<3>() - b.head<3>()).norm() * 16.0 / 15.0;
  PrintFigure("RK4 step error at 1 s steps after 500 s (Richardson)", error, "m");
  EXPECT_LT(error, 1e-3);
}

TEST(PropagateTo, ForwardThenBackwardReturnsToTheStart) {
  const TrajectoryState burnout = BurnoutState(VacuumTruth());
  const BallisticModel model;
  const Vector6<double> x0 = StateOf(burnout);
  const Vector6<double> x1 = PropagateTo(model, burnout.t_s, x0, burnout.t_s + 500.0);
  const Vector6<double> back = PropagateTo(model, burnout.t_s + 500.0, x1, burnout.t_s);
  const double dp = (back.head<3>() - x0.head<3>()).norm();
  const double dv = (back.tail<3>() - x0.tail<3>()).norm();
  PrintFigure("forward 500 s then back: position", dp, "m");
  PrintFigure("forward 500 s then back: velocity", dv, "m/s");
  // At most twice the one-way step error (< 1 mm, test above) plus rounding.
  EXPECT_LT(dp, 2e-3);
  EXPECT_LT(dv, 1e-5);
  // PropagateToTimes goes backwards for earlier times from the same start.
  const std::vector<Vector6<double>> both =
      PropagateToTimes(model, burnout.t_s + 500.0, x1, {burnout.t_s + 600.0, burnout.t_s, burnout.t_s + 500.0});
  EXPECT_THAT(Vector6<double>(both[1]), EigenNear(back, 1e-9));
  EXPECT_EQ(both[2], x1);  // the start time itself: no step at all
}

// Requested times between the fixed steps come from the dense output, on
// both sides of the start (backwards part-way through a step too).
TEST(PropagateTo, DenseOutputMatchesDirectPropagationInAnyOrder) {
  const TrajectoryState burnout = BurnoutState(VacuumTruth());
  const BallisticModel model;
  const Vector6<double> x0 = StateOf(burnout);
  // Unsynchronised camera times, unsorted, one duplicated.
  const std::vector<double> times = {burnout.t_s + 100.043, burnout.t_s + 0.1, burnout.t_s + 55.5,
                                     burnout.t_s + 0.1,     burnout.t_s - 3.0, burnout.t_s - 2.37};
  const std::vector<Vector6<double>> states = PropagateToTimes(model, burnout.t_s, x0, times);
  for (size_t i = 0; i < times.size(); ++i) {
    const Vector6<double> direct = PropagateTo(model, burnout.t_s, x0, times[i]);
    // Chained propagation takes different step boundaries: agreement to the
    // step error, not bit-exact.
    EXPECT_THAT(Vector6<double>(states[i]), EigenNear(direct, 1e-5)) << i;
  }
  EXPECT_EQ(states[1], states[3]);
}

TEST(PropagateTo, Issue2TinyIntervalTakesOneTinyStep) {
  // Regression: an interval shorter than 1e-9 of the step limit (e.g. two
  // emission times 0.5 ns apart) made the step count ceil(x - 1e-9) = 0 and
  // the step -inf, so the state became NaN.
  const TrajectoryState burnout = BurnoutState(VacuumTruth());
  const BallisticModel model;
  const Vector6<double> x0 = StateOf(burnout);
  for (const double dt : {5e-10, -5e-10, 2e-12, 1e-9, 1e-6}) {
    const Vector6<double> x = PropagateTo(model, burnout.t_s, x0, burnout.t_s + dt);
    ASSERT_TRUE(x.allFinite()) << dt;
    EXPECT_THAT(Vector3<double>(x.head<3>()), EigenNear(Vector3<double>(x0.head<3>() + dt * x0.tail<3>()), 1e-9))
        << dt;
  }
}

TEST(BallisticDerivative, JetValuesEqualDoubleValues) {
  using Jet = ceres::Jet<double, 6>;
  BallisticModel model;
  model.drag.enabled = true;
  model.drag.mass_kg = TruthVehicle(PaperScenario()).DryMass();
  model.drag.reference_area_m2 = TruthVehicle(PaperScenario()).reference_area_m2;
  model.drag.cd_mach = TruthVehicle(PaperScenario()).cd_mach;
  model.drag.cd = TruthVehicle(PaperScenario()).cd;
  double max_rel = 0.0;
  for (const double t : {80.0, 300.0, 590.0, 610.0}) {
    const Vector6<double> x = StateOf(PaperTruth().StateAt(t));
    Vector6<Jet> xj;
    for (int i = 0; i < 6; ++i) xj[i] = Jet(x[i], i);
    const Vector6<Jet> dj = BallisticDerivative(model, xj);
    const Vector6<double> d = BallisticDerivative(model, x);
    Vector6<double> real;
    for (int i = 0; i < 6; ++i) real[i] = dj[i].a;
    // Same formulas; a Jet divides as a * (1/b): last-bit differences only.
    EXPECT_THAT(real, EigenNear(d, 1e-14 * d.cwiseAbs().maxCoeff())) << t;
    max_rel = std::max(max_rel, (real - d).cwiseAbs().maxCoeff() / d.cwiseAbs().maxCoeff());
  }
  PrintFigure("BallisticDerivative Jet vs double, max relative difference", max_rel);
}

// d x(t1) / d x(t0) through PropagateTo with Jets, and by the five-point
// stencil on the double propagator.
void CheckStateTransition(const BallisticModel& model, const Vector6<double>& x0, double t0, double t1,
                          double tolerance, const std::string& label) {
  using Jet = ceres::Jet<double, 6>;
  Vector6<Jet> xj;
  for (int i = 0; i < 6; ++i) xj[i] = Jet(x0[i], i);
  const Vector6<Jet> yj = PropagateTo(model, t0, xj, t1);
  Eigen::Matrix<double, 6, 6> jet_stm;
  Vector6<double> y_real;
  for (int i = 0; i < 6; ++i) {
    jet_stm.row(i) = yj[i].v.transpose();
    y_real[i] = yj[i].a;
  }
  const Vector6<double> y = PropagateTo(model, t0, x0, t1);
  EXPECT_THAT(y_real, EigenNear(y, 1e-15 * y.cwiseAbs().maxCoeff() * 100)) << label;
  const auto f = [&](const Eigen::VectorXd& x) -> Eigen::VectorXd {
    return PropagateTo(model, t0, Vector6<double>(x), t1);
  };
  Eigen::VectorXd step(6);
  step << 1.0, 1.0, 1.0, 1e-3, 1e-3, 1e-3;  // [m], [m/s]
  const Eigen::MatrixXd numeric = testutil::NumericJacobian(f, x0, step);
  // Compare block by block (position and velocity rows and columns have
  // different units); each block relative to its largest entry.
  double worst = 0.0;
  for (int r = 0; r < 2; ++r) {
    for (int c = 0; c < 2; ++c) {
      const double rel = testutil::MaxRelativeError(Eigen::MatrixXd(jet_stm.block<3, 3>(3 * r, 3 * c)),
                                                    Eigen::MatrixXd(numeric.block(3 * r, 3 * c, 3, 3)));
      EXPECT_LT(rel, tolerance) << label << " block " << r << c;
      worst = std::max(worst, rel);
    }
  }
  PrintFigure("state transition Jet vs numeric, " + label + ", max block relative error", worst);
}

TEST(PropagateTo, JetStateTransitionMatchesNumericDifferencesInVacuum) {
  const TrajectoryState burnout = BurnoutState(VacuumTruth());
  // Steps of 1 m / 1 mm/s against a 200 s arc: truncation ~ (h/L)^4 with
  // L ~ r for gravity, negligible; rounding ~ 1e-16 * 7e6 m / 1 m ~ 1e-9
  // of entries ~ 1.
  CheckStateTransition(BallisticModel(), StateOf(burnout), burnout.t_s, burnout.t_s + 200.0, 1e-7,
                       "vacuum 200 s");
}

TEST(PropagateTo, JetStateTransitionMatchesNumericDifferencesWithDrag) {
  // From the terminal-phase start (100 km, below atmosphere_top_m so the
  // step schedule cannot change with the perturbation) for 30 s of
  // re-entry, with a constant ballistic coefficient (no Mach-table kinks).
  const TrajectoryState terminal = PaperTruth().Event("terminal").state;
  BallisticModel model;
  model.drag = DragModel::FromBallisticCoefficient(12000.0);
  // The density's derivative jumps at the 1976 layer bases the arc crosses
  // (47, 51 km); a finite difference that moves a stage point across one
  // sees a kink: 1e-5 relative leaves room for it, a wrong derivative is O(1).
  CheckStateTransition(model, StateOf(terminal), terminal.t_s, terminal.t_s + 30.0, 1e-5, "drag 30 s");
}

TEST(PropagateTo, DragMatchesTheTruthFlownWithTheSameTableMassAndArea) {
  // The truth with atmosphere (C_D(Mach) table, dry mass, reference area),
  // from its burn-out state (59.6 km, in the atmosphere) to impact.
  const TruthTrajectory& truth = PaperTruth();
  const TrajectoryState burnout = BurnoutState(truth);
  const VehicleConfig v = TruthVehicle(PaperScenario());
  BallisticModel model;
  model.drag.enabled = true;
  model.drag.mass_kg = v.DryMass();
  model.drag.reference_area_m2 = v.reference_area_m2;
  model.drag.cd_mach = v.cd_mach;
  model.drag.cd = v.cd;
  const std::vector<double> times = TimesAfter(burnout.t_s, truth.ImpactTime() - burnout.t_s - 0.05, 0.1);
  const std::vector<Vector6<double>> states = PropagateToTimes(model, burnout.t_s, StateOf(burnout), times);
  double max_dp = 0.0, max_dp_midcourse = 0.0, t_max = 0.0;
  for (size_t i = 0; i < times.size(); ++i) {
    const double dp = (states[i].head<3>() - truth.PositionAt(times[i])).norm();
    if (dp > max_dp) t_max = times[i];
    max_dp = std::max(max_dp, dp);
    if (truth.PhaseAt(times[i]) == Phase::kMidcourse) max_dp_midcourse = std::max(max_dp_midcourse, dp);
  }
  PrintFigure("propagator with drag vs truth with atmosphere, burn-out to impact: max position", max_dp, "m");
  PrintFigure("  ... at t", t_max, "s");
  PrintFigure("  ... in midcourse", max_dp_midcourse, "m");
  // The models differ only in the height used for the density
  // (EllipsoidHeightApprox reads 0.34 m high at 60 km, see below: 5e-5 of
  // the density) and in the integrator (RK4 at 0.05 s in the air vs
  // DOPRI5). The ascent from burn-out loses ~0.4 m/s to drag, so 5e-5 of it
  // is 2e-5 m/s, ~1 cm after 500 s of midcourse; the re-entry adds a few cm.
  EXPECT_LT(max_dp_midcourse, 0.02);
  EXPECT_LT(max_dp, 0.1);
}

TEST(EllipsoidHeightApprox, IsWithinItsStatedErrorBelow1000Km) {
  double max_120 = 0.0, max_1000 = 0.0;
  for (double lat = -90.0; lat <= 90.0; lat += 2.5) {
    for (const double h : {-1e3, 0.0, 10e3, 60e3, 120e3, 330e3, 600e3, 1000e3}) {
      const Eigen::Vector3d r = EcefFromGeodetic(GeodeticFromDegrees(lat, 6.0, h));
      const double error = std::abs(EllipsoidHeightApprox(r) - h);
      if (h <= 120e3) max_120 = std::max(max_120, error);
      max_1000 = std::max(max_1000, error);
    }
  }
  PrintFigure("EllipsoidHeightApprox max error, h <= 120 km", max_120, "m");
  PrintFigure("EllipsoidHeightApprox max error, h <= 1000 km", max_1000, "m");
  // The approximation ignores the ~e^2 sin(2 lat)/2 angle between radius
  // and normal, an error ~5.6e-6 h: 0.66 m at 120 km, 4.9 m at 1000 km.
  // Below 120 km (the drag region) the density changes by < 1.7e-4 per
  // metre (scale height > 6 km): 0.7 m is a 1.2e-4 density error, far
  // inside the drag model's own uncertainty (C_D, beta are fitted).
  EXPECT_LT(max_120, 0.7);
  EXPECT_LT(max_1000, 5.0);
  // And the error is the stated geometric one, not a bug elsewhere: for
  // h << R at 45 deg, error / h -> delta^2 / 2 = (e^2)^2 / 8 (delta ~ e^2/2
  // the radius-normal angle), falling slowly with h / R above.
  const double e2 = kWgs84F * (2.0 - kWgs84F);
  const Eigen::Vector3d r = EcefFromGeodetic(GeodeticFromDegrees(45.0, 0.0, 10e3));
  EXPECT_NEAR((EllipsoidHeightApprox(r) - 10e3) / 10e3, e2 * e2 / 8.0, 0.02 * e2 * e2 / 8.0);
}

TEST(DragModel, BallisticCoefficientGivesRhoV2Over2Beta) {
  BallisticModel with, without;
  with.drag = DragModel::FromBallisticCoefficient(12000.0);
  const Vector6<double> x = StateOf(PaperTruth().StateAt(605.0));
  const Eigen::Vector3d drag = (BallisticDerivative(with, x) - BallisticDerivative(without, x)).tail<3>();
  const double rho = Density1976(EllipsoidHeightApprox(Vector3<double>(x.head<3>())));
  const Eigen::Vector3d v = x.tail<3>();
  EXPECT_THAT(drag, EigenNear(Eigen::Vector3d(-rho * v.norm() * v / (2.0 * 12000.0)), 1e-12 * drag.norm()));
  EXPECT_LT(drag.dot(v), 0.0);  // against the air-relative velocity
}

TEST(LinearTable, InterpolatesAndClamps) {
  const std::vector<double> x = {0.0, 1.0, 3.0}, y = {1.0, 3.0, 7.0};
  EXPECT_EQ(LinearTable(x, y, -1.0), 1.0);
  EXPECT_EQ(LinearTable(x, y, 0.5), 2.0);
  EXPECT_EQ(LinearTable(x, y, 2.0), 5.0);
  EXPECT_EQ(LinearTable(x, y, 9.0), 7.0);
  EXPECT_EQ(LinearTable(std::vector<double>{0.0}, std::vector<double>{0.3}, 5.0), 0.3);
}

}  // namespace
}  // namespace irtrack::sim
