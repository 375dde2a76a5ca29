// SPDX-License-Identifier: MIT
#include "estimate/observation.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <charconv>
#include <cmath>

#include "core/config_reader.h"
#include "core/error.h"

namespace irtrack::estimate {

namespace {

bool ParseDouble(const std::string& s, double* out) {
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), *out);
  return ec == std::errc() && end == s.data() + s.size() && std::isfinite(*out);
}

// [s] half-span of the pixels the motion direction is taken from.
constexpr double kMotionHalfSpanS = 1.0;

}  // namespace

Eigen::Matrix2d SqrtInformation(const Eigen::Matrix2d& covariance) {
  // covariance = L L^T  =>  covariance^-1 = L^-T L^-1, W = L^-1.
  const Eigen::LLT<Eigen::Matrix2d> llt(covariance);
  IRTRACK_CHECK(llt.info() == Eigen::Success) << "pixel covariance is not positive definite";
  const Eigen::Matrix2d l = llt.matrixL();
  return l.inverse();
}

Eigen::Matrix2d ResidualWhitening(const Observation& observation) {
  const double c = std::cos(observation.motion_angle_rad), s = std::sin(observation.motion_angle_rad);
  Eigen::Matrix2d rotation;
  rotation << c, s, -s, c;  // takes the direction (c, s) to (1, 0)
  return rotation * SqrtInformation(observation.covariance);
}

int CameraCount(const std::vector<Observation>& observations) {
  int n = 0;
  for (const Observation& o : observations) n = std::max(n, o.camera_index + 1);
  return n;
}

std::vector<std::vector<size_t>> SequencesByCamera(const std::vector<Observation>& observations,
                                                   int num_cameras) {
  std::vector<std::vector<size_t>> sequences(static_cast<size_t>(std::max(num_cameras, 0)));
  for (size_t i = 0; i < observations.size(); ++i) {
    const int c = observations[i].camera_index;
    IRTRACK_CHECK(c >= 0 && c < num_cameras) << "camera index " << c;
    sequences[static_cast<size_t>(c)].push_back(i);
  }
  for (std::vector<size_t>& s : sequences) {
    std::stable_sort(s.begin(), s.end(),
                     [&](size_t a, size_t b) { return observations[a].t_s < observations[b].t_s; });
  }
  return sequences;
}

void AssignMotionAxes(std::vector<Observation>* observations) {
  std::vector<Observation>& obs = *observations;
  for (const std::vector<size_t>& sequence : SequencesByCamera(obs, CameraCount(obs))) {
    if (sequence.size() < 2) continue;
    size_t lo = 0, hi = 0;  // the sequence's first and last within the half-span
    for (size_t k = 0; k < sequence.size(); ++k) {
      const double t = obs[sequence[k]].t_s;
      while (obs[sequence[lo]].t_s < t - kMotionHalfSpanS) ++lo;
      while (hi + 1 < sequence.size() && obs[sequence[hi + 1]].t_s <= t + kMotionHalfSpanS) ++hi;
      // At least one neighbour: a sparse track still gives a direction.
      size_t a = lo, b = hi;
      if (a == b) {
        if (k > 0) a = k - 1;
        if (k + 1 < sequence.size()) b = k + 1;
      }
      Observation& o = obs[sequence[k]];
      const Eigen::Vector2d d =
          SqrtInformation(o.covariance) * (obs[sequence[b]].pixel - obs[sequence[a]].pixel);
      o.motion_angle_rad = d.squaredNorm() > 0.0 ? std::atan2(d.y(), d.x()) : 0.0;
    }
  }
}

