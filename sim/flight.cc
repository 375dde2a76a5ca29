// SPDX-License-Identifier: MIT
#include "sim/flight.h"

#include <algorithm>
#include <array>
#include <boost/numeric/odeint.hpp>
#include <cmath>
#include <functional>

#include "core/error.h"
#include "sim/atmosphere.h"
#include "sim/gravity.h"

namespace irtrack::sim {

namespace {

namespace odeint = boost::numeric::odeint;
using State = std::array<double, 10>;  // r(3), v(3), m, b(3)

Eigen::Vector3d Position(const State& x) { return {x[0], x[1], x[2]}; }
Eigen::Vector3d Velocity(const State& x) { return {x[3], x[4], x[5]}; }
Eigen::Vector3d BodyAxis(const State& x) { return Eigen::Vector3d(x[7], x[8], x[9]).normalized(); }

Eigen::Vector3d GeodeticUp(const Eigen::Vector3d& r) {
  const Geodetic g = GeodeticFromEcef(r);
  return EnuFromEcef(g.latitude_rad, g.longitude_rad).row(2);
}

struct Derivatives {
  Eigen::Vector3d acceleration;  // apparent, ECEF
  Eigen::Vector3d body_rate;     // db/dt
  double mass_rate = 0.0;
  double thrust_n = 0.0;
};

class Dynamics {
 public:
  Dynamics(const VehicleConfig& vehicle, const PitchProgram& program, const LaunchSite& site,
           const FlightOptions& options, double cutoff_s)
      : vehicle_(vehicle), program_(program), site_(site), options_(options), cutoff_s_(cutoff_s) {}

  void set_thrust_on(bool on) { thrust_on_ = on; }
  bool thrust_on() const { return thrust_on_; }

  Derivatives Evaluate(const State& x, double t) const {
    const Eigen::Vector3d r = Position(x), v = Velocity(x);
    const double mass = x[6];
    const double height = EllipsoidHeight(r);
    Derivatives d;
    Eigen::Vector3d force = Eigen::Vector3d::Zero();  // specific force [m/s^2]
    double pressure = 0.0;
    const double speed = v.norm();
    if (options_.atmosphere) {
      const AtmosphereState air = StandardAtmosphere1976(height);
      pressure = air.pressure_pa;
      const double q = 0.5 * air.density_kgpm3 * speed * speed;  // dynamic pressure [Pa]
      if (speed > 1e-6) {
        const double cd = vehicle_.DragCoefficient(speed / air.speed_of_sound_mps);
        force -= (q * vehicle_.reference_area_m2 * cd / mass) * (v / speed);
        if (thrust_on_ && vehicle_.cl_alpha_per_rad != 0.0) {
          const Eigen::Vector3d b = BodyAxis(x);
          const Eigen::Vector3d u = v / speed;
          Eigen::Vector3d normal = b - b.dot(u) * u;
          const double sin_alpha = normal.norm();
          if (sin_alpha > 1e-12) {
            const double alpha = std::atan2(sin_alpha, b.dot(u));
            force += (q * vehicle_.reference_area_m2 * vehicle_.cl_alpha_per_rad * alpha / mass) *
                     (normal / sin_alpha);
          }
        }
      }
    }
    if (thrust_on_) {
      const double thrust = vehicle_.thrust_vac_n - pressure * vehicle_.nozzle_exit_area_m2;
      d.thrust_n = std::max(thrust, 0.0);
      force += (d.thrust_n / mass) * BodyAxis(x);
      d.mass_rate = -vehicle_.MassFlow();
      d.body_rate = (CommandedAxis(r, v, t) - BodyAxis(x)) / vehicle_.attitude_time_constant_s;
    } else {
      d.body_rate.setZero();
    }
    const Eigen::Vector3d gravitation =
        options_.point_mass_gravity ? Eigen::Vector3d(-kWgs84Gm / std::pow(r.norm(), 3) * r)
                                    : NormalGravitation(r);
    if (options_.rotating_earth) {
      d.acceleration = EcefAcceleration(gravitation, force, r, v);
    } else {
      d.acceleration = gravitation + force;
    }
    return d;
  }

  void operator()(const State& x, State& dxdt, double t) const {
    const Derivatives d = Evaluate(x, t);
    for (int i = 0; i < 3; ++i) {
      dxdt[i] = x[3 + i];
      dxdt[3 + i] = d.acceleration[i];
      dxdt[7 + i] = d.body_rate[i];
    }
    dxdt[6] = d.mass_rate;
  }

