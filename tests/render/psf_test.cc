// SPDX-License-Identifier: MIT
#include "render/psf.h"

#include <gtest/gtest.h>

#include <cmath>

namespace irtrack::render {
namespace {

struct Moments {
  double sum = 0.0;
  double u = 0.0;
  double v = 0.0;
};

Moments StampMoments(const TargetStamp& stamp) {
  Moments m;
  for (int j = 0; j < stamp.electrons.rows; ++j) {
    for (int i = 0; i < stamp.electrons.cols; ++i) {
      const double e = stamp.electrons(j, i);
      m.sum += e;
      m.u += e * (stamp.x0 + i);  // pixel centre of column x0 + i is at u = x0 + i
      m.v += e * (stamp.y0 + j);
    }
  }
  m.u /= m.sum;
  m.v /= m.sum;
  return m;
}

TEST(PixelFraction1D, SumsToOneAndIsCentredOnThePixelConvention) {
  for (double sigma : {0.3, 0.7, 1.5}) {
    for (double c : {-0.5, -0.2, 0.0, 0.37, 0.5}) {
      double sum = 0.0, moment = 0.0;
      for (int i = -20; i <= 20; ++i) {
        const double f = PixelFraction1D(i, c, sigma);
        sum += f;
        moment += i * f;
      }
      EXPECT_NEAR(sum, 1.0, 1e-12);
      // Pixel-sampling bias: periodic, amplitude ~exp(-2 pi^2 sigma^2)/pi
      // (0.054 px at sigma = 0.3, 6e-6 px at 0.7).
      EXPECT_NEAR(moment, c, sigma < 0.5 ? 0.06 : 1e-4) << sigma << " " << c;
    }
  }
  // A Gaussian centred on pixel 0 puts its largest share there, and pixel 0
  // covers [-0.5, 0.5): a centre at -0.5 splits evenly between pixels -1 and 0.
  EXPECT_NEAR(PixelFraction1D(0, -0.5, 0.7), PixelFraction1D(-1, -0.5, 0.7), 1e-15);
}

// The pixel convention of docs/design.md, pinned: a blob at (u, v) over a grid of
// subpixel positions has its stamp centroid at (u, v) within 0.01 px (in
// fact 1e-4 px at sigma = 0.7) and its sum equal to its electrons.
TEST(RenderBlobs, CentroidAndFluxOverASubpixelGrid) {
  for (double sigma : {0.5, 0.7, 1.5}) {
    for (double du = 0.0; du < 1.0; du += 0.125) {
      for (double dv = 0.0; dv < 1.0; dv += 0.125) {
        const Blob blob{30.0 + du, 20.0 + dv, sigma, 1e4};
        const TargetStamp stamp = RenderBlobs({blob}, 64, 48, 5.0);
        const Moments m = StampMoments(stamp);
        EXPECT_NEAR(m.u, blob.u_px, 0.01);
        EXPECT_NEAR(m.v, blob.v_px, 0.01);
        if (sigma >= 0.7) {
          EXPECT_NEAR(m.u, blob.u_px, 2e-4);
          EXPECT_NEAR(m.v, blob.v_px, 2e-4);
        }
        EXPECT_NEAR(m.sum / blob.electrons, 1.0, 1e-5);
      }
    }
  }
}

TEST(RenderBlobs, SumsSeveralBlobsAndClipsToTheSensor) {
  const std::vector<Blob> blobs = {{10.0, 10.0, 0.7, 100.0}, {12.5, 11.0, 1.0, 300.0}};
  const TargetStamp stamp = RenderBlobs(blobs, 64, 64, 5.0);
  const Moments m = StampMoments(stamp);
  EXPECT_NEAR(m.sum, 400.0, 1e-3);
  EXPECT_NEAR(m.u, (10.0 * 100 + 12.5 * 300) / 400, 1e-3);
  // Near the corner, the window starts at pixel 0 and loses the flux off the sensor.
  const TargetStamp corner = RenderBlobs({{0.0, 0.0, 0.7, 100.0}}, 64, 64, 5.0);
  EXPECT_EQ(corner.x0, 0);
  EXPECT_EQ(corner.y0, 0);
  EXPECT_NEAR(corner.Sum(), 100.0 * std::pow(PixelFraction1D(0, 0, 0.7) + 0.5 * (1 - PixelFraction1D(0, 0, 0.7)), 2), 1e-3);
  // Off the sensor: empty.
  EXPECT_TRUE(RenderBlobs({{-40.0, 10.0, 0.7, 100.0}}, 64, 64, 5.0).empty());
  EXPECT_TRUE(RenderBlobs({}, 64, 64, 5.0).empty());
}

}  // namespace
}  // namespace irtrack::render
