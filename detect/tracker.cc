// SPDX-License-Identifier: MIT
#include "detect/tracker.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <tuple>

#include "core/config_reader.h"
#include "core/error.h"

namespace irtrack::detect {

namespace {

void CheckRange(const char* name, double value, double min, double max) {
  if (!(std::isfinite(value) && value >= min && value <= max)) {
    throw ConfigError(std::string("tracker options: ") + name + " = " + FormatNumber(value) +
                      " is outside [" + FormatNumber(min) + ", " + FormatNumber(max) + "]");
  }
}

}  // namespace

void TrackerOptions::Validate() const {
  CheckRange("gate_chi2", gate_chi2, 1.0, 1e6);
  CheckRange("accel_noise_px2_s3", accel_noise_px2_s3, 0.0, 1e6);
  CheckRange("initial_speed_sigma_px_s", initial_speed_sigma_px_s, 1e-3, 1e6);
  CheckRange("measurement_floor_px", measurement_floor_px, 0.0, 100.0);
  CheckRange("confirm_hits", confirm_hits, 2, 1000);
  CheckRange("confirm_window_frames", confirm_window_frames, confirm_hits, 10000);
  CheckRange("min_speed_px_s", min_speed_px_s, 0.0, 1e6);
  CheckRange("min_displacement_px", min_displacement_px, 0.0, 1e6);
  CheckRange("motion_chi2", motion_chi2, 0.0, 1e6);
  CheckRange("max_coast_s", max_coast_s, 0.0, 1e6);
  CheckRange("max_coast_frames", max_coast_frames, 0, 10000);
  CheckRange("stationary_min_duration_s", stationary_min_duration_s, 0.0, 1e9);
}

Tracker::Tracker(std::string camera_id, const TrackerOptions& options)
    : camera_id_(std::move(camera_id)), options_(options) {
  options_.Validate();
}

void Tracker::Predict(State* track, double t_s) const {
  const double dt = t_s - track->t_s;
  if (dt == 0.0) return;
  Eigen::Matrix4d f = Eigen::Matrix4d::Identity();
  f(0, 2) = dt;
  f(1, 3) = dt;
  // Discrete process noise of continuous white acceleration, per axis:
  // q [dt^3/3, dt^2/2; dt^2/2, dt].
  const double q = options_.accel_noise_px2_s3;
  const double adt = std::fabs(dt);
  Eigen::Matrix4d qm = Eigen::Matrix4d::Zero();
  for (int axis = 0; axis < 2; ++axis) {
    qm(axis, axis) = q * adt * adt * adt / 3.0;
    qm(axis, axis + 2) = qm(axis + 2, axis) = q * dt * dt / 2.0 * (dt > 0 ? 1.0 : -1.0);
    qm(axis + 2, axis + 2) = q * adt;
  }
  track->x = f * track->x;
  track->p = f * track->p * f.transpose() + qm;
  track->t_s = t_s;
}

Eigen::Matrix2d Tracker::MeasurementCovariance(const Detection& d) const {
  Eigen::Matrix2d r = d.pixel_covariance;
  const double floor2 = options_.measurement_floor_px * options_.measurement_floor_px;
  r(0, 0) += floor2;
  r(1, 1) += floor2;
  return r;
}

void Tracker::AddFrame(long long frame_index, double t_s, const std::vector<Detection>& detections) {
  IRTRACK_CHECK(frame_index > last_frame_)
      << "frames must come in increasing order: " << frame_index << " after " << last_frame_;
  last_frame_ = frame_index;
  // The sequence's own frame count and interval (frame indices may skip).
  if (frames_added_ > 0 && t_s > last_t_s_) {
    frame_step_s_ = frame_step_s_ > 0.0 ? std::min(frame_step_s_, t_s - last_t_s_) : t_s - last_t_s_;
  }
  last_t_s_ = t_s;
  const long long ordinal = frames_added_++;
  const double max_coast_s = std::max(options_.max_coast_s, options_.max_coast_frames * frame_step_s_);

  // End tracks that can no longer be continued.
  for (State& track : tracks_) {
    if (!track.alive) continue;
    const long long since = ordinal - track.hit_frames.back();
    const double since_s = t_s - track.detections.back().t_s;
    if (track.confirmed ? since_s > max_coast_s
                        : since > options_.confirm_window_frames - options_.confirm_hits + 1) {
      track.alive = false;
    }
  }

  // Gated candidate pairs.
  struct Pair {
    bool tentative;
    double chi2;
    size_t track;
    size_t detection;
  };
  std::vector<Pair> pairs;
  const Eigen::Matrix<double, 2, 4> h = Eigen::Matrix<double, 2, 4>::Identity();
  for (size_t i = 0; i < tracks_.size(); ++i) {
    State& track = tracks_[i];
    if (!track.alive) continue;
    Predict(&track, t_s);
    for (size_t j = 0; j < detections.size(); ++j) {
      const Eigen::Vector2d y = detections[j].pixel - track.x.head<2>();
      const Eigen::Matrix2d s = track.p.topLeftCorner<2, 2>() + MeasurementCovariance(detections[j]);
      const double chi2 = y.dot(s.ldlt().solve(y));
      if (chi2 <= options_.gate_chi2) pairs.push_back({!track.confirmed, chi2, i, j});
    }
  }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) {
    return std::tie(a.tentative, a.chi2, a.track, a.detection) <
           std::tie(b.tentative, b.chi2, b.track, b.detection);
  });
  std::vector<char> track_used(tracks_.size(), 0), detection_used(detections.size(), 0);
  for (const Pair& pair : pairs) {
    if (track_used[pair.track] || detection_used[pair.detection]) continue;
    track_used[pair.track] = detection_used[pair.detection] = 1;
    State& track = tracks_[pair.track];
    const Detection& d = detections[pair.detection];
    const Eigen::Matrix2d s = track.p.topLeftCorner<2, 2>() + MeasurementCovariance(d);
    const Eigen::Matrix<double, 4, 2> k = track.p * h.transpose() * s.inverse();
    track.x += k * (d.pixel - track.x.head<2>());
    // Joseph form keeps P symmetric and positive.
    const Eigen::Matrix4d ikh = Eigen::Matrix4d::Identity() - k * h;
    track.p = ikh * track.p * ikh.transpose() + k * MeasurementCovariance(d) * k.transpose();
    track.detections.push_back(d);
    track.hit_frames.push_back(ordinal);
  }

  // Confirmation: M of N and motion.
  for (State& track : tracks_) {
    if (!track.alive || track.confirmed) continue;
    const long long window_start = ordinal - options_.confirm_window_frames + 1;
    const long long hits = std::count_if(track.hit_frames.begin(), track.hit_frames.end(),
                                         [&](long long f) { return f >= window_start; });
    if (hits < options_.confirm_hits) continue;
    const Eigen::Vector2d v = track.x.tail<2>();
    const double motion = v.dot(track.p.bottomRightCorner<2, 2>().ldlt().solve(v));
    const double displacement = (track.x.head<2>() - track.detections.front().pixel).norm();
    if (displacement >= options_.min_displacement_px && v.norm() >= options_.min_speed_px_s &&
        motion >= options_.motion_chi2) {
      track.confirmed = true;
    }
  }

  // New tentative tracks.
  for (size_t j = 0; j < detections.size(); ++j) {
    if (detection_used[j]) continue;
    State track;
    track.x << detections[j].pixel, 0.0, 0.0;
    track.p.topLeftCorner<2, 2>() = MeasurementCovariance(detections[j]);
    const double sv2 = options_.initial_speed_sigma_px_s * options_.initial_speed_sigma_px_s;
    track.p(2, 2) = track.p(3, 3) = sv2;
    track.t_s = t_s;
    track.detections.push_back(detections[j]);
    track.hit_frames.push_back(ordinal);
    track.serial = next_serial_++;
    tracks_.push_back(std::move(track));
  }
  // Drop dead tentative tracks so a long run does not accumulate them.
  tracks_.erase(std::remove_if(tracks_.begin(), tracks_.end(),
                               [](const State& s) { return !s.alive && !s.confirmed; }),
                tracks_.end());
}

