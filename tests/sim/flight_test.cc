// SPDX-License-Identifier: MIT
// Truth flight: conserved quantities after cut-off (energy in an inertial
// point-mass vacuum run, the Jacobi integral on the rotating Earth), phases
// and events, mass, impact, the dense-output interpolation, and the
// reference scenario's range and burn-out.
#include "sim/flight.h"

#include <GeographicLib/NormalGravity.hpp>
#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "core/units.h"
#include "sim/gravity.h"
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

FlightOptions VacuumInertialPointMass() {
  FlightOptions o;
  o.rotating_earth = false;
  o.atmosphere = false;
  o.point_mass_gravity = true;
  return o;
}

// Samples strictly after the cut-off (the second cut-off sample, thrust off, included).
std::vector<TrajectoryState> Coast(const TruthTrajectory& truth) {
  std::vector<TrajectoryState> out;
  for (const TrajectoryState& s : truth.samples()) {
    if (s.phase != Phase::kBoost) out.push_back(s);
  }
  return out;
}

TEST(SimulateFlight, EnergyIsConservedInAVacuumInertialPointMassRun) {
  const TruthTrajectory truth = FlyPaperVehicle(VacuumInertialPointMass());
  const std::vector<TrajectoryState> coast = Coast(truth);
  ASSERT_FALSE(coast.empty());
  const double span = coast.back().t_s - coast.front().t_s;
  PrintFigure("vacuum inertial coast duration", span, "s");
  ASSERT_GE(span, 600.0) << "the check must cover 600 s of coast";
  auto energy = [](const TrajectoryState& s) {
    return 0.5 * s.velocity_ecef.squaredNorm() - kWgs84Gm / s.position_ecef.norm();
  };
  const double e0 = energy(coast.front());
  double max_rel = 0.0;
  for (const TrajectoryState& s : coast) {
    if (s.t_s - coast.front().t_s > 600.0) break;
    max_rel = std::max(max_rel, std::abs(energy(s) - e0) / std::abs(e0));
  }
  PrintFigure("specific energy drift over 600 s (relative)", max_rel);
  EXPECT_LT(max_rel, 1e-9);
  // Angular momentum too: a central force.
  const Eigen::Vector3d h0 = coast.front().position_ecef.cross(coast.front().velocity_ecef);
  double max_h = 0.0;
  for (const TrajectoryState& s : coast) {
    max_h = std::max(max_h, (s.position_ecef.cross(s.velocity_ecef) - h0).norm() / h0.norm());
  }
  PrintFigure("angular momentum drift to impact (relative)", max_h);
  EXPECT_LT(max_h, 1e-9);
}

TEST(SimulateFlight, JacobiIntegralIsConservedOnTheRotatingEarthInVacuum) {
  // Normal gravity is stationary in ECEF, so for ballistic motion in the
  // rotating frame C = v^2/2 - V(r) - |w x r|^2/2 is constant, V the
  // gravitational potential (GeographicLib's V0, positive, grad V0 = g).
  FlightOptions options;
  options.atmosphere = false;
  const TruthTrajectory truth = FlyPaperVehicle(options);
  const GeographicLib::NormalGravity& normal = GeographicLib::NormalGravity::WGS84();
  const Eigen::Vector3d w = EarthRotationVector();
  auto jacobi = [&](const TrajectoryState& s) {
    const Eigen::Vector3d& r = s.position_ecef;
    double gx, gy, gz;
    const double v0 = normal.V0(r.x(), r.y(), r.z(), gx, gy, gz);
    return 0.5 * s.velocity_ecef.squaredNorm() - v0 - 0.5 * w.cross(r).squaredNorm();
  };
  // The sign convention of V0 is checked, not assumed: grad V0 = g.
  {
    const Eigen::Vector3d r = truth.samples().back().position_ecef;
    double gx, gy, gz;
    const double d = 1.0;
    const double vp = normal.V0(r.x() + d, r.y(), r.z(), gx, gy, gz);
    const double vm = normal.V0(r.x() - d, r.y(), r.z(), gx, gy, gz);
    EXPECT_NEAR((vp - vm) / (2 * d), NormalGravitation(r).x(), 1e-6);
  }
  const std::vector<TrajectoryState> coast = Coast(truth);
  const double c0 = jacobi(coast.front());
  double max_rel = 0.0;
  for (const TrajectoryState& s : coast) max_rel = std::max(max_rel, std::abs(jacobi(s) - c0) / std::abs(c0));
  PrintFigure("rotating vacuum coast duration", coast.back().t_s - coast.front().t_s, "s");
  PrintFigure("Jacobi integral drift to impact (relative)", max_rel);
  EXPECT_LT(max_rel, 1e-9);
}

