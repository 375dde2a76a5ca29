// SPDX-License-Identifier: MIT
// Ballistic propagator for the estimator, templated on the scalar so that
// Ceres differentiates through it (ceres::Jet).
//
// State: ECEF position [m] and velocity [m/s], 6 numbers. Dynamics in the
// rotating ECEF frame:
//   a = g_zonal(r) - 2 w x v - w x (w x r) + a_drag,
//   a_drag = -rho(h) |v| v / (2 beta),   beta = m / (C_D(Mach) S) [kg/m^2],
// with the zonal gravity of sim/gravity.h (J2..J8 of WGS84 normal gravity by
// default, which is the truth's gravity to ~1e-12), the 1976 atmosphere of
// sim/atmosphere.h and the height of EllipsoidHeightApprox() (0.7 m error
// at 120 km, 1e-4 of the density there; immaterial). Drag is optional: off, the
// propagator is the pure midcourse model.
//
// Integration: classical 4th-order Runge-Kutta with fixed steps of at most
// max_step_s (atmosphere_max_step_s below atmosphere_top_m). PropagateTo
// steps exactly onto its end time; PropagateToTimes steps at the limits and
// takes the requested times between steps from the steps' cubic-Hermite
// dense output, so unsynchronised cameras get their own times without
// shortening the steps. At 1 s steps in vacuum the local error is
// ~(h/806 s)^5 of the orbit: far below a millimetre over a flight.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <vector>

#include "core/error.h"
#include "core/scalar.h"
#include "sim/atmosphere.h"
#include "sim/earth.h"
#include "sim/gravity.h"

namespace irtrack::sim {

template <typename T>
using Vector6 = Eigen::Matrix<T, 6, 1>;

struct DragModel {
  bool enabled = false;
  double mass_kg = 0.0;             // [kg]
  double reference_area_m2 = 0.0;   // [m^2]
  std::vector<double> cd_mach;      // Mach table (ascending); one entry: constant C_D
  std::vector<double> cd;           // C_D values

