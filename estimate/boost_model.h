// SPDX-License-Identifier: MIT
// A generic powered-flight model of a single-stage ballistic missile, for
// fitting the boost-phase plume track (estimate/boost_estimator.h). It knows
// nothing of the vehicle that flew: every vehicle constant is a parameter
// with a broad, documented prior (BoostPriors), so the model fits a vehicle
// it has never seen (docs/design.md, "Boost phase").
//
// Parameters (BoostParam; physical values, the solver moves
// p = (phi - reference) / scale, see BoostParameterization):
//   launch_north_m, launch_east_m  [m]  pad offset from a reference point
//                        on the local tangent plane (height: BoostModelConfig
//                        ::pad_height_m, fixed);
//   launch_time_s      [s]  lift-off, since the scenario epoch;
//   azimuth_rad        [rad] flight azimuth, clockwise from north;
//   vertical_rise_s    [s]  thrust along the pad's geodetic up until then;
//   kick_angle_rad     [rad] tilt from up reached at the end of the kick,
//                        the thrust turning at a constant rate over
//                        kick_duration_s (fixed) towards the azimuth;
//                        afterwards a zero-angle-of-attack gravity turn
//                        (thrust along the Earth-relative velocity);
//   depletion_time_s   [s]  when the mass would reach zero at the constant
//                        mass flow, t_m = t0 + m0 / mdot, since the epoch;
//   exhaust_velocity_mps [m/s] effective vacuum exhaust velocity ve = Isp g0;
//                        the rocket equation gives the vacuum thrust
//                        acceleration ve / (t_m - t), and the mass ratio
//                        mu = m / m0 = (t_m - t) / (t_m - t0). (ve and t_m,
//                        not the lift-off acceleration a0 = ve / (t_m - t0),
//                        are the parameters: the observed acceleration fixes
//                        them, while a0 also needs the unseen first seconds;
//                        a0 keeps a prior of its own, BoostPriors.)
//   burnout_time_s     [s]  thrust cut-off, since the epoch (the detector's
//                        burn-out time is its prior);
//   plume_offset_m     [m]  how far the plume's intensity centroid trails
//                        the body along -velocity at plume_reference_height_m,
//                        seen through clear air;
//   plume_offset_slope [m/km] its growth with height (the plume expands as
//                        the air thins);
//   log_beta0          [ln(kg/m^2)] ln of the lift-off ballistic coefficient
//                        m0 / (C_D S); beta = beta0 mu (C_D constant);
//   sea_level_loss     [1] share of the vacuum thrust lost to back-pressure
//                        at sea-level pressure: F = F_vac (1 - loss p / p0);
//   plume_shortening   [1] k: seen through the absorbing air (optical depth
//                        tau, measured from the plume's flux, PlumeSight),
//                        the centroid offset is offset / (1 + k tau): the
//                        lower, trailing part of the plume is dimmed more
//                        (an exponential plume of e-folding length L at
//                        flight-path angle g under an absorber of scale
//                        height H: k = L sin(g) / H, ~0.2-0.6).
// Forces (ECEF, rotating): zonal gravity (sim/gravity.h), Coriolis and
// centrifugal terms, thrust, and drag -rho |v| v / (2 beta) with the 1976
// atmosphere (modelled, not neglected: the launch point is extrapolated
// through the lower atmosphere). Lift, the attitude lag and a Mach-dependent
// C_D are not modelled; after cut-off the body coasts with beta0 mu_bo.
// Validity: single stage, constant mass flow, lift-off from rest on the
// Earth; the fit rejects (returns false for) parameters whose propellant
// would run out (mu <= 0.05) or that start the flight after an observation.
//
// Integration: RK4 on time since lift-off, in equal steps of at most
// max_step_s inside each of the four phases (vertical rise, kick, gravity
// turn, coast), whose bounds are parameters, so the step sizes are too and
// the state is a smooth function of every parameter (no step straddles a
// change of the thrust law). States at the observation times come from the
// steps' cubic Hermite dense output. At 0.5 s steps the integration error
// is ~1 cm and 2e-4 m/s at burn-out (tests/estimate/boost_estimator_test.cc),
// 1e-5 of a pixel at GEO.
// Templated on the scalar so Ceres differentiates it (ceres::Jet).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "core/scalar.h"
#include "sim/atmosphere.h"
#include "sim/ballistic_propagator.h"
#include "sim/earth.h"
#include "sim/gravity.h"