WindowOptions WindowOptions::Parse(const std::string& text, const std::string& what) {
  WindowOptions w;
  const std::string expected =
      ": expected 'ballistic', 'all', 'first:SECONDS' or 'START:END' (seconds after burn-out), got '" +
      text + "'";
  if (text == "ballistic") return w;
  if (text == "all") {
    w.kind = Kind::kAll;
    return w;
  }
  const size_t colon = text.find(':');
  if (colon == std::string::npos) throw ConfigError(what + expected);
  const std::string a = text.substr(0, colon), b = text.substr(colon + 1);
  double x = 0.0, y = 0.0;
  if (a == "first") {
    if (!ParseDouble(b, &y) || !(y > 0.0)) throw ConfigError(what + expected);
    w.kind = Kind::kFirst;
    w.end_after_burnout_s = y;
    return w;
  }
  if (!ParseDouble(a, &x) || !ParseDouble(b, &y) || !(y > x) || x < 0.0) {
    throw ConfigError(what + expected);
  }
  w.kind = Kind::kRange;
  w.start_after_burnout_s = x;
  w.end_after_burnout_s = y;
  return w;
}

std::string WindowOptions::ToString() const {
  switch (kind) {
    case Kind::kBallistic: return "ballistic";
    case Kind::kAll: return "all";
    case Kind::kFirst: return "first:" + FormatNumber(end_after_burnout_s);
    case Kind::kRange: return FormatNumber(start_after_burnout_s) + ":" + FormatNumber(end_after_burnout_s);
  }
  return "?";
}

std::vector<Observation> SelectObservations(const std::vector<Track>& tracks,
                                            const std::vector<sim::SatelliteCamera>& cameras,
                                            double t_begin_s, double t_end_s) {
  std::vector<Observation> out;
  for (size_t c = 0; c < cameras.size(); ++c) {
    const Track* best = nullptr;
    int best_count = 0;
    for (const Track& track : tracks) {
      if (track.camera_id != cameras[c].id) continue;
      const int count = TrackSmoothCount(track, t_begin_s, t_end_s);
      if (count > best_count) {
        best = &track;
        best_count = count;
      }
    }
    if (best == nullptr) continue;
    for (const Detection& d : best->detections) {
      if (d.t_s < t_begin_s || d.t_s > t_end_s) continue;
      Observation o;
      o.camera_index = static_cast<int>(c);
      o.t_s = d.t_s;
      o.pixel = d.pixel;
      o.covariance = d.pixel_covariance;
      o.flux_e = d.flux_e;
      o.plume_axis_px = d.plume_axis_px;
      out.push_back(o);
    }
  }
  for (const Track& track : tracks) {
    const bool known = std::any_of(cameras.begin(), cameras.end(),
                                   [&](const sim::SatelliteCamera& cam) { return cam.id == track.camera_id; });
    if (!known) throw InputError("track of unknown camera '" + track.camera_id + "'");
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const Observation& a, const Observation& b) { return a.t_s < b.t_s; });
  AssignMotionAxes(&out);
  return out;
}

int TrackSmoothCount(const Track& track, double t_begin_s, double t_end_s) {
  const std::vector<Detection>& d = track.detections;
  int count = 0;
  for (size_t i = 1; i + 1 < d.size(); ++i) {
    if (d[i].t_s < t_begin_s || d[i].t_s > t_end_s) continue;
    const double h0 = d[i].t_s - d[i - 1].t_s, h1 = d[i + 1].t_s - d[i].t_s;
    if (!(h0 > 0.0 && h1 > 0.0)) continue;
    // Divided second difference scaled to a unit step: for equal steps it
    // is p[i+1] - 2 p[i] + p[i-1], with variance 6 sigma^2.
    const Eigen::Vector2d second =
        (2.0 * h0 * h1 / (h0 + h1)) * ((d[i + 1].pixel - d[i].pixel) / h1 - (d[i].pixel - d[i - 1].pixel) / h0);
    const double variance = std::max(
        {d[i - 1].pixel_covariance.trace(), d[i].pixel_covariance.trace(), d[i + 1].pixel_covariance.trace()});
    if (second.squaredNorm() <= 25.0 * 3.0 * variance) ++count;
  }
  return count;
}

std::vector<int> CountPerCamera(const std::vector<Observation>& observations, size_t num_cameras) {
  std::vector<int> counts(num_cameras, 0);
  for (const Observation& o : observations) ++counts[static_cast<size_t>(o.camera_index)];
  return counts;
}

}  // namespace irtrack::estimate
