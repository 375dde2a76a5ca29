// SPDX-License-Identifier: MIT
// LimbExclusionMask: the band along the Earth's limb is where the pose puts
// it and as wide as asked; no pose, no margin, or no limb in the field give
// no band. And a cameras.yaml entry's pose is read, or rejected by key.
#include "detect/limb_mask.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "core/wgs84.h"

namespace irtrack::detect {
namespace {

// A 1280 x 960 camera at GEO on the equator (ECEF +x) whose boresight is
// tilted from nadir by `off_nadir_rad` towards +y, in the equatorial plane;
// image right (+x) is north. The Earth is towards -v (the top rows).
CameraDescription GeoCamera(double off_nadir_rad) {
  CameraDescription c;
  c.id = "geo";
  c.width_px = 1280;
  c.height_px = 960;
  c.frame_rate_hz = 10.0;
  c.has_pose = true;
  c.position_ecef_m = Eigen::Vector3d(42164e3, 0.0, 0.0);
  const Eigen::Vector3d z(-std::cos(off_nadir_rad), std::sin(off_nadir_rad), 0.0);
  const Eigen::Vector3d x(0.0, 0.0, 1.0);
  const Eigen::Vector3d y = z.cross(x);
  c.cam_from_ecef.row(0) = x.transpose();
  c.cam_from_ecef.row(1) = y.transpose();
  c.cam_from_ecef.row(2) = z.transpose();
  c.fx_px = c.fy_px = 640.0 / std::tan(1.0 * M_PI / 180.0);  // 2 deg across
  c.cx_px = 639.5;
  c.cy_px = 479.5;
  return c;
}

TEST(LimbExclusionMask, IsABandAlongTheLimbAsWideAsAsked) {
  // Boresight tangent to the equator: the limb crosses the image centre.
  const double tangent = std::asin(kWgs84A / 42164e3);
  const cv::Mat1b mask = LimbExclusionMask(GeoCamera(tangent), 32);
  ASSERT_FALSE(mask.empty());
  ASSERT_EQ(mask.rows, 960);
  ASSERT_EQ(mask.cols, 1280);
  EXPECT_TRUE(mask(479, 640));
  EXPECT_TRUE(mask(479 - 30, 640));
  EXPECT_TRUE(mask(479 + 30, 640));
  EXPECT_FALSE(mask(479 - 40, 640)) << "the Earth side beyond the margin";
  EXPECT_FALSE(mask(479 + 40, 640)) << "the space side beyond the margin";
  // The band's rows in the centre column: 32 on each side of the boundary
  // (dilation adds 32 rows of space, erosion takes 32 of Earth).
  int rows = 0;
  for (int y = 0; y < 960; ++y) rows += mask(y, 640) != 0;
  EXPECT_EQ(rows, 64);
}

TEST(LimbExclusionMask, IsEmptyWithoutALimbPoseOrMargin) {
  EXPECT_TRUE(LimbExclusionMask(GeoCamera(0.0), 32).empty()) << "nadir: the Earth fills the field";
  EXPECT_TRUE(LimbExclusionMask(GeoCamera(0.3), 32).empty()) << "17 deg off nadir: only space";
  const double tangent = std::asin(kWgs84A / 42164e3);
  EXPECT_TRUE(LimbExclusionMask(GeoCamera(tangent), 0).empty());
  CameraDescription no_pose = GeoCamera(tangent);
  no_pose.has_pose = false;
  EXPECT_TRUE(LimbExclusionMask(no_pose, 32).empty());
}

ConfigReader Entry(const std::string& extra) {
  return ConfigReader::FromString("id: a\nwidth_px: 64\nheight_px: 48\nframe_rate_hz: 10\nfirst_frame_s: 0\n" + extra,
                                  "cameras.yaml");
}

// The error of a whole pose whose cam_from_ecef is `rows` ("" and a test
// failure if it was accepted).
std::string RotationError(const std::string& rows) {
  try {
    ParseCameraDescription(Entry("position_ecef_m: [42164000, 0, 0]\ncam_from_ecef: " + rows +
                                 "\nfx_px: 1000\nfy_px: 1000\ncx_px: 31.5\ncy_px: 23.5\n"));
  } catch (const ConfigError& e) {
    return e.what();
  }
  ADD_FAILURE() << "cam_from_ecef " << rows << " was accepted";
  return "";
}

TEST(ParseCameraDescription, ReadsThePoseOrNamesTheBadKey) {
  EXPECT_FALSE(ParseCameraDescription(Entry("")).has_pose);
  const std::string pose =
      "position_ecef_m: [42164000, 0, 0]\n"
      "cam_from_ecef: [[0, 0, 1], [0, -1, 0], [1, 0, 0]]\n"
      "fx_px: 1000\nfy_px: 1000\ncx_px: 31.5\ncy_px: 23.5\n";
  const CameraDescription c = ParseCameraDescription(Entry(pose));
  EXPECT_TRUE(c.has_pose);
  EXPECT_EQ(c.position_ecef_m.x(), 42164000.0);
  EXPECT_EQ(c.cam_from_ecef(0, 2), 1.0);
  EXPECT_EQ(c.cy_px, 23.5);
  EXPECT_THAT(RotationError("[[0, 0, 1], [0, 1, 0], [0, 0, 1]]"),
              ::testing::AllOf(::testing::HasSubstr("cam_from_ecef"), ::testing::HasSubstr("rotation")))
      << "a singular cam_from_ecef";
  EXPECT_THROW(ParseCameraDescription(Entry("position_ecef_m: [42164000, 0, 0]\n")), ConfigError)
      << "a position without the rest of the pose";
  EXPECT_THROW(ParseCameraDescription(Entry("fx_px: 1000\n")), ConfigError) << "intrinsics without a position";
  EXPECT_THAT(RotationError("[[1, 0, 0], [0, 1, 0], [0, 0, -1]]"), ::testing::HasSubstr("determinant"))
      << "a reflection as cam_from_ecef";
}

}  // namespace
}  // namespace irtrack::detect