namespace irtrack::estimate {

enum BoostParam : int {
  kLaunchNorth = 0,
  kLaunchEast,
  kLaunchTime,
  kAzimuth,
  kVerticalRise,
  kKickAngle,
  kDepletionTime,
  kExhaustVelocity,
  kBurnoutTime,
  kPlumeOffset,
  kPlumeOffsetSlope,
  kLogBeta0,
  kSeaLevelLoss,
  kPlumeShortening,
  kNumBoostParams
};

// Names as written in estimate_boost.yaml, in BoostParam order.
const std::array<std::string, kNumBoostParams>& BoostParamNames();

using BoostVector = Eigen::Matrix<double, kNumBoostParams, 1>;
using BoostMatrix = Eigen::Matrix<double, kNumBoostParams, kNumBoostParams>;

// Fixed settings of the model (not fitted).
struct BoostModelConfig {
  sim::Geodetic reference;           // pad reference point (height: pad_height_m)
  double pad_height_m = 0.0;         // [m] pad height above the ellipsoid (fixed)
  double kick_duration_s = 10.0;     // [s] the turn from vertical to the kick angle
  double plume_reference_height_m = 50e3;  // [m] where plume_offset_m applies
  double max_step_s = 0.5;           // [s] RK4 step limit
  sim::ZonalGravityModel gravity = sim::Wgs84Zonals(4);
  bool drag = true;
  double drag_ceiling_m = 120e3;     // [m] no drag above (rho < 3e-8 kg/m^3)
};

// phi = reference + scale .* p.
struct BoostParameterization {
  BoostVector reference = BoostVector::Zero();
  BoostVector scale = DefaultScale();
  static BoostVector DefaultScale();

  template <typename T>
  std::array<T, kNumBoostParams> Physical(const T* p) const {
    std::array<T, kNumBoostParams> phi;
    for (int i = 0; i < kNumBoostParams; ++i) phi[i] = T(reference[i]) + T(scale[i]) * p[i];
    return phi;
  }
  BoostVector Parameters(const BoostVector& phi) const { return (phi - reference).cwiseQuotient(scale); }
};

template <typename T>
struct BodyKinematics {
  sim::Vector3<T> position;      // ECEF [m]
  sim::Vector3<T> velocity;      // ECEF [m/s]
  sim::Vector3<T> acceleration;  // ECEF [m/s^2], apparent
};

// The pad frame at geodetic (lat, lon, h): position and unit up, north and
// east, ECEF.
template <typename T>
struct PadFrame {
  sim::Vector3<T> position, up, north, east;
};

template <typename T>
PadFrame<T> MakePadFrame(const T& latitude, const T& longitude, double height_m) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const double e2 = kWgs84F * (2.0 - kWgs84F);
  const T sl = sin(latitude), cl = cos(latitude), so = sin(longitude), co = cos(longitude);
  const T n = T(kWgs84A) / sqrt(T(1.0) - T(e2) * sl * sl);
  PadFrame<T> f;
  f.position = sim::Vector3<T>((n + T(height_m)) * cl * co, (n + T(height_m)) * cl * so,
                               (n * T(1.0 - e2) + T(height_m)) * sl);
  f.up = sim::Vector3<T>(cl * co, cl * so, sl);
  f.north = sim::Vector3<T>(-sl * co, -sl * so, cl);
  f.east = sim::Vector3<T>(-so, co, T(0.0));
  return f;
}

// Radii of curvature at a latitude: meridian M and prime vertical N [m].
inline void CurvatureRadii(double latitude_rad, double* meridian_m, double* prime_vertical_m) {
  const double e2 = kWgs84F * (2.0 - kWgs84F);
  const double s = std::sin(latitude_rad);
  const double w = std::sqrt(1.0 - e2 * s * s);
  *prime_vertical_m = kWgs84A / w;
  *meridian_m = kWgs84A * (1.0 - e2) / (w * w * w);
}

// The pad's geodetic latitude and longitude from the north/east offsets
// (first-order map at the reference point: a parameterization, exact in
// its own terms; the offsets' covariance is in metres at the reference).
template <typename T>
void PadLatLon(const BoostModelConfig& config, const T& north_m, const T& east_m, T* latitude, T* longitude) {
  double m = 0.0, n = 0.0;
  CurvatureRadii(config.reference.latitude_rad, &m, &n);
  *latitude = T(config.reference.latitude_rad) + north_m / T(m + config.pad_height_m);
  *longitude = T(config.reference.longitude_rad) +
               east_m / T((n + config.pad_height_m) * std::cos(config.reference.latitude_rad));
}