TEST(SimulateFlight, PhasesAndEventsAreInOrder) {
  const TruthTrajectory& truth = PaperTruth();
  const std::vector<std::string> names = {"launch", "burnout", "apogee", "terminal", "impact"};
  ASSERT_EQ(truth.events().size(), names.size());
  for (size_t i = 0; i < names.size(); ++i) {
    EXPECT_EQ(truth.events()[i].name, names[i]);
    if (i > 0) {
      EXPECT_LT(truth.events()[i - 1].state.t_s, truth.events()[i].state.t_s);
    }
  }
  EXPECT_EQ(truth.Event("launch").state.t_s, 0.0);
  EXPECT_EQ(truth.ImpactTime(), truth.EndTime());
  EXPECT_THROW(truth.Event("staging"), RuntimeFailure);
  // Phase labels never go backwards; times never decrease (the cut-off is
  // stored twice, thrust on then off, at the same time).
  int duplicates = 0;
  for (size_t i = 1; i < truth.samples().size(); ++i) {
    const TrajectoryState& a = truth.samples()[i - 1];
    const TrajectoryState& b = truth.samples()[i];
    ASSERT_LE(a.t_s, b.t_s) << i;
    ASSERT_LE(static_cast<int>(a.phase), static_cast<int>(b.phase)) << i;
    if (a.t_s == b.t_s) {
      ++duplicates;
      EXPECT_EQ(a.t_s, truth.BurnoutTime());
      EXPECT_EQ(a.phase, Phase::kBoost);
      EXPECT_GT(a.thrust_n, 0.0);
      EXPECT_EQ(b.phase, Phase::kMidcourse);
      EXPECT_EQ(b.thrust_n, 0.0);
      EXPECT_EQ(a.position_ecef, b.position_ecef);
    }
  }
  EXPECT_EQ(duplicates, 1);
  for (const TrajectoryState& s : truth.samples()) {
    const Phase expected = s.t_s < truth.BurnoutTime() ? Phase::kBoost
                           : s.t_s < truth.Event("terminal").state.t_s ? Phase::kMidcourse
                                                                        : Phase::kTerminal;
    if (s.t_s != truth.BurnoutTime()) {
      EXPECT_EQ(s.phase, expected) << s.t_s;
    }
    if (s.phase != Phase::kBoost) {
      EXPECT_EQ(s.thrust_n, 0.0) << s.t_s;
    }
  }
  EXPECT_EQ(truth.PhaseAt(10.0), Phase::kBoost);
  EXPECT_EQ(truth.PhaseAt(300.0), Phase::kMidcourse);
  EXPECT_EQ(truth.PhaseAt(truth.ImpactTime() - 1.0), Phase::kTerminal);
  EXPECT_STREQ(PhaseName(Phase::kTerminal), "terminal");
}

TEST(SimulateFlight, EventsAreWhereTheirDefinitionsSay) {
  const TruthTrajectory& truth = PaperTruth();
  // Apogee: dh/dt = v . (geodetic up) = 0, so no sample is higher.
  const double apogee_h = EllipsoidHeight(truth.Event("apogee").state.position_ecef);
  double max_h = 0.0;
  for (const TrajectoryState& s : truth.samples()) max_h = std::max(max_h, EllipsoidHeight(s.position_ecef));
  EXPECT_GE(apogee_h, max_h - 1e-6);
  // Terminal starts at the configured descending height.
  const TrajectoryState& terminal = truth.Event("terminal").state;
  EXPECT_NEAR(EllipsoidHeight(terminal.position_ecef), PaperScenario().flight.terminal_altitude_m, 1e-4);
  EXPECT_GT(terminal.t_s, truth.Event("apogee").state.t_s);
  // Impact on the ellipsoid: bisection to 1e-9 s at ~2 km/s is ~2e-6 m.
  const double impact_h = EllipsoidHeight(truth.Event("impact").state.position_ecef);
  PrintFigure("impact ellipsoid height", impact_h, "m");
  EXPECT_LT(std::abs(impact_h), 1e-3);
  // Burn-out mass is the dry mass (uniform mass flow over the burn time).
  const VehicleConfig& v = PaperScenario().vehicle;
  EXPECT_NEAR(truth.Event("burnout").state.mass_kg, v.DryMass(), 1e-6);
  EXPECT_NEAR(truth.samples().back().mass_kg, v.DryMass(), 1e-6);
  EXPECT_EQ(truth.Event("launch").state.mass_kg, v.launch_mass_kg);
  // Lift-off thrust is the vacuum thrust less p0 A_exit (sea level).
  EXPECT_NEAR(truth.samples().front().thrust_n, v.thrust_vac_n - 101325.0 * v.nozzle_exit_area_m2, 1e-6);
}

