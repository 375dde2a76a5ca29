// SPDX-License-Identifier: MIT
// Linking one camera's detections over frames into tracks.
//
// Motion model: a constant-velocity point in the image, state
// (u, v, du/dt, dv/dt) [px, px/s], with white-noise acceleration of spectral
// density accel_noise_px2_s3 [px^2/s^3] per axis (the discrete process noise
// of the continuous model, exact for any time step, so missing frames are
// just longer steps). Measurements: a detection's (u, v) with its own
// covariance plus measurement_floor_px^2 on the diagonal. One Kalman filter
// per track.
//
// Each frame: every live track is predicted to the frame time, gated by the
// chi-square of its innovation (gate_chi2, 2 dof), and detections are
// assigned greedily by increasing chi-square (confirmed tracks first, ties by
// track and detection order, so the result is deterministic). A detection
// left over starts a tentative track with zero velocity and a velocity prior
// of initial_speed_sigma_px_s. A tentative track is confirmed when it has
// confirm_hits detections within its last confirm_window_frames frames AND
// it moves: it is at least min_displacement_px from its first detection,
// its speed is at least min_speed_px_s and its velocity differs from zero
// with chi-square above motion_chi2 (2 dof). Hot pixels, noise spikes and
// fixed clutter never move (a velocity test alone is passed sooner or later
// by a long-lived stationary track's noise; a displacement of many centroid
// sigmas is not), so they never confirm. A target at 1 px/s confirms after
// 1.5 s, and all its detections are kept. A track whose
// last detection is older than max_coast_s (confirmed) or
// confirm_window_frames frames (tentative, and it cannot confirm any more)
// is ended. Only confirmed tracks are returned, with all their detections
// (those before confirmation included), ids 1, 2, ... by first detection.
//
// "Frames" are the frames of the sequence as added (AddFrame calls), not
// frame indices: a dataset rendered with --every 4 confirms in 5 of 8 of
// its own frames, not 5 of the 2 frames that 8 indices span. The coast is
// at least max_coast_frames of the sequence's frame interval (its smallest
// time step so far), so a sparse sequence does not end every track
// between two frames.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/detection.h"

namespace irtrack::detect {

struct TrackerOptions {
  double gate_chi2 = 13.8;                // 2-dof chi-square gate (99.9 %)
  double accel_noise_px2_s3 = 0.5;        // [px^2/s^3] white-noise acceleration density
  double initial_speed_sigma_px_s = 10.0; // [px/s] velocity prior of a new track
  double measurement_floor_px = 0.02;     // [px] added in quadrature to each detection
  int confirm_hits = 5;                   // M of M-of-N
  int confirm_window_frames = 8;          // N of M-of-N [frames]
  double min_speed_px_s = 0.3;            // [px/s] slower tracks are stationary blips
  double min_displacement_px = 1.5;       // [px] from the first detection, to confirm
  double motion_chi2 = 13.8;              // velocity significance (2 dof)
  double max_coast_s = 2.0;               // [s] a confirmed track ends after this gap,
  int max_coast_frames = 3;               // or after this many frame intervals when longer
  // A confirmed track that lasts at least this long but whose net speed
  // (first to last detection) is below min_speed_px_s is not returned: a
  // fragment of the Earth's limb or of a cloud edge wanders a few px back
  // and forth, enough to confirm, but goes nowhere (0: no such check).
  double stationary_min_duration_s = 10.0;

  // Throws ConfigError naming the field when a value is out of range.
  void Validate() const;
};

class Tracker {
 public:
  Tracker(std::string camera_id, const TrackerOptions& options);

  // Frames must come in increasing frame index (gaps allowed: missing frames).
  void AddFrame(long long frame_index, double t_s, const std::vector<Detection>& detections);
  // The confirmed tracks so far (live and ended) that are not stationary
  // (stationary_min_duration_s), ids by first detection.
  std::vector<Track> Tracks() const;

 private:
  struct State {
    Eigen::Vector4d x = Eigen::Vector4d::Zero();
    Eigen::Matrix4d p = Eigen::Matrix4d::Zero();
    double t_s = 0.0;
    std::vector<Detection> detections;
    std::vector<long long> hit_frames;
    bool confirmed = false;
    bool alive = true;
    long long serial = 0;  // creation order
  };
  void Predict(State* track, double t_s) const;
  Eigen::Matrix2d MeasurementCovariance(const Detection& d) const;

  std::string camera_id_;
  TrackerOptions options_;
  std::vector<State> tracks_;
  long long last_frame_ = -1;
  long long frames_added_ = 0;  // ordinal of the current frame in the sequence
  double last_t_s_ = 0.0;
  double frame_step_s_ = 0.0;   // smallest time step between added frames (0: one frame so far)
  long long next_serial_ = 0;
};

// Convenience: runs a Tracker over frames given as (frame index, time,
// detections), in increasing frame order.
struct FrameDetections {
  long long frame_index = 0;
  double t_s = 0.0;
  std::vector<Detection> detections;
};
std::vector<Track> AssociateTracks(const std::string& camera_id,
                                   const std::vector<FrameDetections>& frames,
                                   const TrackerOptions& options);

}  // namespace irtrack::detect