// The model: body kinematics at requested times.
template <typename T>
class BoostFlight {
 public:
  BoostFlight(const BoostModelConfig& config, const std::array<T, kNumBoostParams>& phi)
      : config_(config), phi_(phi) {
    T lat, lon;
    PadLatLon(config, phi[kLaunchNorth], phi[kLaunchEast], &lat, &lon);
    pad_ = MakePadFrame(lat, lon, config.pad_height_m);
    using std::cos;
    using std::sin;
    heading_ = cos(phi[kAzimuth]) * pad_.north + sin(phi[kAzimuth]) * pad_.east;
  }

  // Phase bounds in time since lift-off.
  T VerticalEnd() const { return phi_[kVerticalRise]; }
  T KickEnd() const { return phi_[kVerticalRise] + T(config_.kick_duration_s); }
  T BurnoutTau() const { return phi_[kBurnoutTime] - phi_[kLaunchTime]; }
  // Depletion time since lift-off, t_m - t0.
  T DepletionTau() const { return phi_[kDepletionTime] - phi_[kLaunchTime]; }
  // Mass ratio m / m0 at time since lift-off tau (thrusting).
  T MassRatio(const T& tau) const { return T(1.0) - tau / DepletionTau(); }
  // Mass ratio at cut-off.
  T BurnoutMassRatio() const { return MassRatio(BurnoutTau()); }
  const PadFrame<T>& pad() const { return pad_; }

  // Whether the parameters make a flight (phases in order, propellant left).
  bool Valid() const {
    return ScalarPart(phi_[kVerticalRise]) > 0.0 && ScalarPart(KickEnd()) < ScalarPart(BurnoutTau()) &&
           ScalarPart(DepletionTau()) > 0.0 && ScalarPart(phi_[kExhaustVelocity]) > 0.0 &&
           ScalarPart(BurnoutMassRatio()) > 0.05;
  }

  // Time derivative of (r, v) in phase `phase` (0 vertical, 1 kick, 2
  // gravity turn, 3 coast) at time since lift-off tau.
  sim::Vector6<T> Derivative(int phase, const T& tau, const sim::Vector6<T>& x) const {
    using std::cos;
    using std::exp;
    using std::sin;
    const sim::Vector3<T> r = x.template head<3>();
    const sim::Vector3<T> v = x.template tail<3>();
    sim::Vector3<T> force = sim::Vector3<T>::Zero();
    const T mu = phase < 3 ? MassRatio(tau) : BurnoutMassRatio();
    T pressure(0.0), density(0.0);
    const T h = sim::EllipsoidHeightApprox(r);
    const bool in_air = ScalarPart(h) < config_.drag_ceiling_m;
    if (in_air) {
      T temperature;
      sim::Us1976(h, &temperature, &pressure, &density);
    }
    if (phase < 3) {
      sim::Vector3<T> direction;
      if (phase == 0) {
        direction = pad_.up;
      } else if (phase == 1) {
        const T angle = phi_[kKickAngle] * (tau - VerticalEnd()) / T(config_.kick_duration_s);
        direction = cos(angle) * pad_.up + sin(angle) * heading_;
      } else {
        direction = v / v.norm();
      }
      const T loss = phi_[kSeaLevelLoss] * pressure / T(kSeaLevelPressurePa);
      force += (phi_[kExhaustVelocity] / (DepletionTau() - tau) * (T(1.0) - loss)) * direction;
    }
    if (config_.drag && in_air) {
      const T beta = exp(phi_[kLogBeta0]) * mu;
      // |v| made smooth at lift-off (v = 0, where the norm's derivative is
      // undefined); 1 mm/s changes the drag by nothing measurable.
      using std::sqrt;
      const T speed = sqrt(v.squaredNorm() + T(1e-6));
      force -= (T(0.5) * density * speed / beta) * v;
    }
    sim::Vector6<T> d;
    d.template head<3>() = v;
    d.template tail<3>() = sim::EcefAcceleration(sim::ZonalGravity(config_.gravity, r), force, r, v);
    return d;
  }

