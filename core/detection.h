// SPDX-License-Identifier: MIT
// Detections and tracks: the value types that pass from detect/ to
// estimate/. A Detection carries its own time, camera and uncertainty (as
// Stone Soup's Detection carries its measurement model), so no later stage
// looks them up in a side table.
//
// Pixel convention (the one of docs/design.md and OpenCV): u = column, v = row,
// the centre of pixel (0,0) is at (0,0).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace irtrack {

// Bits of Detection::flags, as written in detections.csv.
enum DetectionFlag : std::uint32_t {
  kFlagSaturated = 1u << 0,  // a pixel of the blob reached the ADC/full-well limit
  kFlagNearEdge = 1u << 1,   // the fit window was clipped by the image border
  kFlagBlended = 1u << 2,    // another source shares the window
  kFlagFitFailed = 1u << 3,  // the PSF fit did not converge; windowed centroid used
};

struct Detection {
  std::string camera_id;
  long long frame_index = 0;
  double t_s = 0.0;                                         // [s] mid-exposure, since epoch
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();          // (u, v) [px]
  Eigen::Matrix2d pixel_covariance = Eigen::Matrix2d::Identity();  // [px^2]
  double flux_e = 0.0;                                      // [e-] background-subtracted
  double snr = 0.0;                                         // flux / its noise
  std::uint32_t flags = 0;                                  // DetectionFlag bits
  // [px] a plume model fit's image of one e-folding length of the plume,
  // from the body towards the tail (detect/plume_fit.h; zero: none).
  Eigen::Vector2d plume_axis_px = Eigen::Vector2d::Zero();
};

// One target's detections in one camera, ordered by time.
struct Track {
  int track_id = 0;
  std::string camera_id;
  std::vector<Detection> detections;
};

}  // namespace irtrack
