// SPDX-License-Identifier: MIT
// Truth flight: the paper's pseudo 6-DOF (eq. 1, Figs. 1-2) on a round,
// rotating WGS84 Earth.
//
// State (ECEF): position r [m], velocity v [m/s], mass m [kg] and the body
// axis b (unit vector, ECEF). Forces per unit mass:
//   gravitation: GeographicLib's WGS84 normal gravitation (sim/gravity.h);
//   Coriolis and centrifugal terms of the rotating frame;
//   thrust T(h) = T_vac - p(h) A_exit along b, for t < cut-off;
//   drag    D = 1/2 rho |v|^2 S C_D(Mach) / m, against v (the atmosphere
//           turns with the Earth, so v_ecef is the air-relative velocity);
//   lift    L = 1/2 rho |v|^2 S C_La alpha / m, normal to v in the (v, b)
//           plane, with alpha the angle between v and b (boost only; after
//           cut-off the body flies at zero angle of attack).
// The attitude follows the pitch-program command b_cmd through a first-order
// lag (the paper's "guidance commands followed with a time delay"):
//   db/dt = (b_cmd - b) / tau,  used as b / |b|.
// Pitch program (the paper's four steps):
//   1. vertical rise:   b_cmd = local geodetic up, t < t_v;
//   2. kick turn:       b_cmd tilts from up towards the launch azimuth at a
//                       constant rate to the kick angle, t_v <= t < t_v + t_k;
//   3. gravity turn:    b_cmd = v / |v| (zero angle of attack) until cut-off;
//   4. cut-off:         at burn-out, or at a commanded earlier time.
// Phases: boost until cut-off, midcourse after it, terminal from the moment
// the descending target passes `terminal_altitude_m`; flight ends at
// ellipsoid height 0 (impact), found by bisection on the dense output.
// Integration: Boost.Odeint Dormand-Prince 5(4) with dense output and error
// control, restarted at cut-off (the thrust discontinuity).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "sim/earth.h"

namespace irtrack::sim {

enum class Phase { kBoost, kMidcourse, kTerminal };
const char* PhaseName(Phase phase);

struct VehicleConfig {
  double launch_mass_kg = 0.0;        // [kg] wet mass at lift-off
  double propellant_mass_kg = 0.0;    // [kg] burnt uniformly over burn_time_s
  double thrust_vac_n = 0.0;          // [N] vacuum thrust
  double nozzle_exit_area_m2 = 0.0;   // [m^2] back-pressure loss p A_exit
  double burn_time_s = 0.0;           // [s] propellant exhausted
  double reference_area_m2 = 0.0;     // [m^2] S of C_D and C_La
  std::vector<double> cd_mach;        // Mach numbers of the C_D table (ascending)
  std::vector<double> cd;             // C_D at those Mach numbers (linear, clamped)
  // Monte Carlo dispersion: the truth's C_D table is scaled by
  // exp(N(0, sigma^2)) drawn from the scenario seed (SimulateScenario); 0:
  // the table as given. The estimator sees the draw only as the oracle
  // drag_model: vehicle (the truth's own aerodynamics).
  double cd_dispersion_log_sigma = 0.0;
  // Monte Carlo dispersions (sim/scenario.h DrawTruth), 0: none. The truth
  // flies thrust_vac_n x U(1 - f, 1 + f) and burn_time_s x U(1 - f, 1 + f)
  // with the same propellant mass (so the mass flow and the Isp change).
  double thrust_dispersion_fraction = 0.0;
  double burn_time_dispersion_fraction = 0.0;
  double cl_alpha_per_rad = 0.0;      // [1/rad] lift slope during boost
  double attitude_time_constant_s = 0.0;  // [s] first-order lag tau

