// SPDX-License-Identifier: MIT
#include "detect/limb_mask.h"

#include <opencv2/imgproc.hpp>

#include "core/wgs84.h"

namespace irtrack::detect {

cv::Mat1b LimbExclusionMask(const CameraDescription& camera, int margin_px) {
  if (!camera.has_pose || margin_px <= 0) return {};
  const int width = camera.width_px, height = camera.height_px;
  const Eigen::Matrix3d ecef_from_cam = camera.cam_from_ecef.transpose();
  cv::Mat1b earth(height, width);
  long long earth_pixels = 0;
  for (int y = 0; y < height; ++y) {
    unsigned char* row = earth[y];
    const double ry = (y - camera.cy_px) / camera.fy_px;
    for (int x = 0; x < width; ++x) {
      const Eigen::Vector3d ray(ecef_from_cam * Eigen::Vector3d((x - camera.cx_px) / camera.fx_px, ry, 1.0));
      row[x] = RayHitsWgs84Ellipsoid(camera.position_ecef_m, ray) ? 255 : 0;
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
