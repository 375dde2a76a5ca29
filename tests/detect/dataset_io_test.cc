// SPDX-License-Identifier: MIT
#include "detect/dataset_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <fstream>

#include "core/csv.h"
#include "core/error.h"
#include "core/output_dir.h"
#include "tests/detect/synthetic_dataset.h"
#include "tests/testutil/testutil.h"

namespace irtrack::detect {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

DetectRunOptions Quiet(int threads) {
  DetectRunOptions o;
  o.quiet = true;
  o.threads = threads;
  return o;
}

std::string FirstLine(const fs::path& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  return line;
}

// A PNG camera with a missing frame and a FITS camera with its own frame
// phase: detections, one track each, burn-out within two frames.
TEST(DetectDataset, WritesDetectionsTracksAndBurnout) {
  testutil::TempDir dir;
  testing::SyntheticDatasetSpec spec;
  testing::SyntheticCamera b;
  b.id = "fitscam";
  b.fits = true;
  b.first_frame_s = 0.037;
  b.u0_px = 100.2;
  b.du_px_s = -1.5;
  spec.cameras.push_back(b);
  spec.skip_frames = {55};
  testing::WriteSyntheticDataset(dir.path(), spec);

  ::testing::internal::CaptureStderr();
  const auto summaries = DetectDataset(dir.path(), Quiet(2));
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_THAT(err, HasSubstr("warning: camera cam: 1 missing frame(s) (55)"));
  ASSERT_EQ(summaries.size(), 2u);
  for (const auto& s : summaries) {
    SCOPED_TRACE(s.camera_id);
    const fs::path cam = dir.path() / s.camera_id;
    // The columns are a contract: added at the end, never renamed.
    EXPECT_EQ(FirstLine(cam / "detections.csv"),
              "frame,t_s,u_px,v_px,sigma_u_px,sigma_v_px,cov_uv_px2,flux_e,snr,flags,plume_axis_u_px,"
              "plume_axis_v_px");
    EXPECT_EQ(FirstLine(cam / "tracks.csv"),
              "track_id,frame,t_s,u_px,v_px,sigma_u_px,sigma_v_px,cov_uv_px2,flux_e,snr,plume_axis_u_px,"
              "plume_axis_v_px");
    EXPECT_EQ(s.tracks, 1);
    const auto tracks = ReadTracksCsv(cam / "tracks.csv", s.camera_id);
    ASSERT_EQ(tracks.size(), 1u);
    // The gap stays a gap: no detection is invented for frame 55.
    for (const Detection& d : tracks[0].detections) EXPECT_NE(d.frame_index, 55);
    const BurnoutEstimate burnout = ReadBurnoutYaml(cam / "burnout.yaml");
    ASSERT_TRUE(burnout.found);
    const double first = s.camera_id == "cam" ? 0.0 : 0.037;
    const double truth = first + spec.burnout_frame / spec.frame_rate_hz;  // first dim frame
    EXPECT_LT(std::fabs(burnout.t_s - truth), 2.0 / spec.frame_rate_hz);
  }
  // The FITS camera's times come from T_S (its own phase).
  const auto fits_tracks = ReadTracksCsv(dir.path() / "fitscam" / "tracks.csv", "fitscam");
  EXPECT_NEAR(fits_tracks[0].detections.front().t_s,
              0.037 + fits_tracks[0].detections.front().frame_index / 10.0, 1e-9);
}

// A corrupt frame in the second camera: an error naming it, and the first
// camera's outputs are not written either (no half-updated dataset).
TEST(DetectDataset, AFailingCameraWritesNothingForAnyCamera) {
  testutil::TempDir dir;
  testing::SyntheticDatasetSpec spec;
  testing::SyntheticCamera b;
  b.id = "fitscam";
  b.fits = true;
  spec.cameras.push_back(b);
  testing::WriteSyntheticDataset(dir.path(), spec);
  fs::path victim;
  for (const auto& entry : fs::directory_iterator(dir.path() / "fitscam" / "frames")) victim = entry.path();
  ASSERT_FALSE(victim.empty());
  std::ofstream(victim, std::ios::trunc) << "not a FITS file";
  try {
    DetectDataset(dir.path(), Quiet(2));
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(victim.filename().string()));
  }
  for (const char* camera : {"cam", "fitscam"}) {
    for (const char* file : {"detections.csv", "tracks.csv", "burnout.yaml"}) {
      EXPECT_FALSE(fs::exists(dir.path() / camera / file)) << camera << "/" << file;
    }
  }
}

TEST(DetectDataset, OutputDoesNotDependOnThreads) {
  testutil::TempDir one, two;
  testing::SyntheticDatasetSpec spec;
  spec.frames = 30;
  testing::WriteSyntheticDataset(one.path(), spec);
  testing::WriteSyntheticDataset(two.path(), spec);
  DetectDataset(one.path(), Quiet(1));
  DetectDataset(two.path(), Quiet(2));
  for (const char* file : {"detections.csv", "tracks.csv", "burnout.yaml"}) {
    EXPECT_EQ(ReadFile(one.path() / "cam" / file), ReadFile(two.path() / "cam" / file)) << file;
  }
}