TEST(SimulateFlight, ATerminalAltitudeMovesTheTerminalEvent) {
  FlightOptions options = PaperScenario().flight;
  options.terminal_altitude_m = 50e3;
  const TruthTrajectory truth = FlyPaperVehicle(options);
  EXPECT_NEAR(EllipsoidHeight(truth.Event("terminal").state.position_ecef), 50e3, 1e-4);
  EXPECT_GT(truth.Event("terminal").state.t_s, PaperTruth().Event("terminal").state.t_s);
}

TEST(SimulateFlight, PitchProgramRisesVerticallyThenTurnsTowardsTheAzimuth) {
  const TruthTrajectory& truth = PaperTruth();
  const LaunchSite& site = PaperScenario().launch;
  // Vertical rise: velocity along the local geodetic up (Coriolis tilts it
  // by ~2 w v / a ~ 1e-3 rad at most).
  const TrajectoryState rise = truth.StateAt(0.5 * PaperScenario().pitch_program.vertical_rise_s);
  const Geodetic g = GeodeticFromEcef(rise.position_ecef);
  const Eigen::Matrix3d enu = EnuFromEcef(g.latitude_rad, g.longitude_rad);
  EXPECT_GT((enu * rise.velocity_ecef.normalized()).z(), std::cos(2e-3));
  // After the kick, the ground track heads along the launch azimuth.
  const TrajectoryState turn = truth.StateAt(40.0);
  const Geodetic gt = GeodeticFromEcef(turn.position_ecef);
  const Eigen::Vector3d v_enu = EnuFromEcef(gt.latitude_rad, gt.longitude_rad) * turn.velocity_ecef;
  const double azimuth = std::atan2(v_enu.x(), v_enu.y());
  PrintFigure("heading at t = 40 s minus launch azimuth", RadToDeg(azimuth - site.azimuth_rad), "deg");
  EXPECT_NEAR(azimuth, site.azimuth_rad, DegToRad(1.0));
}

TEST(SimulateFlight, TruthIsConvergedInTheTolerance) {
  // The truth must be a solution of its own equations, not of its step
  // control: a run at 1000x tighter absolute and 10x tighter relative
  // tolerance may differ by much less than the 1 m the ballistic propagator
  // is held to (ballistic_propagator_test.cc).
  FlightOptions tight = PaperScenario().flight;
  tight.absolute_tolerance_m *= 1e-2;
  tight.relative_tolerance *= 0.1;
  const TruthTrajectory reference = FlyPaperVehicle(tight);
  const TruthTrajectory& truth = PaperTruth();
  double max_dp = 0.0, burnout_dp = 0.0;
  for (double t = 0.0; t < std::min(truth.ImpactTime(), reference.ImpactTime()); t += 1.0) {
    max_dp = std::max(max_dp, (truth.PositionAt(t) - reference.PositionAt(t)).norm());
  }
  burnout_dp = (truth.PositionAt(truth.BurnoutTime()) - reference.PositionAt(truth.BurnoutTime())).norm();
  PrintFigure("truth vs 100x tighter tolerance, position at burn-out", burnout_dp, "m");
  PrintFigure("truth vs 100x tighter tolerance, max position to impact", max_dp, "m");
  PrintFigure("truth vs 100x tighter tolerance, impact time", truth.ImpactTime() - reference.ImpactTime(), "s");
  EXPECT_LT(burnout_dp, 0.01);
  EXPECT_LT(max_dp, 0.1);
}

