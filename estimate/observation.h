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
  // [rad] direction of the target's image motion in whitened units
  // (AssignMotionAxes; 0: the u axis): ResidualWhitening turns the whitened
  // residual so its first component is along the motion, the second across.
  double motion_angle_rad = 0.0;
  double flux_e = 0.0;  // [e-] the detection's flux (0: unknown)
  // [px] the plume model's image of one e-folding length, body to tail
  // (Detection::plume_axis_px; zero: none).
  Eigen::Vector2d plume_axis_px = Eigen::Vector2d::Zero();
};

// Lower-triangular W = L^-1 (covariance = L L^T): W^T W = covariance^-1.
Eigen::Matrix2d SqrtInformation(const Eigen::Matrix2d& covariance);

// R W: the whitened residual (unit covariance, as with W alone) in the
// axes along and across the target's image motion, the axes of the
// centroid error model (estimate/error_model.h). Along the motion the
// fixed pattern the target crosses moves the centroid by the pattern's
// derivative along the path, which sums to almost nothing over a few
// pixels crossed; across it, it does not, and the two axes have different
// time correlations.
Eigen::Matrix2d ResidualWhitening(const Observation& observation);

// 1 + the largest camera_index (0 for none).
int CameraCount(const std::vector<Observation>& observations);

// Indices of each camera's observations (cameras 0 .. num_cameras - 1), in
// time order, stable for equal times.
std::vector<std::vector<size_t>> SequencesByCamera(const std::vector<Observation>& observations,
                                                   int num_cameras);

// Sets motion_angle_rad of every observation from its camera's own
// observations about one second before and after (the measured pixels:
// nothing but the data), the direction of W (pixel(t + 1 s) - pixel(t - 1 s)).
// A camera with a single observation keeps the angle it has.
void AssignMotionAxes(std::vector<Observation>* observations);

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
// [t_begin, t_end], in time order, with their motion axes
// (AssignMotionAxes). The target track is the one with the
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