TEST(DetectDataset, BadDatasetsAreClearErrors) {
  testutil::TempDir dir;
  try {
    DetectDataset(dir.path(), Quiet(1));
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("cameras.yaml"));
  }
  // A corrupt frame: the error names it.
  testing::SyntheticDatasetSpec spec;
  spec.frames = 12;
  testing::WriteSyntheticDataset(dir.path(), spec);
  std::ofstream(dir.path() / "cam" / "frames" / "000007.png") << "garbage";
  try {
    DetectDataset(dir.path(), Quiet(2));
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("000007.png"));
  }
  // A frame of the wrong size.
  cv::imwrite((dir.path() / "cam" / "frames" / "000007.png").string(), cv::Mat1w(10, 10, 100));
  EXPECT_THROW(DetectDataset(dir.path(), Quiet(1)), InputError);
  // A wrong value in cameras.yaml names file, line and key.
  std::ofstream(dir.path() / "cameras.yaml")
      << "schema_version: 1\ncameras:\n  - id: cam\n    width_px: -5\n";
  try {
    DetectDataset(dir.path(), Quiet(1));
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), ::testing::AllOf(HasSubstr("cameras.yaml:4"), HasSubstr("width_px")));
  }
}

TEST(DetectFrameDirectory, FramesFromElsewhereWithACameraYaml) {
  testutil::TempDir dir;
  testing::SyntheticDatasetSpec spec;
  spec.frames = 40;
  testing::WriteSyntheticDataset(dir.path(), spec);
  const CameraDescription camera =
      LoadCameraYaml(testutil::SourcePath("tests/data/detect/camera.yaml"));
  EXPECT_EQ(camera.id, "lab_camera");
  EXPECT_DOUBLE_EQ(camera.gain_e_per_dn, 4.0);
  const fs::path out = dir.path() / "out";
  const CameraDetectSummary s =
      DetectFrameDirectory(dir.path() / "cam" / "frames", camera, out, Quiet(2));
  EXPECT_EQ(s.frames, 40);
  EXPECT_EQ(s.tracks, 1);
  EXPECT_TRUE(fs::exists(out / "detections.csv"));
  EXPECT_TRUE(fs::exists(out / "burnout.yaml"));
  try {
    LoadCameraYaml(testutil::SourcePath("tests/data/detect/camera_typo.yaml"));
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("psf_sigma"));
  }
  // No PSF sigma known at all: a config error that says which option.
  CameraDescription no_psf = camera;
  no_psf.psf_sigma_px = 0.0;
  EXPECT_THROW(DetectFrameDirectory(dir.path() / "cam" / "frames", no_psf, out, Quiet(1)),
               ConfigError);
}

// The estimator whitens every detection with its covariance: a broken one in
// a hand-edited tracks.csv must be an input error naming the line, not an
// internal error deep in the fit.
TEST(ReadTracksCsv, Issue5NonPositiveCovarianceIsAnInputError) {
  const testutil::TempDir dir;
  const fs::path path = dir.path() / "tracks.csv";
  WriteFileAtomically(path,
                      "track_id,frame,t_s,u_px,v_px,sigma_u_px,sigma_v_px,cov_uv_px2,flux_e,snr\n"
                      "1,0,0.0,100.0,200.0,0.03,0.03,0.0,1000,30\n"
                      "1,1,0.1,100.1,200.1,0.03,0.03,0.5,1000,30\n");
  try {
    ReadTracksCsv(path, "cam");
    ADD_FAILURE() << "accepted a covariance with |cov_uv| > sigma_u sigma_v";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("tracks.csv:3"));
    EXPECT_THAT(e.what(), ::testing::HasSubstr("positive-definite"));
  }
}

TEST(DetectionsCsv, RoundTrip) {
  FrameDetections f;
  f.frame_index = 3;
  Detection d;
  d.frame_index = 3;
  d.t_s = 0.3;
  d.pixel = Eigen::Vector2d(10.123456789, 20.5);
  d.pixel_covariance << 0.01, 0.002, 0.002, 0.04;
  d.flux_e = 1234.5;
  d.snr = 17.25;
  d.flags = kFlagBlended | kFlagNearEdge;
  d.plume_axis_px = Eigen::Vector2d(1.25, -0.5);
  f.detections = {d};
  testutil::TempDir dir;
  WriteFileAtomically(dir.path() / "d.csv", DetectionsCsv({f}));
  const auto back = ReadDetectionsCsv(dir.path() / "d.csv", "cam");
  ASSERT_EQ(back.size(), 1u);
  EXPECT_NEAR(back[0].pixel.x(), 10.123456789, 1e-9);
  EXPECT_NEAR(back[0].pixel_covariance(0, 1), 0.002, 1e-12);
  EXPECT_NEAR(back[0].pixel_covariance(1, 1), 0.04, 1e-12);
  EXPECT_EQ(back[0].flags, d.flags);
  EXPECT_EQ(back[0].plume_axis_px, d.plume_axis_px);
}

// Files written before the plume axis columns existed still read (axis 0).
TEST(ReadTracksCsv, FilesWithoutThePlumeAxisColumnsRead) {
  const testutil::TempDir dir;
  const fs::path path = dir.path() / "tracks.csv";
  WriteFileAtomically(path,
                      "track_id,frame,t_s,u_px,v_px,sigma_u_px,sigma_v_px,cov_uv_px2,flux_e,snr\n"
                      "1,0,0.0,100.0,200.0,0.03,0.03,0.0,1000,30\n");
  const auto tracks = ReadTracksCsv(path, "cam");
  ASSERT_EQ(tracks.size(), 1u);
  ASSERT_EQ(tracks[0].detections.size(), 1u);
  EXPECT_EQ(tracks[0].detections[0].plume_axis_px, Eigen::Vector2d::Zero());
  WriteFileAtomically(path,
                      "track_id,frame,t_s,u_px,v_px,sigma_u_px,sigma_v_px,cov_uv_px2,flux_e,snr,plume_axis_u_px,"
                      "plume_axis_v_px\n1,0,0.0,100.0,200.0,0.03,0.03,0.0,1000,30,1.5,-0.25\n");
  EXPECT_EQ(ReadTracksCsv(path, "cam")[0].detections[0].plume_axis_px, Eigen::Vector2d(1.5, -0.25));
}

}  // namespace
}  // namespace irtrack::detect
