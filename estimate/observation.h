// SPDX-License-Identifier: MIT
// Observations: the detections the estimator fits, each with its camera,
// time and 2x2 pixel covariance, and the choice of which detections to use
// (the ballistic window).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/detection.h"
#include "sim/satellite_camera.h"

namespace irtrack::estimate {

struct Observation {
  int camera_index = 0;                                      // into the cameras vector
  double t_s = 0.0;                                          // [s] reception time (mid-exposure)
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();           // measured (u, v) [px]
  Eigen::Matrix2d covariance = Eigen::Matrix2d::Identity();  // [px^2]
};

// Which part of the flight after burn-out to fit.
struct WindowOptions {
  enum class Kind { kBallistic, kFirst, kRange, kAll };
  Kind kind = Kind::kBallistic;
  double start_after_burnout_s = 0.0;  // kRange
  double end_after_burnout_s = 0.0;    // kFirst (end) and kRange
  // Parses "ballistic" (epoch to the start of the terminal phase), "all"
  // (epoch to the last detection), "first:N" (epoch to N seconds after
  // burn-out) or "A:B" (A to B seconds after burn-out). Throws ConfigError
  // naming `what` on anything else.
  static WindowOptions Parse(const std::string& text, const std::string& what);
  std::string ToString() const;
};

// The detections of the longest track of each camera with
// t_s in [t_begin, t_end], in time order. Tracks of cameras not in
// `cameras` are an InputError.
std::vector<Observation> SelectObservations(const std::vector<Track>& tracks,
                                            const std::vector<sim::SatelliteCamera>& cameras,
                                            double t_begin_s, double t_end_s);

// Number of observations of each camera.
std::vector<int> CountPerCamera(const std::vector<Observation>& observations, size_t num_cameras);

}  // namespace irtrack::estimate