  // Constant ballistic coefficient beta = m / (C_D S) [kg/m^2].
  static DragModel FromBallisticCoefficient(double beta_kgpm2) {
    DragModel m;
    m.enabled = true;
    m.mass_kg = beta_kgpm2;
    m.reference_area_m2 = 1.0;
    m.cd_mach = {0.0};
    m.cd = {1.0};
    return m;
  }
};

struct BallisticModel {
  ZonalGravityModel gravity = Wgs84Zonals(8);
  bool rotating_earth = true;
  DragModel drag;
  double max_step_s = 1.0;             // [s]
  double atmosphere_max_step_s = 0.05; // [s] below atmosphere_top_m with drag on
  double atmosphere_top_m = 120e3;     // [m]
  // [m] no drag above: at 200 km it is ~5e-11 m/s^2 for beta ~ 1e4 kg/m^2
  // (3 mm over a 600 s flight) and skipping the atmosphere model there
  // halves the cost of a propagation.
  double drag_ceiling_m = 200e3;
};

// Height above the WGS84 ellipsoid [m]: the distance from the centre minus
// the ellipsoid's geocentric radius in that direction. It ignores the angle
// (~e^2 sin 2 lat / 2) between the radius and the ellipsoid normal, so it
// reads high by ~5.6e-6 h at 45 deg: 0.34 m at 60 km, 0.66 m at 120 km, 4.9 m
// at 1000 km (tests/sim/ballistic_propagator_test.cc).
template <typename T>
T EllipsoidHeightApprox(const Vector3<T>& r) {
  using std::sqrt;
  const T rn = r.norm();
  const T s2 = r.z() * r.z() / (rn * rn);
  const T c2 = T(1.0) - s2;
  const T a = T(kWgs84A), b = T(kWgs84B);
  return rn - a * b / sqrt(b * b * c2 + a * a * s2);
}

template <typename T>
T LinearTable(const std::vector<double>& x, const std::vector<double>& y, const T& at) {
  if (x.size() == 1 || at <= T(x.front())) return T(y.front());
  if (at >= T(x.back())) return T(y.back());
  const double v = ScalarPart(at);
  const size_t i = static_cast<size_t>(std::upper_bound(x.begin(), x.end(), v) - x.begin()) - 1;
  const T f = (at - T(x[i])) / T(x[i + 1] - x[i]);
  return T(y[i]) + f * T(y[i + 1] - y[i]);
}

// Time derivative of the 6-state. `drag_factor` multiplies the drag (it is
// beta_model / beta_true: an estimator fits its logarithm).
template <typename T>
Vector6<T> BallisticDerivative(const BallisticModel& model, const Vector6<T>& x,
                               const T& drag_factor = T(1.0)) {
  using std::sqrt;
  const Vector3<T> r = x.template head<3>();
  const Vector3<T> v = x.template tail<3>();
  Vector3<T> force = Vector3<T>::Zero();
  if (model.drag.enabled) {
    const T h = EllipsoidHeightApprox(r);
    if (h < T(model.drag_ceiling_m)) {
      T temperature, pressure, density;
      Us1976(h, &temperature, &pressure, &density);
      const T speed = v.norm();
      const T sound = SpeedOfSound1976(h, temperature);
      const T cd = LinearTable(model.drag.cd_mach, model.drag.cd, T(speed / sound));
      force = -(T(0.5) * density * speed * cd * T(model.drag.reference_area_m2 / model.drag.mass_kg) *
                drag_factor) * v;
    }
  }
  const Vector3<T> g = ZonalGravity(model.gravity, r);
  Vector6<T> d;
  d.template head<3>() = v;
  if (model.rotating_earth) {
    d.template tail<3>() = EcefAcceleration(g, force, r, v);
  } else {
    d.template tail<3>() = g + force;
  }
  return d;
}

// One RK4 step of length h (h may be negative).
template <typename T>
Vector6<T> Rk4Step(const BallisticModel& model, const Vector6<T>& x, double h,
                   const T& drag_factor = T(1.0)) {
  const T hh(h);
  const Vector6<T> k1 = BallisticDerivative(model, x, drag_factor);
  const Vector6<T> k2 = BallisticDerivative(model, Vector6<T>(x + T(0.5) * hh * k1), drag_factor);
  const Vector6<T> k3 = BallisticDerivative(model, Vector6<T>(x + T(0.5) * hh * k2), drag_factor);
  const Vector6<T> k4 = BallisticDerivative(model, Vector6<T>(x + hh * k3), drag_factor);
  return x + (hh / T(6.0)) * (k1 + T(2.0) * k2 + T(2.0) * k3 + k4);
}

template <typename T>
double StepLimit(const BallisticModel& model, const Vector6<T>& x) {
  if (model.drag.enabled &&
      ScalarPart(EllipsoidHeightApprox(Vector3<T>(x.template head<3>()))) < model.atmosphere_top_m) {
    return model.atmosphere_max_step_s;
  }
  return model.max_step_s;
}

// Propagates x0 (at t0) to t1 in steps of at most the model's limits.
template <typename T>
Vector6<T> PropagateTo(const BallisticModel& model, double t0, const Vector6<T>& x0, double t1,
                       const T& drag_factor = T(1.0)) {
  Vector6<T> x = x0;
  double t = t0;
  const double direction = t1 >= t0 ? 1.0 : -1.0;
  while (direction * (t1 - t) > 1e-12) {
    const double limit = StepLimit(model, x);
    const double remaining = std::abs(t1 - t);
    // Equal steps over the rest of the interval, so no tiny last step.
    // (At least one step: an interval below 1e-9 of the limit gave 0 steps.)
    const double h = remaining / std::max(1.0, std::ceil(remaining / limit - 1e-9));
    x = Rk4Step(model, x, direction * std::min(h, remaining), drag_factor);
    t += direction * std::min(h, remaining);
  }
  return x;
}

// State at fraction tau in [0, 1] of a step of signed length h from
// (x0, f0) to (x1, f1), f the time derivatives: cubic Hermite, each
// component with its own derivative (position with the velocity, velocity
// with the acceleration). Over a 1 s step in vacuum its error is ~h^4/384
// of the fourth derivative: ~1e-7 m and ~1e-10 m/s, far below the RK4 step's.
template <typename T>
Vector6<T> HermiteState(const Vector6<T>& x0, const Vector6<T>& f0, const Vector6<T>& x1, const Vector6<T>& f1,
                        double h, double tau) {
  const double t2 = tau * tau, t3 = t2 * tau;
  const T h00(2.0 * t3 - 3.0 * t2 + 1.0), h10((t3 - 2.0 * t2 + tau) * h), h01(-2.0 * t3 + 3.0 * t2),
      h11((t3 - t2) * h);
  return h00 * x0 + h10 * f0 + h01 * x1 + h11 * f1;
}

// One RK4 step from x with its derivative k1 already known.
template <typename T>
Vector6<T> Rk4StepFrom(const BallisticModel& model, const Vector6<T>& x, const Vector6<T>& k1, double h,
                       const T& drag_factor) {
  const T hh(h);
  const Vector6<T> k2 = BallisticDerivative(model, Vector6<T>(x + T(0.5) * hh * k1), drag_factor);
  const Vector6<T> k3 = BallisticDerivative(model, Vector6<T>(x + T(0.5) * hh * k2), drag_factor);
  const Vector6<T> k4 = BallisticDerivative(model, Vector6<T>(x + hh * k3), drag_factor);
  return x + (hh / T(6.0)) * (k1 + T(2.0) * k2 + T(2.0) * k3 + k4);
}

// States at each of `times` (any order, any side of t0), in the same order.
// The integration steps at the model's limits (equal steps over the rest of
// the interval, as PropagateTo) from t0 towards the farthest time and does
// not stop at the requested times: those between two steps come from the
// steps' dense output (HermiteState). Observations of two unsynchronised
// 10 Hz cameras are ~0.05 s apart; stepping onto each of them was ~20x the
// work of 1 s steps in vacuum.
template <typename T>
std::vector<Vector6<T>> PropagateToTimes(const BallisticModel& model, double t0,
                                         const Vector6<T>& x0, const std::vector<double>& times,
                                         const T& drag_factor = T(1.0)) {
  for (const double t : times) IRTRACK_CHECK(std::isfinite(t)) << "requested time " << t;
  std::vector<size_t> order(times.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return times[a] < times[b]; });
  std::vector<Vector6<T>> out(times.size());
  constexpr double kSameTime = 1e-12;  // [s]
  // One direction: `idx` in the order of increasing distance from t0.
  auto sweep = [&](const std::vector<size_t>& idx) {
    if (idx.empty()) return;
    const double last = times[idx.back()];
    const double direction = last >= t0 ? 1.0 : -1.0;
    Vector6<T> x = x0;
    Vector6<T> f = BallisticDerivative(model, x, drag_factor);
    double t = t0;
    size_t k = 0;
    while (k < idx.size() && std::abs(times[idx[k]] - t) <= kSameTime) out[idx[k++]] = x;
    while (k < idx.size()) {
      const double limit = StepLimit(model, x);
      const double remaining = std::abs(last - t);
      const double h = direction * remaining / std::max(1.0, std::ceil(remaining / limit - 1e-9));
      const Vector6<T> x1 = Rk4StepFrom(model, x, f, h, drag_factor);
      const double t1 = t + h;
      const Vector6<T> f1 = BallisticDerivative(model, x1, drag_factor);
      // The requested times in (t, t1].
      while (k < idx.size() && direction * (times[idx[k]] - t1) <= kSameTime) {
        const double at = times[idx[k]];
        out[idx[k]] = std::abs(at - t1) <= kSameTime ? x1 : HermiteState(x, f, x1, f1, h, (at - t) / h);
        ++k;
      }
      x = x1;
      f = f1;
      t = t1;
    }
  };
  const auto first_after = std::find_if(order.begin(), order.end(), [&](size_t i) { return times[i] >= t0; });
  sweep(std::vector<size_t>(first_after, order.end()));
  sweep(std::vector<size_t>(std::make_reverse_iterator(first_after), order.rend()));
  return out;
}

}  // namespace irtrack::sim
