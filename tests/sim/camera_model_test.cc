// SPDX-License-Identifier: MIT
// Pinhole model: round trips over the whole image at GEO ranges, the pixel
// convention (centre of pixel (0,0) at (0,0)), non-square focal lengths,
// behind-camera rejection, and the Jet path against analytic and numeric
// derivatives.
#include "sim/camera_model.h"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <cmath>

#include "core/units.h"
#include "tests/testutil/numeric_diff.h"
#include "tests/testutil/testutil.h"

namespace irtrack::sim {
namespace {

using testutil::EigenNear;
using testutil::PrintFigure;

// The paper's camera: 1280 x 960 px, 2 x 1.6 deg (Table II).
Intrinsics PaperIntrinsics() { return PinholeModel::FromFov(1280, 960, DegToRad(2.0), DegToRad(1.6)); }

TEST(PinholeModel, FromFovPutsTheCentreBetweenTheMiddlePixels) {
  const Intrinsics k = PaperIntrinsics();
  EXPECT_EQ(k[2], 639.5);  // (W - 1) / 2: pixel centres at integers
  EXPECT_EQ(k[3], 479.5);
  // fx = (W/2) / tan(FOVx/2), fy = (H/2) / tan(FOVy/2): not square.
  EXPECT_NEAR(k[0], 640.0 / std::tan(DegToRad(1.0)), 1e-9);
  EXPECT_NEAR(k[1], 480.0 / std::tan(DegToRad(0.8)), 1e-9);
  PrintFigure("fx for 2 deg on 1280 px", k[0], "px");
  PrintFigure("fy for 1.6 deg on 960 px", k[1], "px");
  EXPECT_GT(std::abs(k[0] - k[1]) / k[0], 0.05);  // 36665 vs 34373 px
  // The full FOV spans the outer edges of the outer pixels (u = -0.5 and
  // W - 0.5), so the angle between the two edge rays is the FOV.
  const double left[2] = {-0.5, 479.5}, right[2] = {1279.5, 479.5};
  const double top[2] = {639.5, -0.5}, bottom[2] = {639.5, 959.5};
  auto angle = [&](const double* a, const double* b) {
    return std::acos(PinholeModel::CamRayFromPixel(k.data(), a).dot(PinholeModel::CamRayFromPixel(k.data(), b)));
  };
  EXPECT_NEAR(angle(left, right), DegToRad(2.0), 1e-14);
  EXPECT_NEAR(angle(top, bottom), DegToRad(1.6), 1e-14);
  // The boresight is the image centre.
  const double centre[2] = {639.5, 479.5};
  EXPECT_THAT(PinholeModel::CamRayFromPixel(k.data(), centre), EigenNear(Eigen::Vector3d::UnitZ(), 0.0));
}

TEST(PinholeModel, PixelRayPixelRoundTripOverTheImageAtGeoRanges) {
  const Intrinsics k = PaperIntrinsics();
  double max_error = 0.0;
  for (double u = -0.5; u <= 1279.5; u += 63.25) {
    for (double v = -0.5; v <= 959.5; v += 47.75) {
      const double pixel[2] = {u, v};
      const Eigen::Vector3d ray = PinholeModel::CamRayFromPixel(k.data(), pixel);
      EXPECT_NEAR(ray.norm(), 1.0, 1e-15);
      for (const double range_m : {3.5e7, 3.75e7, 4.2e7}) {  // GEO to a low target
        const Eigen::Vector3d point_cam = range_m * ray;
        double back[2];
        ASSERT_TRUE(PinholeModel::PixelFromCam(k.data(), point_cam.data(), back));
        // Rounding: ~1e-16 relative of fx * X/Z ~ 640 px gives ~1e-13 px.
        EXPECT_NEAR(back[0], u, 1e-9);
        EXPECT_NEAR(back[1], v, 1e-9);
        max_error = std::max({max_error, std::abs(back[0] - u), std::abs(back[1] - v)});
      }
    }
  }
  PrintFigure("pixel -> ray -> pixel max error", max_error, "px");
}

TEST(PinholeModel, RayPixelRayRoundTrip) {
  const Intrinsics k = PaperIntrinsics();
  double max_error = 0.0;
  for (double x = -0.02; x <= 0.02; x += 0.0025) {
    for (double y = -0.015; y <= 0.015; y += 0.0025) {
      const Eigen::Vector3d ray = Eigen::Vector3d(x, y, 1.0).normalized();
      for (const double range_m : {3.5e7, 4.2e7}) {
        const Eigen::Vector3d point = range_m * ray;
        double pixel[2];
        ASSERT_TRUE(PinholeModel::PixelFromCam(k.data(), point.data(), pixel));
        const Eigen::Vector3d back = PinholeModel::CamRayFromPixel(k.data(), pixel);
        max_error = std::max(max_error, (back - ray).norm());
        EXPECT_THAT(back, EigenNear(ray, 1e-15));  // rad; a pixel is 2.7e-5 rad
      }
    }
  }
  PrintFigure("ray -> pixel -> ray max error", max_error, "rad");
}

TEST(PinholeModel, PointsBehindOrInThePlaneAreRejected) {
  const Intrinsics k = PaperIntrinsics();
  double pixel[2] = {-7.0, -7.0};
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(0, 0, -4e7), Eigen::Vector3d(1, 1, 0), Eigen::Vector3d(0, 0, -1e-300)}) {
    EXPECT_FALSE(PinholeModel::PixelFromCam(k.data(), p.data(), pixel)) << p.transpose();
  }
  EXPECT_EQ(pixel[0], -7.0);  // untouched: no silent zeros
  const Eigen::Vector3d nan_point(0, 0, std::nan(""));
  EXPECT_FALSE(PinholeModel::PixelFromCam(k.data(), nan_point.data(), pixel));
}

