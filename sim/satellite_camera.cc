// SPDX-License-Identifier: MIT
#include "sim/satellite_camera.h"

#include <Eigen/Geometry>
#include <cmath>

#include "core/error.h"

namespace irtrack::sim {

std::optional<Eigen::Vector2d> SatelliteCamera::PixelFromDirection(
    const Eigen::Vector3d& direction_ecef) const {
  const Eigen::Vector3d d_cam = cam_from_ecef * direction_ecef;
  Eigen::Vector2d pixel;
  if (!PinholeModel::PixelFromCam(intrinsics.data(), d_cam.data(), pixel.data())) {
    return std::nullopt;
  }
  return pixel;
}

Eigen::Vector3d SatelliteCamera::DirectionFromPixel(const Eigen::Vector2d& pixel) const {
  return cam_from_ecef.transpose() * PinholeModel::CamRayFromPixel(intrinsics.data(), pixel.data());
}

bool SatelliteCamera::InFov(const Eigen::Vector2d& p) const {
  return p.x() >= -0.5 && p.x() < width_px - 0.5 && p.y() >= -0.5 && p.y() < height_px - 0.5;
}

Eigen::Vector3d SatelliteCamera::InertialVelocityEcef() const {
  return EarthRotationVector().cross(position_ecef);
}

Eigen::Matrix3d CamFromEcefLookAt(const Eigen::Vector3d& boresight, const Eigen::Vector3d& up_hint) {
  const Eigen::Vector3d z = boresight.normalized();
  Eigen::Vector3d up = up_hint - up_hint.dot(z) * z;
  IRTRACK_CHECK(up.norm() > 1e-9 * up_hint.norm()) << "image-up hint is parallel to the boresight";
  up.normalize();
  const Eigen::Vector3d y = -up;         // image down
  const Eigen::Vector3d x = y.cross(z);  // right-handed: x = y cross z
  Eigen::Matrix3d m;
  m.row(0) = x.transpose();
  m.row(1) = y.transpose();
  m.row(2) = z.transpose();
  return m;
}

Eigen::Matrix3d CamFromEcefLookAtGeodetic(const Eigen::Vector3d& satellite, const Geodetic& target) {
  const Eigen::Vector3d target_ecef = EcefFromGeodetic(target);
  const Eigen::Vector3d north = EnuFromEcef(target.latitude_rad, target.longitude_rad).row(1);
  return CamFromEcefLookAt(target_ecef - satellite, north);
}

Eigen::Matrix3d CamFromEcefPanTilt(const Eigen::Vector3d& satellite, double pan_rad,
                                   double tilt_rad) {
  const Eigen::Matrix3d nadir = CamFromEcefLookAt(-satellite, Eigen::Vector3d::UnitZ());
  // Rotating the camera body by R (in camera axes) maps cam_from_ecef to
  // R^T * nadir. Tilt about x by +tilt moves +z towards -y (image up).
  const Eigen::Matrix3d tilt = Eigen::AngleAxisd(tilt_rad, Eigen::Vector3d::UnitX()).toRotationMatrix();
  // Pan about y by +pan moves +z towards +x (image right).
  const Eigen::Matrix3d pan = Eigen::AngleAxisd(pan_rad, Eigen::Vector3d::UnitY()).toRotationMatrix();
  return (tilt * pan).transpose() * nadir;
}

bool LineOfSightClearsEarth(const Eigen::Vector3d& observer, const Eigen::Vector3d& target,
                            double margin_m) {
  // Scale z so each ellipsoid becomes a sphere, then intersect the segment
  // p(s) = observer + s (target - observer), s in [0, 1].
  auto hits = [&](double a, double b, double* s_in, double* s_out) {
    const Eigen::Vector3d scale(1.0 / a, 1.0 / a, 1.0 / b);
    const Eigen::Vector3d o = observer.cwiseProduct(scale);
    const Eigen::Vector3d d = (target - observer).cwiseProduct(scale);
    const double qa = d.squaredNorm(), qb = 2.0 * o.dot(d), qc = o.squaredNorm() - 1.0;
    const double disc = qb * qb - 4.0 * qa * qc;
    if (disc <= 0.0) return false;
    const double root = std::sqrt(disc);
    *s_in = (-qb - root) / (2.0 * qa);
    *s_out = (-qb + root) / (2.0 * qa);
    return true;
  };
  double s_in = 0.0, s_out = 0.0;
  if (hits(kWgs84A, kWgs84B, &s_in, &s_out) && s_in > 0.0 && s_in < 1.0) {
    return false;  // the solid Earth is in the way
  }
  if (hits(kWgs84A + margin_m, kWgs84B + margin_m, &s_in, &s_out) && s_in > 0.0 && s_in < 1.0 &&
      s_out < 1.0) {
    return false;  // through the limb of the atmosphere and out again
  }
  return true;
}

}  // namespace irtrack::sim