std::vector<Track> Tracker::Tracks() const {
  std::vector<const State*> confirmed;
  for (const State& s : tracks_) {
    if (!s.confirmed) continue;
    const Detection& first = s.detections.front();
    const Detection& last = s.detections.back();
    const double duration_s = last.t_s - first.t_s;
    if (options_.stationary_min_duration_s > 0.0 && duration_s >= options_.stationary_min_duration_s &&
        (last.pixel - first.pixel).norm() < options_.min_speed_px_s * duration_s) {
      continue;  // goes nowhere: a fixed structure, not a target
    }
    confirmed.push_back(&s);
  }
  std::sort(confirmed.begin(), confirmed.end(), [](const State* a, const State* b) {
    const Detection& da = a->detections.front();
    const Detection& db = b->detections.front();
    return std::tie(da.frame_index, a->serial) < std::tie(db.frame_index, b->serial);
  });
  std::vector<Track> out;
  for (size_t i = 0; i < confirmed.size(); ++i) {
    Track t;
    t.track_id = static_cast<int>(i) + 1;
    t.camera_id = camera_id_;
    t.detections = confirmed[i]->detections;
    out.push_back(std::move(t));
  }
  return out;
}

std::vector<Track> AssociateTracks(const std::string& camera_id,
                                   const std::vector<FrameDetections>& frames,
                                   const TrackerOptions& options) {
  Tracker tracker(camera_id, options);
  for (const FrameDetections& f : frames) tracker.AddFrame(f.frame_index, f.t_s, f.detections);
  return tracker.Tracks();
}

}  // namespace irtrack::detect