TEST(PinholeModel, AxesFollowTheImageConvention) {
  // +x_cam is increasing column (u), +y_cam increasing row (v).
  const Intrinsics k = PaperIntrinsics();
  const Eigen::Vector3d right(1e4, 0, 3.7e7), down(0, 1e4, 3.7e7);
  double pr[2], pd[2];
  ASSERT_TRUE(PinholeModel::PixelFromCam(k.data(), right.data(), pr));
  ASSERT_TRUE(PinholeModel::PixelFromCam(k.data(), down.data(), pd));
  EXPECT_GT(pr[0], k[2]);
  EXPECT_EQ(pr[1], k[3]);
  EXPECT_EQ(pd[0], k[2]);
  EXPECT_GT(pd[1], k[3]);
  // 10 km across at 37,000 km is 10/37000 rad * fx = 9.9 px: ~1 km/px.
  EXPECT_NEAR(pr[0] - k[2], k[0] * 1e4 / 3.7e7, 1e-9);
}

TEST(PinholeModel, JetProjectionMatchesDoubleAndAnalyticAndNumericDerivatives) {
  using Jet = ceres::Jet<double, 7>;  // 3 point coordinates + 4 intrinsics
  const Intrinsics k = PaperIntrinsics();
  double max_rel = 0.0;
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(2.1e5, -1.4e5, 3.7e7), Eigen::Vector3d(-3e5, 2.5e5, 3.6e7),
                                   Eigen::Vector3d(0, 0, 4.2e7)}) {
    Jet pj[3], kj[4], uv[2];
    for (int i = 0; i < 3; ++i) pj[i] = Jet(p[i], i);
    for (int i = 0; i < 4; ++i) kj[i] = Jet(k[i], 3 + i);
    ASSERT_TRUE(PinholeModel::PixelFromCam(kj, pj, uv));
    double d[2];
    ASSERT_TRUE(PinholeModel::PixelFromCam(k.data(), p.data(), d));
    EXPECT_NEAR(uv[0].a, d[0], 1e-12);
    EXPECT_NEAR(uv[1].a, d[1], 1e-12);
    // Analytic: du/dX = fx/Z, du/dZ = -fx X/Z^2, du/dfx = X/Z, du/dcx = 1.
    Eigen::Matrix<double, 2, 7> analytic;
    const double z = p.z();
    analytic << k[0] / z, 0, -k[0] * p.x() / (z * z), p.x() / z, 0, 1, 0,  //
        0, k[1] / z, -k[1] * p.y() / (z * z), 0, p.y() / z, 0, 1;
    Eigen::Matrix<double, 2, 7> jet;
    jet.row(0) = uv[0].v.transpose();
    jet.row(1) = uv[1].v.transpose();
    EXPECT_THAT(jet, EigenNear(analytic, 1e-15 * analytic.cwiseAbs().maxCoeff()));
    // Numeric, point columns only (steps 1 m against 3.7e7 m: truncation
    // (h/Z)^4, rounding ~1e-16 * 640 px / 1 m).
    const auto f = [&](const Eigen::VectorXd& x) -> Eigen::VectorXd {
      Eigen::VectorXd out(2);
      PinholeModel::PixelFromCam(k.data(), x.data(), out.data());
      return out;
    };
    const Eigen::MatrixXd numeric = testutil::NumericJacobian(f, p, Eigen::VectorXd::Constant(3, 1.0));
    const double rel = testutil::MaxRelativeError(Eigen::MatrixXd(jet.leftCols<3>()), numeric);
    EXPECT_LT(rel, 1e-7);
    max_rel = std::max(max_rel, rel);
  }
  PrintFigure("projection Jet vs numeric derivative, max relative error", max_rel);
}

TEST(PinholeModel, JetUnprojectionIsTheInverse) {
  using Jet = ceres::Jet<double, 2>;
  const Intrinsics k = PaperIntrinsics();
  const Jet kj[4] = {Jet(k[0]), Jet(k[1]), Jet(k[2]), Jet(k[3])};
  const Jet pixel[2] = {Jet(100.25, 0), Jet(900.75, 1)};
  const Eigen::Matrix<Jet, 3, 1> ray = PinholeModel::CamRayFromPixel(kj, pixel);
  const double pd[2] = {100.25, 900.75};
  const Eigen::Vector3d rd = PinholeModel::CamRayFromPixel(k.data(), pd);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(ray[i].a, rd[i], 1e-16);
  // Projecting the Jet ray again gives the identity Jacobian.
  Jet back[2];
  ASSERT_TRUE(PinholeModel::PixelFromCam(kj, ray.data(), back));
  EXPECT_NEAR(back[0].v[0], 1.0, 1e-9);
  EXPECT_NEAR(back[0].v[1], 0.0, 1e-9);
  EXPECT_NEAR(back[1].v[1], 1.0, 1e-9);
}

}  // namespace
}  // namespace irtrack::sim