 private:
  Eigen::Vector3d CommandedAxis(const Eigen::Vector3d& r, const Eigen::Vector3d& v, double t) const {
    const Eigen::Vector3d up = GeodeticUp(r);
    if (t < program_.vertical_rise_s) return up;
    if (t < program_.vertical_rise_s + program_.kick_duration_s) {
      const Geodetic g = GeodeticFromEcef(r);
      const Eigen::Matrix3d enu = EnuFromEcef(g.latitude_rad, g.longitude_rad);
      const Eigen::Vector3d heading = std::sin(site_.azimuth_rad) * enu.row(0).transpose() +
                                      std::cos(site_.azimuth_rad) * enu.row(1).transpose();
      const double tilt = program_.kick_angle_rad * (t - program_.vertical_rise_s) /
                          program_.kick_duration_s;
      return std::cos(tilt) * up + std::sin(tilt) * heading;
    }
    const double speed = v.norm();
    return speed > 1e-6 ? Eigen::Vector3d(v / speed) : up;
  }

  const VehicleConfig& vehicle_;
  const PitchProgram& program_;
  const LaunchSite& site_;
  const FlightOptions& options_;
  double cutoff_s_;
  bool thrust_on_ = true;
};

TrajectoryState MakeState(const Dynamics& dynamics, const State& x, double t, Phase phase) {
  const Derivatives d = dynamics.Evaluate(x, t);
  TrajectoryState s;
  s.t_s = t;
  s.position_ecef = Position(x);
  s.velocity_ecef = Velocity(x);
  s.acceleration_ecef = d.acceleration;
  s.mass_kg = x[6];
  s.thrust_n = d.thrust_n;
  s.phase = phase;
  return s;
}

// Finds t in [t0, t1] with f(t) = 0 (f(t0), f(t1) of opposite signs) by
// bisection on the dense output, to 1e-9 s.
template <typename Stepper>
double Bisect(const Stepper& stepper, double t0, double t1,
              const std::function<double(const State&)>& f) {
  State x;
  stepper.calc_state(t0, x);
  const double f0 = f(x);
  for (int i = 0; i < 80 && t1 - t0 > 1e-9; ++i) {
    const double tm = 0.5 * (t0 + t1);
    stepper.calc_state(tm, x);
    if ((f(x) > 0.0) == (f0 > 0.0)) {
      t0 = tm;
    } else {
      t1 = tm;
    }
  }
  return 0.5 * (t0 + t1);
}

double VerticalSpeed(const State& x) { return Velocity(x).dot(GeodeticUp(Position(x))); }

}  // namespace

const char* PhaseName(Phase phase) {
  switch (phase) {
    case Phase::kBoost: return "boost";
    case Phase::kMidcourse: return "midcourse";
    case Phase::kTerminal: return "terminal";
  }
  return "unknown";
}

double VehicleConfig::DragCoefficient(double mach) const {
  if (cd.empty()) return 0.0;
  if (mach <= cd_mach.front()) return cd.front();
  if (mach >= cd_mach.back()) return cd.back();
  const auto it = std::upper_bound(cd_mach.begin(), cd_mach.end(), mach);
  const size_t i = static_cast<size_t>(it - cd_mach.begin()) - 1;
  const double f = (mach - cd_mach[i]) / (cd_mach[i + 1] - cd_mach[i]);
  return cd[i] + f * (cd[i + 1] - cd[i]);
}

TruthTrajectory::TruthTrajectory(std::vector<TrajectoryState> samples, std::vector<FlightEvent> events)
    : samples_(std::move(samples)), events_(std::move(events)) {
  IRTRACK_CHECK(samples_.size() >= 2) << "a trajectory needs two samples";
}

const FlightEvent& TruthTrajectory::Event(const std::string& name) const {
  for (const FlightEvent& e : events_) {
    if (e.name == name) return e;
  }
  throw RuntimeFailure("truth trajectory has no '" + name + "' event");
}

size_t TruthTrajectory::IntervalIndex(double t) const {
  const auto it = std::upper_bound(samples_.begin(), samples_.end(), t,
                                   [](double value, const TrajectoryState& s) { return value < s.t_s; });
  size_t j = static_cast<size_t>(it - samples_.begin());
  if (j == 0) j = 1;
  if (j >= samples_.size()) j = samples_.size() - 1;
  return j - 1;
}

TrajectoryState TruthTrajectory::StateAt(double t) const {
  t = std::clamp(t, StartTime(), EndTime());
  const size_t i = IntervalIndex(t);
  const TrajectoryState& a = samples_[i];
  const TrajectoryState& b = samples_[i + 1];
  const double h = b.t_s - a.t_s;
  if (h <= 0.0) return a;
  const double s = (t - a.t_s) / h, s2 = s * s, s3 = s2 * s, s4 = s3 * s, s5 = s4 * s;
  // Quintic Hermite basis (values, first and second derivatives in s).
  const double h0 = 1 - 10 * s3 + 15 * s4 - 6 * s5, h1 = s - 6 * s3 + 8 * s4 - 3 * s5;
  const double h2 = 0.5 * s2 - 1.5 * s3 + 1.5 * s4 - 0.5 * s5, h3 = 0.5 * s3 - s4 + 0.5 * s5;
  const double h4 = -4 * s3 + 7 * s4 - 3 * s5, h5 = 10 * s3 - 15 * s4 + 6 * s5;
  const double d0 = -30 * s2 + 60 * s3 - 30 * s4, d1 = 1 - 18 * s2 + 32 * s3 - 15 * s4;
  const double d2 = s - 4.5 * s2 + 6 * s3 - 2.5 * s4, d3 = 1.5 * s2 - 4 * s3 + 2.5 * s4;
  const double d4 = -12 * s2 + 28 * s3 - 15 * s4, d5 = 30 * s2 - 60 * s3 + 30 * s4;
  const double e0 = -60 * s + 180 * s2 - 120 * s3, e1 = -36 * s + 96 * s2 - 60 * s3;
  const double e2 = 1 - 9 * s + 18 * s2 - 10 * s3, e3 = 3 * s - 12 * s2 + 10 * s3;
  const double e4 = -24 * s + 84 * s2 - 60 * s3, e5 = 60 * s - 180 * s2 + 120 * s3;
  TrajectoryState out;
  out.t_s = t;
  out.position_ecef = h0 * a.position_ecef + h1 * h * a.velocity_ecef +
                      h2 * h * h * a.acceleration_ecef + h3 * h * h * b.acceleration_ecef +
                      h4 * h * b.velocity_ecef + h5 * b.position_ecef;
  out.velocity_ecef = (d0 * a.position_ecef + d1 * h * a.velocity_ecef +
                       d2 * h * h * a.acceleration_ecef + d3 * h * h * b.acceleration_ecef +
                       d4 * h * b.velocity_ecef + d5 * b.position_ecef) / h;
  out.acceleration_ecef = (e0 * a.position_ecef + e1 * h * a.velocity_ecef +
                           e2 * h * h * a.acceleration_ecef + e3 * h * h * b.acceleration_ecef +
                           e4 * h * b.velocity_ecef + e5 * b.position_ecef) / (h * h);
  out.mass_kg = a.mass_kg + s * (b.mass_kg - a.mass_kg);
  out.thrust_n = a.thrust_n + s * (b.thrust_n - a.thrust_n);
  out.phase = s < 1.0 ? a.phase : b.phase;
  return out;
}

Eigen::Vector3d TruthTrajectory::PositionAt(double t) const { return StateAt(t).position_ecef; }

Phase TruthTrajectory::PhaseAt(double t) const { return StateAt(t).phase; }

TruthTrajectory SimulateFlight(const VehicleConfig& vehicle, const PitchProgram& program,
                               const LaunchSite& site, const FlightOptions& options) {
  const double cutoff_s = std::min(program.cutoff_time_s > 0.0 ? program.cutoff_time_s
                                                               : vehicle.burn_time_s,
                                   vehicle.burn_time_s);
  Dynamics dynamics(vehicle, program, site, options, cutoff_s);

  State x{};
  const Eigen::Vector3d r0 = EcefFromGeodetic(site.geodetic);
  const Eigen::Vector3d up0 = GeodeticUp(r0);
  for (int i = 0; i < 3; ++i) {
    x[i] = r0[i];
    x[7 + i] = up0[i];
  }
  x[6] = vehicle.launch_mass_kg;
  {
    const Derivatives d0 = dynamics.Evaluate(x, 0.0);
    if (d0.acceleration.dot(up0) <= 0.0) {
      throw RuntimeFailure("vehicle cannot lift off: thrust " + std::to_string(d0.thrust_n) +
                           " N does not exceed its weight");
    }
  }

  std::vector<TrajectoryState> samples;
  std::vector<FlightEvent> events;
  samples.push_back(MakeState(dynamics, x, 0.0, Phase::kBoost));
  events.push_back({"launch", samples.back()});

  const double step = options.sample_step_s;
  long long next_k = 1;  // next grid sample index, t = k * step
  auto stepper = odeint::make_dense_output(options.absolute_tolerance_m, options.relative_tolerance,
                                           odeint::runge_kutta_dopri5<State>());

  // Boost: integrate to the cut-off with thrust on.
  stepper.initialize(x, 0.0, 0.01);
  while (true) {
    const auto [t0, t1] = stepper.do_step(std::ref(dynamics));
    const double t_end = std::min(t1, cutoff_s);
    for (; next_k * step < t_end; ++next_k) {
      State xs;
      stepper.calc_state(next_k * step, xs);
      samples.push_back(MakeState(dynamics, xs, next_k * step, Phase::kBoost));
    }
    if (t1 >= cutoff_s) break;
    if (EllipsoidHeight(Position(stepper.current_state())) < -100.0) {
      throw RuntimeFailure("vehicle fell back to the ground during boost");
    }
    (void)t0;
  }
  stepper.calc_state(cutoff_s, x);
  samples.push_back(MakeState(dynamics, x, cutoff_s, Phase::kBoost));
  dynamics.set_thrust_on(false);
  samples.push_back(MakeState(dynamics, x, cutoff_s, Phase::kMidcourse));
  events.push_back({"burnout", samples.back()});
  if (next_k * step == cutoff_s) ++next_k;

  // Midcourse and terminal: no thrust; watch for apogee, terminal, impact.
  stepper.initialize(x, cutoff_s, 0.01);
  Phase phase = Phase::kMidcourse;
  bool past_apogee = false;
  const double terminal_h = options.terminal_altitude_m;
  auto height = [](const State& s) { return EllipsoidHeight(Position(s)); };
  while (true) {
    const auto [t0, t1] = stepper.do_step(std::ref(dynamics));
    if (t1 > options.max_duration_s) {
      throw RuntimeFailure("no impact within flight.max_duration_s = " +
                           std::to_string(options.max_duration_s) + " s");
    }
    State xa, xb;
    stepper.calc_state(t0, xa);
    xb = stepper.current_state();
    // Events inside (t0, t1], in time order.
    struct Pending {
      double t;
      const char* name;
    };
    std::vector<Pending> pending;
    if (!past_apogee && VerticalSpeed(xa) > 0.0 && VerticalSpeed(xb) <= 0.0) {
      pending.push_back({Bisect(stepper, t0, t1, VerticalSpeed), "apogee"});
    }
    if ((past_apogee || !pending.empty()) && phase == Phase::kMidcourse && height(xa) > terminal_h &&
        height(xb) <= terminal_h) {
      pending.push_back({Bisect(stepper, t0, t1, [&](const State& s) { return height(s) - terminal_h; }),
                         "terminal"});
    }
    bool impact = false;
    if (height(xb) <= 0.0) {
      pending.push_back({Bisect(stepper, t0, t1, height), "impact"});
      impact = true;
    }
    std::sort(pending.begin(), pending.end(), [](const Pending& a, const Pending& b) { return a.t < b.t; });
    const double t_stop = impact ? pending.back().t : t1;
    size_t e = 0;
    while (true) {
      const double t_grid = next_k * step;
      const bool grid_next = t_grid <= t_stop && (e == pending.size() || t_grid < pending[e].t);
      if (grid_next) {
        State xs;
        stepper.calc_state(t_grid, xs);
        samples.push_back(MakeState(dynamics, xs, t_grid, phase));
        ++next_k;
        continue;
      }
      if (e == pending.size()) break;
      State xs;
      stepper.calc_state(pending[e].t, xs);
      const std::string name = pending[e].name;
      if (name == "apogee") past_apogee = true;
      if (name == "terminal") phase = Phase::kTerminal;
      TrajectoryState s = MakeState(dynamics, xs, pending[e].t, phase);
      if (samples.back().t_s < s.t_s) samples.push_back(s);
      events.push_back({name, s});
      ++e;
    }
    if (impact) break;
  }
  if (!past_apogee) {
    throw RuntimeFailure("trajectory reached the ground without an apogee after cut-off");
  }
  TruthTrajectory truth(std::move(samples), std::move(events));
  TruthDraws flown;
  flown.kick_angle_rad = program.kick_angle_rad;
  flown.azimuth_rad = site.azimuth_rad;
  flown.launch_site = site.geodetic;
  truth.set_draws(flown);
  return truth;
}

}  // namespace irtrack::sim
