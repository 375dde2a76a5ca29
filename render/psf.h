// SPDX-License-Identifier: MIT
// Image formation of the target: a sum of circular Gaussian blobs, each
// integrated exactly over the pixel areas.
//
// A blob of E electrons centred at (u, v) [px] with standard deviation
// sigma [px] puts on the pixel whose centre is (x, y)
//   E * P(x; u, sigma) * P(y; v, sigma),
//   P(x; u, sigma) = 1/2 [erf((x + 1/2 - u) / (sqrt2 sigma))
//                         - erf((x - 1/2 - u) / (sqrt2 sigma))],
// the Gaussian integrated over the unit square of the pixel (pixel
// convention of docs/design.md: the centre of pixel (0,0) is at (0,0), u along
// columns, pixel i covers u in [i - 1/2, i + 1/2)). This is the model the
// detector fits (detect/psf_model.h); the two are kept equal by tests.
// Separable: a window needs one erf per column edge and one per row edge
// per blob. The sum of the stamp equals the blob electrons up to the flux
// beyond the window (window_sigmas = 5: < 6e-7 of it) and beyond the sensor.
// The stamp's intensity centroid equals the electron-weighted mean of the
// blob centres up to the pixel-sampling bias, which is periodic in the
// subpixel phase with amplitude ~ exp(-2 pi^2 sigma^2) / pi px
// (2e-5 px at sigma = 0.7 px, 2e-3 px at 0.5 px).
#pragma once

#include <opencv2/core.hpp>
#include <vector>

namespace irtrack::render {

struct Blob {
  double u_px = 0.0;       // [px] centre, column
  double v_px = 0.0;       // [px] centre, row
  double sigma_px = 0.0;   // [px] circular Gaussian standard deviation (> 0)
  double electrons = 0.0;  // [e-] total
};

// Expected target electrons in a window of the sensor; empty when the window
// misses the sensor.
struct TargetStamp {
  int x0 = 0;  // column of electrons(0, 0) on the sensor
  int y0 = 0;  // row of electrons(0, 0)
  cv::Mat1f electrons;
  bool empty() const { return electrons.empty(); }
  double Sum() const;
  double Max() const;
};

// Fraction of a 1-D Gaussian that falls on the pixel centred at pixel_px.
double PixelFraction1D(double pixel_px, double center_px, double sigma_px);

// Draws `blobs` into the window that covers every centre +- (window_sigmas *
// largest sigma + 1) px, clipped to the width x height sensor.
TargetStamp RenderBlobs(const std::vector<Blob>& blobs, int width_px, int height_px,
                        double window_sigmas);

}  // namespace irtrack::render
