// SPDX-License-Identifier: MIT
// Measurement model: the apparent pixel of the target in a camera at a
// reception time, from the target's ECEF state at that time.
//
//   pixel = PinholeModel(cam_from_ecef * ApparentLineOfSight(...))
//
// The light-time solution needs the target at the emission time t_e =
// t_r - ~0.12 s; it is taken from the state at t_r by a second-order Taylor
// step with the model's own acceleration: the neglected jerk term is
// |j| dt^3 / 6 ~ 1e-6 m for a ballistic target, 1e-9 px.
// Templated (double or ceres::Jet), and the same ApparentLineOfSight that
// renders the truth.
#pragma once

#include <Eigen/Core>

#include "sim/ballistic_propagator.h"
#include "sim/camera_model.h"
#include "sim/line_of_sight.h"
#include "sim/satellite_camera.h"

namespace irtrack::estimate {

// The pixel of a point with ECEF position r, velocity v and acceleration a
// at the reception time (the light-time step from them, as above). Returns
// false if the point is behind the camera (no silent zeros).
template <typename T>
bool PredictPixelFromKinematics(const sim::SatelliteCamera& camera, double receive_time_s,
                                const sim::Vector3<T>& r, const sim::Vector3<T>& v, const sim::Vector3<T>& a,
                                const sim::LosOptions& los_options, T* pixel) {
  const T t_r(receive_time_s);
  auto position_at = [&](const T& t) -> sim::Vector3<T> {
    const T dt = t - t_r;
    return r + v * dt + T(0.5) * a * dt * dt;
  };
  const sim::ApparentLos<T> los =
      sim::ApparentLineOfSight<T>(camera.position_ecef, receive_time_s, position_at, los_options);
  const sim::Vector3<T> d_cam = camera.cam_from_ecef.cast<T>() * los.direction_ecef;
  const T params[4] = {T(camera.intrinsics[0]), T(camera.intrinsics[1]), T(camera.intrinsics[2]),
                       T(camera.intrinsics[3])};
  return sim::PinholeModel::PixelFromCam(params, d_cam.data(), pixel);
}

// Returns false if the target is behind the camera (no silent zeros).
template <typename T>
bool PredictPixel(const sim::SatelliteCamera& camera, double receive_time_s,
                  const sim::Vector6<T>& state_ecef, const sim::BallisticModel& model,
                  const sim::LosOptions& los_options, T* pixel, const T& drag_factor = T(1.0)) {
  const sim::Vector3<T> r = state_ecef.template head<3>();
  const sim::Vector3<T> v = state_ecef.template tail<3>();
  const sim::Vector3<T> a = sim::BallisticDerivative(model, state_ecef, drag_factor).template tail<3>();
  return PredictPixelFromKinematics(camera, receive_time_s, r, v, a, los_options, pixel);
}

}  // namespace irtrack::estimate