  // Body kinematics at each of `times` [s since epoch] (ascending), and the
  // state at cut-off. Returns false if the parameters make no flight or a
  // time falls before lift-off.
  bool Kinematics(const std::vector<double>& times, std::vector<BodyKinematics<T>>* out,
                  sim::Vector6<T>* burnout_state = nullptr) const {
    if (!Valid()) return false;
    out->assign(times.size(), BodyKinematics<T>{});
    const T t0 = phi_[kLaunchTime];
    const double last_tau = times.empty() ? 0.0 : times.back() - ScalarPart(t0);
    if (!times.empty() && times.front() - ScalarPart(t0) <= 0.0) return false;
    // The coast runs to the last time (at least one step, so that no
    // step has zero length).
    const T bounds[5] = {T(0.0), VerticalEnd(), KickEnd(), BurnoutTau(),
                         T(std::max(last_tau, ScalarPart(BurnoutTau()) + config_.max_step_s))};
    sim::Vector6<T> x;
    x.template head<3>() = pad_.position;
    x.template tail<3>() = sim::Vector3<T>::Zero();
    size_t k = 0;  // next requested time
    for (int phase = 0; phase < 4; ++phase) {
      const T length = bounds[phase + 1] - bounds[phase];
      const int steps = std::max(1, static_cast<int>(std::ceil(ScalarPart(length) / config_.max_step_s - 1e-9)));
      const T h = length / T(static_cast<double>(steps));
      T tau = bounds[phase];
      sim::Vector6<T> f = Derivative(phase, tau, x);
      for (int s = 0; s < steps; ++s) {
        const sim::Vector6<T> k2 = Derivative(phase, tau + T(0.5) * h, sim::Vector6<T>(x + T(0.5) * h * f));
        const sim::Vector6<T> k3 = Derivative(phase, tau + T(0.5) * h, sim::Vector6<T>(x + T(0.5) * h * k2));
        const sim::Vector6<T> k4 = Derivative(phase, tau + h, sim::Vector6<T>(x + h * k3));
        const sim::Vector6<T> x1 = x + (h / T(6.0)) * (f + T(2.0) * k2 + T(2.0) * k3 + k4);
        const T tau1 = tau + h;
        const sim::Vector6<T> f1 = Derivative(phase, tau1, x1);
        // Requested times in (tau, tau1] (the last phase takes the rest).
        const double end = (phase == 3 && s == steps - 1) ? 1e300 : ScalarPart(tau1);
        while (k < times.size() && times[k] - ScalarPart(t0) <= end) {
          const T s_frac = (T(times[k]) - t0 - tau) / h;
          (*out)[k] = Interpolate(x, f, x1, f1, h, s_frac);
          ++k;
        }
        x = x1;
        f = f1;
        tau = tau1;
      }
      if (phase == 2 && burnout_state != nullptr) *burnout_state = x;
    }
    return true;
  }

  static constexpr double kSeaLevelPressurePa = 101325.0;

 private:
  // Cubic Hermite of position (with velocity) and velocity (with
  // acceleration) at fraction s of a step; the acceleration linear between
  // the steps' ends (it enters the pixel only through the ~0.12 s light
  // time, where 1e-3 of it is ~1e-8 px).
  static BodyKinematics<T> Interpolate(const sim::Vector6<T>& x0, const sim::Vector6<T>& f0,
                                       const sim::Vector6<T>& x1, const sim::Vector6<T>& f1, const T& h,
                                       const T& s) {
    const T s2 = s * s, s3 = s2 * s;
    const T h00 = T(2.0) * s3 - T(3.0) * s2 + T(1.0), h10 = (s3 - T(2.0) * s2 + s) * h,
            h01 = T(-2.0) * s3 + T(3.0) * s2, h11 = (s3 - s2) * h;
    const sim::Vector6<T> x = h00 * x0 + h10 * f0 + h01 * x1 + h11 * f1;
    BodyKinematics<T> k;
    k.position = x.template head<3>();
    k.velocity = x.template tail<3>();
    k.acceleration = (T(1.0) - s) * f0.template tail<3>() + s * f1.template tail<3>();
    return k;
  }

  const BoostModelConfig& config_;
  std::array<T, kNumBoostParams> phi_;
  PadFrame<T> pad_;
  sim::Vector3<T> heading_;
};

// How a detection sees the plume (estimate/boost_observations.h): the
// plume's share w of the detected flux (1 while the plume outshines the
// body) and the optical depth tau of the air it is seen through (-ln of its
// flux over the plateau's; 0 in clear air).
struct PlumeSight {
  double share = 1.0;
  double depth = 0.0;
};

// Where the plume's intensity centroid is: the body moved back along its
// velocity by w (d0 + d1 (h - h_ref) / 1 km) / (1 + k tau).
template <typename T>
sim::Vector3<T> PlumeCentroid(const BoostModelConfig& config, const std::array<T, kNumBoostParams>& phi,
                              const BodyKinematics<T>& body, const PlumeSight& sight) {
  const T h = sim::EllipsoidHeightApprox(body.position);
  const T offset =
      (phi[kPlumeOffset] + phi[kPlumeOffsetSlope] * (h - T(config.plume_reference_height_m)) / T(1000.0)) /
      (T(1.0) + phi[kPlumeShortening] * T(sight.depth));
  return body.position - (T(sight.share) * offset / body.velocity.norm()) * body.velocity;
}

}  // namespace irtrack::estimate