TEST(TruthTrajectory, InterpolationMatchesAFinerSampledRun) {
  // The integrator's steps do not depend on the sample spacing, so a run
  // sampled every 0.005 s gives dense-output states between the 0.02 s
  // samples; StateAt (quintic Hermite) must reproduce them.
  FlightOptions fine = PaperScenario().flight;
  fine.sample_step_s = 0.005;
  const TruthTrajectory fine_truth = FlyPaperVehicle(fine);
  const TruthTrajectory& truth = PaperTruth();
  ASSERT_EQ(PaperScenario().flight.sample_step_s, 0.02);
  double max_dp = 0.0, max_dv = 0.0, max_dp_boost = 0.0;
  for (const TrajectoryState& s : fine_truth.samples()) {
    const TrajectoryState i = truth.StateAt(s.t_s);
    const double dp = (i.position_ecef - s.position_ecef).norm();
    max_dp = std::max(max_dp, dp);
    if (s.phase == Phase::kBoost) max_dp_boost = std::max(max_dp_boost, dp);
    max_dv = std::max(max_dv, (i.velocity_ecef - s.velocity_ecef).norm());
  }
  PrintFigure("StateAt vs 0.005 s run, max position error", max_dp, "m");
  PrintFigure("  ... during boost", max_dp_boost, "m");
  PrintFigure("StateAt vs 0.005 s run, max velocity error", max_dv, "m/s");
  EXPECT_LT(max_dp, 1e-6);
  // Velocity: 1.6e-5 m/s at worst, in the terminal phase (drag of 20-40
  // m/s^2 varying within a 0.02 s interval); that is below the truth's own
  // velocity accuracy there (a 100x tighter run differs by 2e-4 m/s).
  EXPECT_LT(max_dv, 1e-4);
  EXPECT_EQ(truth.PositionAt(truth.ImpactTime()), truth.samples().back().position_ecef);
  // Outside the flight the state is clamped to its ends.
  EXPECT_EQ(truth.PositionAt(-1.0), truth.samples().front().position_ecef);
  EXPECT_EQ(truth.PositionAt(1e6), truth.samples().back().position_ecef);
}

TEST(TruthTrajectory, StoredVelocityAndAccelerationAreDerivativesOfPosition) {
  const TruthTrajectory& truth = PaperTruth();
  double max_v = 0.0, max_a = 0.0;
  for (const double t : {30.0, 150.0, 335.0, 500.0, 600.0}) {
    const double h = 0.01;
    const Eigen::Vector3d v_num = (truth.PositionAt(t + h) - truth.PositionAt(t - h)) / (2 * h);
    const Eigen::Vector3d a_num =
        (truth.StateAt(t + h).velocity_ecef - truth.StateAt(t - h).velocity_ecef) / (2 * h);
    max_v = std::max(max_v, (v_num - truth.StateAt(t).velocity_ecef).norm());
    max_a = std::max(max_a, (a_num - truth.StateAt(t).acceleration_ecef).norm());
  }
  PrintFigure("central-difference velocity vs StateAt velocity", max_v, "m/s");
  PrintFigure("central-difference acceleration vs StateAt acceleration", max_a, "m/s^2");
  // h^2 jerk'/6 with jerk' <~ 1 m/s^4 in the terminal phase: ~2e-5.
  EXPECT_LT(max_v, 1e-4);
  EXPECT_LT(max_a, 1e-3);
}

TEST(SimulateFlight, PaperScenarioRangeAndBurnout) {
  const TruthTrajectory& truth = PaperTruth();
  const double range_m = GeodesicInverse(GeodeticFromEcef(truth.Event("launch").state.position_ecef),
                                         GeodeticFromEcef(truth.Event("impact").state.position_ecef))
                             .distance_m;
  PrintFigure("paper.yaml ground range", range_m / 1e3, "km");
  PrintFigure("paper.yaml burn-out time", truth.BurnoutTime(), "s");
  PrintFigure("paper.yaml apogee height", EllipsoidHeight(truth.Event("apogee").state.position_ecef) / 1e3, "km");
  EXPECT_GT(range_m, 900e3);
  EXPECT_LT(range_m, 1300e3);
  EXPECT_GE(truth.BurnoutTime(), 60.0);
  EXPECT_LE(truth.BurnoutTime(), 90.0);
}

TEST(SimulateFlight, AVehicleThatCannotLiftOffIsARuntimeFailure) {
  VehicleConfig vehicle = PaperScenario().vehicle;
  vehicle.thrust_vac_n = 0.5 * vehicle.launch_mass_kg * kStandardGravity;
  EXPECT_THROW(SimulateFlight(vehicle, PaperScenario().pitch_program, PaperScenario().launch, FlightOptions()),
               RuntimeFailure);
}

TEST(VehicleConfig, DragCoefficientIsLinearAndClamped) {
  const VehicleConfig& v = PaperScenario().vehicle;
  EXPECT_EQ(v.DragCoefficient(-1.0), v.cd.front());
  EXPECT_EQ(v.DragCoefficient(50.0), v.cd.back());
  EXPECT_DOUBLE_EQ(v.DragCoefficient(0.9), 0.5 * (v.cd[1] + v.cd[2]));
  EXPECT_DOUBLE_EQ(v.DragCoefficient(v.cd_mach[3]), v.cd[3]);
  EXPECT_DOUBLE_EQ(v.MassFlow() * v.burn_time_s, v.propellant_mass_kg);
}

}  // namespace
}  // namespace irtrack::sim
