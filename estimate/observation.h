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

// The detections of each camera's target track with t_s in
// [t_begin, t_end], in time order. The target track is the one with the
// most smooth detections in the window (TrackSmoothCount): a false track
// that hops between hot pixels and clutter can be long, but not smooth.
// Tracks of cameras not in `cameras` are an InputError.
std::vector<Observation> SelectObservations(const std::vector<Track>& tracks,
                                            const std::vector<sim::SatelliteCamera>& cameras,
                                            double t_begin_s, double t_end_s);

// Detections of a track inside [t_begin, t_end] whose second difference
// with their neighbours (divided by the time steps) is within 5 sigma of
// the measurement noise: a ballistic target's image moves smoothly (its
// acceleration, ~1e-3 px/s^2, is far below the noise over a frame).
int TrackSmoothCount(const Track& track, double t_begin_s, double t_end_s);

// Number of observations of each camera.
std::vector<int> CountPerCamera(const std::vector<Observation>& observations, size_t num_cameras);

}  // namespace irtrack::estimate
