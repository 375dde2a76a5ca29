// SPDX-License-Identifier: MIT
#include "render/psf.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/error.h"

namespace irtrack::render {

double TargetStamp::Sum() const { return empty() ? 0.0 : cv::sum(electrons)[0]; }

double TargetStamp::Max() const {
  if (empty()) return 0.0;
  double max_value = 0.0;
  cv::minMaxLoc(electrons, nullptr, &max_value);
  return max_value;
}

double PixelFraction1D(double pixel_px, double center_px, double sigma_px) {
  const double inv = 1.0 / (std::numbers::sqrt2 * sigma_px);
  return 0.5 * (std::erf((pixel_px + 0.5 - center_px) * inv) -
                std::erf((pixel_px - 0.5 - center_px) * inv));
}

namespace {

// P(x; u, sigma) for the n pixels starting at `first`, from n + 1 edge erfs.
void Fractions(int first, int n, double center_px, double sigma_px, double* out) {
  const double inv = 1.0 / (std::numbers::sqrt2 * sigma_px);
  double previous = std::erf((first - 0.5 - center_px) * inv);
  for (int i = 0; i < n; ++i) {
    const double next = std::erf((first + i + 0.5 - center_px) * inv);
    out[i] = 0.5 * (next - previous);
    previous = next;
  }
}

}  // namespace

TargetStamp RenderBlobs(const std::vector<Blob>& blobs, int width_px, int height_px,
                        double window_sigmas) {
  TargetStamp stamp;
  if (blobs.empty()) return stamp;
  double u_min = blobs[0].u_px, u_max = u_min, v_min = blobs[0].v_px, v_max = v_min;
  double sigma_max = 0.0;
  for (const Blob& b : blobs) {
    IRTRACK_CHECK(b.sigma_px > 0.0 && std::isfinite(b.u_px) && std::isfinite(b.v_px))
        << "blob with sigma " << b.sigma_px << " at (" << b.u_px << ", " << b.v_px << ")";
    u_min = std::min(u_min, b.u_px);
    u_max = std::max(u_max, b.u_px);
    v_min = std::min(v_min, b.v_px);
    v_max = std::max(v_max, b.v_px);
    sigma_max = std::max(sigma_max, b.sigma_px);
  }
  const double half = window_sigmas * sigma_max + 1.0;
  // Pixel i covers [i - 1/2, i + 1/2): the window holds every pixel that
  // overlaps [u_min - half, u_max + half].
  const double x0 = std::max(0.0, std::floor(u_min - half + 0.5));
  const double x1 = std::min(width_px - 1.0, std::floor(u_max + half + 0.5));
  const double y0 = std::max(0.0, std::floor(v_min - half + 0.5));
  const double y1 = std::min(height_px - 1.0, std::floor(v_max + half + 0.5));
  if (x1 < x0 || y1 < y0) return stamp;
  stamp.x0 = static_cast<int>(x0);
  stamp.y0 = static_cast<int>(y0);
  const int nx = static_cast<int>(x1 - x0) + 1;
  const int ny = static_cast<int>(y1 - y0) + 1;
  cv::Mat1d sum(ny, nx, 0.0);
  std::vector<double> fx(nx), fy(ny);
  for (const Blob& b : blobs) {
    Fractions(stamp.x0, nx, b.u_px, b.sigma_px, fx.data());
    Fractions(stamp.y0, ny, b.v_px, b.sigma_px, fy.data());
    for (int j = 0; j < ny; ++j) {
      const double wy = b.electrons * fy[j];
      double* row = sum[j];
      for (int i = 0; i < nx; ++i) row[i] += wy * fx[i];
    }
  }
  sum.convertTo(stamp.electrons, CV_32F);
  return stamp;
}

}  // namespace irtrack::render
