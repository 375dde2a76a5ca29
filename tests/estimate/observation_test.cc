// SPDX-License-Identifier: MIT
#include "estimate/observation.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

#include "core/error.h"

namespace irtrack::estimate {
namespace {

TEST(WindowOptions, ParsesEveryForm) {
  EXPECT_EQ(WindowOptions::Parse("ballistic", "w").kind, WindowOptions::Kind::kBallistic);
  EXPECT_EQ(WindowOptions::Parse("all", "w").kind, WindowOptions::Kind::kAll);
  const WindowOptions first = WindowOptions::Parse("first:60", "w");
  EXPECT_EQ(first.kind, WindowOptions::Kind::kFirst);
  EXPECT_EQ(first.end_after_burnout_s, 60.0);
  const WindowOptions range = WindowOptions::Parse("10:250.5", "w");
  EXPECT_EQ(range.kind, WindowOptions::Kind::kRange);
  EXPECT_EQ(range.start_after_burnout_s, 10.0);
  EXPECT_EQ(range.end_after_burnout_s, 250.5);
  EXPECT_EQ(WindowOptions::Parse(range.ToString(), "w").end_after_burnout_s, 250.5);
}

TEST(WindowOptions, RejectsNonsenseNamingTheOption) {
  for (const char* bad : {"", "first", "first:-3", "first:x", "20:10", "a:b", "-5:10", "nan:1"}) {
    try {
      WindowOptions::Parse(bad, "--window");
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("--window"), std::string::npos) << e.what();
    }
  }
}

Track MakeTrack(const std::string& camera, int id, int n, double t0) {
  Track t;
  t.track_id = id;
  t.camera_id = camera;
  for (int k = 0; k < n; ++k) {
    Detection d;
    d.camera_id = camera;
    d.frame_index = k;
    d.t_s = t0 + 0.1 * k;
    t.detections.push_back(d);
  }
  return t;
}

TEST(SelectObservations, LongestTrackPerCameraInsideTheWindow) {
  std::vector<sim::SatelliteCamera> cameras(2);
  cameras[0].id = "a";
  cameras[1].id = "b";
  const std::vector<Track> tracks = {MakeTrack("a", 1, 5, 0.0), MakeTrack("a", 2, 50, 0.0),
                                     MakeTrack("b", 7, 30, 1.0)};
  const std::vector<Observation> obs = SelectObservations(tracks, cameras, 0.5, 3.0);
  const std::vector<int> counts = CountPerCamera(obs, 2);
  EXPECT_EQ(counts[0], 26);  // track 2, t in [0.5, 3.0]
  EXPECT_EQ(counts[1], 21);  // t in [1.0, 3.0]
  for (size_t i = 1; i < obs.size(); ++i) EXPECT_LE(obs[i - 1].t_s, obs[i].t_s);
}

TEST(SelectObservations, UnknownCameraIsAnInputError) {
  std::vector<sim::SatelliteCamera> cameras(1);
  cameras[0].id = "a";
  EXPECT_THROW(SelectObservations({MakeTrack("zz", 1, 3, 0.0)}, cameras, 0.0, 1.0), InputError);
}

// The motion axes: for a target moving along (3, -4) px/s, with a
// covariance that is not isotropic, the whitened motion direction turns
// to the first axis, the second gets none of it, and the turned whitening
// is still a square root of the information.
TEST(MotionAxes, FirstAxisAlongTheImageMotion) {
  std::vector<Observation> obs;
  Eigen::Matrix2d covariance;
  covariance << 4e-4, 1e-4, 1e-4, 9e-4;
  for (int cam = 0; cam < 2; ++cam) {
    for (int k = 0; k < 50; ++k) {
      Observation o;
      o.camera_index = cam;
      o.t_s = 0.1 * k + 0.03 * cam;
      const double sign = cam == 0 ? 1.0 : -1.0;  // camera 1 moves the other way
      o.pixel = Eigen::Vector2d(100.0, 200.0) + sign * o.t_s * Eigen::Vector2d(3.0, -4.0);
      o.covariance = covariance;
      obs.push_back(o);
    }
  }
  AssignMotionAxes(&obs);
  for (const Observation& o : obs) {
    const double sign = o.camera_index == 0 ? 1.0 : -1.0;
    const Eigen::Vector2d along = ResidualWhitening(o) * (sign * Eigen::Vector2d(3.0, -4.0));
    EXPECT_GT(along.x(), 0.0);
    EXPECT_NEAR(along.y(), 0.0, 1e-9 * along.norm());
    const Eigen::Matrix2d w = ResidualWhitening(o);
    EXPECT_LT((w.transpose() * w - covariance.inverse()).norm(), 1e-9 * covariance.inverse().norm());
  }
  // A single observation keeps the plain whitening.
  std::vector<Observation> one(1, obs.front());
  one[0].motion_angle_rad = 0.0;
  AssignMotionAxes(&one);
  EXPECT_EQ(one[0].motion_angle_rad, 0.0);
}

}  // namespace
}  // namespace irtrack::estimate
