// SPDX-License-Identifier: MIT
// A staring camera on a satellite that is fixed in ECEF (a geosynchronous
// satellite held on station; Table II of the paper gives positions in LLA).
//
// Pointing:
// - look_at (default): the boresight points from the satellite at a geodetic
//   point; image "up" (-y_cam) is the local north at that point, projected
//   onto the image plane.
// - pan_tilt (the paper's eq. 3, interpreted): start from the nadir view
//   (boresight to the Earth's centre, image up towards the +z ECEF pole
//   projected on the image plane), then tilt about the camera x axis
//   (positive tilt moves the boresight north, i.e. towards image up) and pan
//   about the new camera y axis (positive pan moves the boresight east for a
//   camera whose image right points east). The paper's
//   C = Rz(pan) Rx(-pi/2 + tilt) names the same two rotations for its own
//   choice of axes; the equation alone does not fix signs or order, so
//   irtrack states its own here and tests them.
//
// cam_from_ecef: rows are the camera x, y, z axes expressed in ECEF, so
// a direction d_ecef maps to d_cam = cam_from_ecef * d_ecef.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>

#include "sim/camera_model.h"
#include "sim/earth.h"

namespace irtrack::sim {

struct SatelliteCamera {
  std::string id;
  Eigen::Vector3d position_ecef = Eigen::Vector3d::Zero();     // [m]
  Eigen::Matrix3d cam_from_ecef = Eigen::Matrix3d::Identity();  // rows: camera axes in ECEF
  Intrinsics intrinsics{};  // fx, fy, cx, cy [px]
  int width_px = 0;
  int height_px = 0;
  double frame_rate_hz = 0.0;  // [Hz]
  double first_frame_s = 0.0;  // [s] time tag (mid-exposure) of frame 0
  long long num_frames = 0;

  // Mid-exposure time of frame k [s], computed, never accumulated.
  double FrameTime(long long k) const { return first_frame_s + static_cast<double>(k) / frame_rate_hz; }

  // Pixel of an ECEF direction (need not be unit); nullopt if behind.
  std::optional<Eigen::Vector2d> PixelFromDirection(const Eigen::Vector3d& direction_ecef) const;
  // Unit ECEF direction of a pixel.
  Eigen::Vector3d DirectionFromPixel(const Eigen::Vector2d& pixel) const;
  // Whether a pixel position lies on the sensor (u in [-0.5, W-0.5), ...).
  bool InFov(const Eigen::Vector2d& pixel) const;
  // Satellite velocity in the inertial frame, expressed in ECEF axes [m/s].
  Eigen::Vector3d InertialVelocityEcef() const;
};

// Rotation whose boresight (+z) points along `boresight_ecef` and whose image
// up (-y) is `up_hint_ecef` projected onto the image plane.
Eigen::Matrix3d CamFromEcefLookAt(const Eigen::Vector3d& boresight_ecef,
                                  const Eigen::Vector3d& up_hint_ecef);
// look_at pointing at a geodetic target with image up towards local north there.
Eigen::Matrix3d CamFromEcefLookAtGeodetic(const Eigen::Vector3d& satellite_ecef,
                                          const Geodetic& target);
// The pan/tilt pointing described above [rad].
Eigen::Matrix3d CamFromEcefPanTilt(const Eigen::Vector3d& satellite_ecef, double pan_rad,
                                   double tilt_rad);

// Whether the straight segment from `observer` to `target` (ECEF) clears the
// Earth: it must not pass through the WGS84 ellipsoid, and it must not graze
// the atmosphere shell of thickness `margin_m` and leave it again before the
// target (a limb view through the atmosphere). A target inside the shell
// seen from above is visible.
bool LineOfSightClearsEarth(const Eigen::Vector3d& observer_ecef,
                            const Eigen::Vector3d& target_ecef, double margin_m);

}  // namespace irtrack::sim
