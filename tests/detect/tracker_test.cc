// SPDX-License-Identifier: MIT
#include "detect/tracker.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/error.h"

namespace irtrack::detect {
namespace {

constexpr double kFrameRateHz = 10.0;

Detection At(long long frame, double u, double v, double sigma_px = 0.05, double flux = 1e4) {
  Detection d;
  d.camera_id = "cam";
  d.frame_index = frame;
  d.t_s = frame / kFrameRateHz;
  d.pixel = Eigen::Vector2d(u, v);
  d.pixel_covariance = sigma_px * sigma_px * Eigen::Matrix2d::Identity();
  d.flux_e = flux;
  d.snr = 50.0;
  return d;
}

// A target moving at 2 px/s, a hot pixel in every frame, a noise spike in
// one frame and a fixed clutter blob that comes and goes.
std::vector<FrameDetections> Scene(int frames, std::mt19937_64& rng) {
  std::normal_distribution<double> noise(0.0, 0.05);
  std::vector<FrameDetections> out;
  for (int f = 0; f < frames; ++f) {
    FrameDetections fd;
    fd.frame_index = f;
    fd.t_s = f / kFrameRateHz;
    const double t = fd.t_s;
    fd.detections.push_back(At(f, 100.0 + 1.6 * t + noise(rng), 200.0 + 1.2 * t + noise(rng)));
    fd.detections.push_back(At(f, 50.0 + noise(rng) * 0.2, 60.0 + noise(rng) * 0.2));  // hot pixel
    if (f == 17) fd.detections.push_back(At(f, 300.0, 20.0));                        // spike
    if (f % 3 != 0) fd.detections.push_back(At(f, 400.0 + noise(rng), 400.0 + noise(rng), 0.3));
    out.push_back(fd);
  }
  return out;
}

TEST(Tracker, HotPixelAndNoiseSpikeNeverBecomeTracks) {
  std::mt19937_64 rng(4);
  const auto tracks = AssociateTracks("cam", Scene(600, rng), TrackerOptions{});
  ASSERT_EQ(tracks.size(), 1u);
  for (const Detection& d : tracks[0].detections) {
    EXPECT_GT((d.pixel - Eigen::Vector2d(50, 60)).norm(), 5.0) << "hot pixel in the track";
    EXPECT_GT((d.pixel - Eigen::Vector2d(400, 400)).norm(), 5.0) << "clutter in the track";
  }
}

TEST(Tracker, MovingTargetKeepsOneTrackId) {
  std::mt19937_64 rng(5);
  const auto frames = Scene(300, rng);
  const auto tracks = AssociateTracks("cam", frames, TrackerOptions{});
  ASSERT_EQ(tracks.size(), 1u);
  EXPECT_EQ(tracks[0].track_id, 1);
  EXPECT_EQ(tracks[0].camera_id, "cam");
  // Every frame's target detection is in the one track, in order.
  ASSERT_EQ(tracks[0].detections.size(), frames.size());
  for (size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(tracks[0].detections[i].frame_index, frames[i].frame_index);
  }
}

// Two frames of a moving target after confirmation: the same id, and the
// track grows by exactly those two detections.
TEST(Tracker, TwoMoreFramesKeepTheTrackId) {
  Tracker tracker("cam", TrackerOptions{});
  std::mt19937_64 rng(6);
  std::normal_distribution<double> noise(0.0, 0.05);
  for (int f = 0; f < 40; ++f) {
    tracker.AddFrame(f, f / kFrameRateHz, {At(f, 10 + 0.25 * f + noise(rng), 20 + noise(rng))});
  }
  const auto before = tracker.Tracks();
  ASSERT_EQ(before.size(), 1u);
  for (int f = 40; f < 42; ++f) {
    tracker.AddFrame(f, f / kFrameRateHz, {At(f, 10 + 0.25 * f, 20)});
  }
  const auto after = tracker.Tracks();
  ASSERT_EQ(after.size(), 1u);
  EXPECT_EQ(after[0].track_id, before[0].track_id);
  EXPECT_EQ(after[0].detections.size(), before[0].detections.size() + 2);
}

TEST(Tracker, CoastsThroughMissingFrames) {
  std::mt19937_64 rng(7);
  auto frames = Scene(200, rng);
  // Frames 80..89 missing (no AddFrame at all) and 120..124 empty.
  frames.erase(frames.begin() + 80, frames.begin() + 90);
  for (auto& f : frames) {
    if (f.frame_index >= 120 && f.frame_index < 125) f.detections.clear();
  }
  const auto tracks = AssociateTracks("cam", frames, TrackerOptions{});
  ASSERT_EQ(tracks.size(), 1u);
  EXPECT_EQ(tracks[0].detections.size(), 200u - 10u - 5u);
}

// A dataset written with --every 4 (frame indices 0, 4, 8, ...): confirmed
// in 5 of 8 of its own frames; and a sequence 2 s apart with two empty
// frames (a 6 s gap, 3 intervals) coasts on max_coast_frames where the
// 2 s max_coast_s alone would end the track and start another.
TEST(Tracker, SparseSequencesConfirmAndCoastInTheirOwnFrames) {
  Tracker every4("cam", TrackerOptions{});
  for (long long f = 0; f < 200; f += 4) every4.AddFrame(f, f / kFrameRateHz, {At(f, 10 + 0.25 * f, 20)});
  ASSERT_EQ(every4.Tracks().size(), 1u);
  EXPECT_EQ(every4.Tracks()[0].detections.size(), 50u);

  const auto slow_sequence = [](Tracker* tracker) {
    for (long long f = 0; f < 40; ++f) {
      const bool empty = f == 20 || f == 21;
      Detection d = At(f, 10 + 20.0 * f, 20);
      d.t_s = 2.0 * f;
      tracker->AddFrame(f, d.t_s, empty ? std::vector<Detection>{} : std::vector<Detection>{d});
    }
  };
  Tracker slow("cam", TrackerOptions{});
  slow_sequence(&slow);
  ASSERT_EQ(slow.Tracks().size(), 1u);
  EXPECT_EQ(slow.Tracks()[0].detections.size(), 38u);
  TrackerOptions seconds_only;
  seconds_only.max_coast_frames = 0;
  Tracker strict("cam", seconds_only);
  slow_sequence(&strict);
  EXPECT_EQ(strict.Tracks().size(), 2u);
}

TEST(Tracker, StationaryTargetIsNotConfirmed) {
  Tracker tracker("cam", TrackerOptions{});
  std::mt19937_64 rng(8);
  std::normal_distribution<double> noise(0.0, 0.1);
  for (int f = 0; f < 3000; ++f) {
    tracker.AddFrame(f, f / kFrameRateHz, {At(f, 10 + noise(rng), 20 + noise(rng), 0.1)});
  }
  EXPECT_TRUE(tracker.Tracks().empty());
}

// A fragment of the Earth's limb: a blob that wanders 6 px back and forth
// (fast enough to confirm) for two minutes, but goes nowhere. It must not
// become a track; the target beside it must.
TEST(Tracker, WanderingFixedStructureIsNotATrack) {
  std::mt19937_64 rng(9);
  std::normal_distribution<double> noise(0.0, 0.05);
  std::vector<FrameDetections> frames;
  for (int f = 0; f < 1200; ++f) {
    FrameDetections fd;
    fd.frame_index = f;
    fd.t_s = f / kFrameRateHz;
    const double t = fd.t_s;
    fd.detections.push_back(At(f, 100.0 + 1.6 * t + noise(rng), 200.0 + 1.2 * t + noise(rng)));
    fd.detections.push_back(At(f, 500.0 + 6.0 * std::sin(2 * M_PI * t / 20.0) + noise(rng),
                               610.0 + 3.0 * std::sin(2 * M_PI * t / 13.0) + noise(rng), 0.3));
    frames.push_back(fd);
  }
  const auto tracks = AssociateTracks("cam", frames, TrackerOptions{});
  ASSERT_EQ(tracks.size(), 1u);
  EXPECT_LT(tracks[0].detections.front().pixel.x(), 110.0);
  // Without the check the wanderer is confirmed: the test sees it.
  TrackerOptions off;
  off.stationary_min_duration_s = 0.0;
  EXPECT_EQ(AssociateTracks("cam", frames, off).size(), 2u);
}

TEST(Tracker, DeterministicAndRejectsOutOfOrderFrames) {
  std::mt19937_64 a(9), b(9);
  const auto t1 = AssociateTracks("cam", Scene(150, a), TrackerOptions{});
  const auto t2 = AssociateTracks("cam", Scene(150, b), TrackerOptions{});
  ASSERT_EQ(t1.size(), t2.size());
  for (size_t i = 0; i < t1.size(); ++i) {
    ASSERT_EQ(t1[i].detections.size(), t2[i].detections.size());
  }
  Tracker tracker("cam", TrackerOptions{});
  tracker.AddFrame(5, 0.5, {});
  EXPECT_THROW(tracker.AddFrame(5, 0.5, {}), std::logic_error);
  TrackerOptions bad;
  bad.confirm_window_frames = 2;  // fewer than confirm_hits
  EXPECT_THROW(Tracker("cam", bad), ConfigError);
}

}  // namespace
}  // namespace irtrack::detect
