// SPDX-License-Identifier: MIT
#include "detect/limb_mask.h"

#include <opencv2/imgproc.hpp>

#include "core/wgs84.h"

namespace irtrack::detect {

cv::Mat1b LimbExclusionMask(const CameraDescription& camera, int margin_px) {
  if (!camera.has_pose || margin_px <= 0) return {};
  const int width = camera.width_px, height = camera.height_px;
  const Eigen::Matrix3d ecef_from_cam = camera.cam_from_ecef.transpose();
  auto hits = [&](int x, int y) {
    const Eigen::Vector3d ray(ecef_from_cam *
                              Eigen::Vector3d((x - camera.cx_px) / camera.fx_px, (y - camera.cy_px) / camera.fy_px, 1.0));
    return RayHitsWgs84Ellipsoid(camera.position_ecef_m, ray);
  };
  // The directions that hit a convex body form a convex cone, so when the
  // four corners hit, every pixel does (the renderer's shortcut too): a
  // camera staring at the Earth costs four ray tests, not a million.
  if (hits(0, 0) && hits(width - 1, 0) && hits(0, height - 1) && hits(width - 1, height - 1)) return {};
  cv::Mat1b earth(height, width);
  long long earth_pixels = 0;
  for (int y = 0; y < height; ++y) {
    unsigned char* row = earth[y];
    for (int x = 0; x < width; ++x) {
      row[x] = hits(x, y) ? 255 : 0;
      earth_pixels += row[x] != 0;
    }
  }
  if (earth_pixels == 0 || earth_pixels == static_cast<long long>(width) * height) return {};
  // Band = dilated Earth minus eroded Earth; the frame border replicates,
  // so it is not an edge.
  const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * margin_px + 1, 2 * margin_px + 1));
  cv::Mat1b grown, shrunk;
  cv::dilate(earth, grown, kernel, cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
  cv::erode(earth, shrunk, kernel, cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
  cv::Mat1b band = grown & ~shrunk;
  return band;
}

}  // namespace irtrack::detect
