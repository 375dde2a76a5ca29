// SPDX-License-Identifier: MIT
// Pinhole focal-plane model. Parameters, in order: fx, fy, cx, cy [px].
//
// Camera frame: +z along the boresight, +x towards increasing column (image
// right), +y towards increasing row (image down). Image coordinates: u =
// column, v = row, and the centre of pixel (0,0) is at (0,0), OpenCV's own
// convention, so the image centre of a W x H sensor is ((W-1)/2, (H-1)/2)
// and pixel (i, j) covers u in [i-0.5, i+0.5).
//
//   u = fx Xc/Zc + cx,   v = fy Yc/Zc + cy,
//   fx = (W/2) / tan(FOVx/2),   fy = (H/2) / tan(FOVy/2).
//
// (The paper's eq. 5 divides cx, cy by Zc; this is the intended pinhole
// model. 2 x 1.6 deg on 1280 x 960 gives fx != fy; they are kept apart.)
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>

namespace irtrack::sim {

using Intrinsics = std::array<double, 4>;  // fx, fy, cx, cy [px]

struct PinholeModel {
  static constexpr int kNumParams = 4;

  // Intrinsics of a sensor of width x height pixels with the full fields of
  // view fov_x, fov_y [rad].
  static Intrinsics FromFov(int width_px, int height_px, double fov_x_rad, double fov_y_rad) {
    return {0.5 * width_px / std::tan(0.5 * fov_x_rad), 0.5 * height_px / std::tan(0.5 * fov_y_rad),
            0.5 * (width_px - 1), 0.5 * (height_px - 1)};
  }

  // Projects a point or direction in the camera frame. Returns false if it is
  // not in front of the camera (Zc <= 0): no silent zeros.
  template <typename T>
  static bool PixelFromCam(const T* params, const T* point_cam, T* pixel) {
    if (!(point_cam[2] > T(0.0))) return false;
    const T inv_depth = T(1.0) / point_cam[2];
    pixel[0] = params[0] * point_cam[0] * inv_depth + params[2];
    pixel[1] = params[1] * point_cam[1] * inv_depth + params[3];
    return true;
  }

  // Unit line of sight in the camera frame; the inverse of PixelFromCam.
  template <typename T>
  static Eigen::Matrix<T, 3, 1> CamRayFromPixel(const T* params, const T* pixel) {
    Eigen::Matrix<T, 3, 1> ray((pixel[0] - params[2]) / params[0],
                               (pixel[1] - params[3]) / params[1], T(1.0));
    return ray.normalized();
  }
};

}  // namespace irtrack::sim