  double DryMass() const { return launch_mass_kg - propellant_mass_kg; }
  double MassFlow() const { return propellant_mass_kg / burn_time_s; }  // [kg/s]
  double DragCoefficient(double mach) const;
};

struct PitchProgram {
  double vertical_rise_s = 0.0;    // [s] t_v
  double kick_duration_s = 0.0;    // [s] t_k
  double kick_angle_rad = 0.0;     // [rad] tilt from vertical at the end of the kick
  double cutoff_time_s = 0.0;      // [s] commanded cut-off (<= burn time)
  // [rad] Monte Carlo dispersion: the truth's kick angle is
  // kick_angle_rad + U(-d, d) (DrawTruth); 0: none.
  double kick_angle_dispersion_rad = 0.0;
};

struct LaunchSite {
  Geodetic geodetic;           // pad position
  double azimuth_rad = 0.0;    // [rad] flight azimuth, clockwise from north
  // Monte Carlo dispersions (DrawTruth), 0: none. The truth flies the
  // azimuth + U(-d, d) from a pad moved by a uniform draw in a disc of
  // radius site_dispersion_m on the local tangent plane (height unchanged).
  double azimuth_dispersion_rad = 0.0;  // [rad] d
  double site_dispersion_m = 0.0;       // [m] disc radius
};

struct FlightOptions {
  double terminal_altitude_m = 100e3;  // descending height that starts the terminal phase
  double max_duration_s = 3600.0;      // [s] give up if no impact by then
  double sample_step_s = 0.02;         // [s] spacing of the stored truth samples
  double relative_tolerance = 1e-12;   // Dormand-Prince error control
  // [m] (and m/s, kg, and the unit body axis likewise). Velocity and attitude
  // errors are held by this term alone (rtol |v| ~ 3e-9 m/s): at 1e-6 the
  // boost left the truth 1 m off at burn-out and 24 m at impact against a
  // converged run; at 1e-9 it is 1 mm and 2 cm, for the same run time
  // (tests/sim/flight_test.cc, TruthIsConvergedInTheTolerance).
  double absolute_tolerance_m = 1e-9;
  bool rotating_earth = true;          // false: inertial, non-rotating Earth (tests)
  bool atmosphere = true;              // false: vacuum (tests)
  bool point_mass_gravity = false;     // true: mu/r^2 instead of normal gravity (tests)
};

struct TrajectoryState {
  double t_s = 0.0;
  Eigen::Vector3d position_ecef = Eigen::Vector3d::Zero();      // [m]
  Eigen::Vector3d velocity_ecef = Eigen::Vector3d::Zero();      // [m/s]
  Eigen::Vector3d acceleration_ecef = Eigen::Vector3d::Zero();  // [m/s^2] apparent, ECEF
  double mass_kg = 0.0;
  double thrust_n = 0.0;
  Phase phase = Phase::kBoost;
};

struct FlightEvent {
  std::string name;  // launch, burnout, apogee, terminal, impact
  TrajectoryState state;
};

// What a scenario seed's Monte Carlo dispersions drew for the truth
// (DrawTruth in sim/scenario.h) and what the truth flew. The defaults are
// "no dispersion"; SimulateFlight fills the flown kick angle, azimuth and
// pad from its inputs, SimulateScenario sets the whole draw.
struct TruthDraws {
  double cd_scale = 1.0;         // factor on the C_D table (vehicle.cd_dispersion_log_sigma)
  double thrust_scale = 1.0;     // factor on thrust_vac_n
  double burn_time_scale = 1.0;  // factor on burn_time_s and on the pitch program's cut-off
  double kick_angle_offset_rad = 0.0;  // [rad] added to the nominal kick angle
  double azimuth_offset_rad = 0.0;     // [rad] added to the nominal launch azimuth
  // [m] the pad's offset from the nominal one, east and north on the
  // nominal pad's tangent plane.
  Eigen::Vector2d site_offset_en_m = Eigen::Vector2d::Zero();
  double kick_angle_rad = 0.0;   // [rad] kick angle flown
  double azimuth_rad = 0.0;      // [rad] launch azimuth flown
  Geodetic launch_site;          // pad flown

  // Whether anything but the C_D scale differs from the nominal flight.
  bool HasFlightDispersion() const {
    return thrust_scale != 1.0 || burn_time_scale != 1.0 || kick_angle_offset_rad != 0.0 ||
           azimuth_offset_rad != 0.0 || site_offset_en_m != Eigen::Vector2d::Zero();
  }
};

// The truth trajectory: samples every sample_step_s plus one at each event,
// and quintic Hermite interpolation (position, velocity, acceleration at both
// ends: error ~ h^6, < 1e-9 m at 0.02 s) between them. The cut-off is stored
// twice (thrust on, then off) so no interval straddles the discontinuity.
class TruthTrajectory {
 public:
  TruthTrajectory() = default;
  TruthTrajectory(std::vector<TrajectoryState> samples, std::vector<FlightEvent> events);

  const std::vector<TrajectoryState>& samples() const { return samples_; }
  const std::vector<FlightEvent>& events() const { return events_; }
  const FlightEvent& Event(const std::string& name) const;  // throws if absent
  double StartTime() const { return samples_.front().t_s; }
  double EndTime() const { return samples_.back().t_s; }
  double BurnoutTime() const { return Event("burnout").state.t_s; }
  double ImpactTime() const { return Event("impact").state.t_s; }

  // Interpolated state at t in [StartTime, EndTime] (clamped outside).
  TrajectoryState StateAt(double t_s) const;
  Eigen::Vector3d PositionAt(double t_s) const;
  Phase PhaseAt(double t_s) const;

  // The factor on the vehicle's C_D table this truth flew (the seed's
  // Monte Carlo dispersion, set by SimulateScenario; 1 without one).
  double cd_scale() const { return draws_.cd_scale; }
  void set_cd_scale(double scale) { draws_.cd_scale = scale; }
  // All of the seed's draws and the values flown (TruthDraws).
  const TruthDraws& draws() const { return draws_; }
  void set_draws(const TruthDraws& draws) { draws_ = draws; }

 private:
  size_t IntervalIndex(double t_s) const;
  std::vector<TrajectoryState> samples_;
  std::vector<FlightEvent> events_;
  TruthDraws draws_;
};

// Flies the vehicle from the pad to impact. Throws RuntimeFailure if the
// vehicle cannot lift off or does not land within max_duration_s.
TruthTrajectory SimulateFlight(const VehicleConfig& vehicle, const PitchProgram& program,
                               const LaunchSite& site, const FlightOptions& options);

}  // namespace irtrack::sim
