// SPDX-License-Identifier: MIT
#include "detect/scoring.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "core/error.h"
#include "detect/dataset_io.h"
#include "tests/detect/synthetic_dataset.h"
#include "tests/testutil/testutil.h"

namespace irtrack::detect {
namespace {

TEST(ScoreDataset, ScoresASyntheticDataset) {
  testutil::TempDir dir;
  testing::SyntheticDatasetSpec spec;
  spec.frames = 120;
  spec.burnout_frame = 50;
  testing::WriteSyntheticDataset(dir.path(), spec);
  DetectRunOptions options;
  options.quiet = true;
  options.threads = 2;
  DetectDataset(dir.path(), options);
  const std::string table = ScoreAndWriteReport(dir.path(), ScoreOptions{});
  EXPECT_THAT(table, ::testing::HasSubstr("cam"));
  const YAML::Node report = YAML::LoadFile((dir.path() / "detection_report.yaml").string());
  const YAML::Node cam = report["cameras"][0];
  EXPECT_EQ(cam["id"].as<std::string>(), "cam");
  EXPECT_EQ(cam["frames"].as<int>(), 120);
  // SNR ~ 60 after burn-out, hundreds before: every frame detected.
  EXPECT_EQ(cam["detection_probability"].as<double>(), 1.0);
  // The hot pixel is rejected as a sharp artefact; noise adds at most a few
  // false alarms in 2.3 million pixels (< 1e-6 per pixel).
  EXPECT_LT(cam["false_alarms_per_frame"].as<double>(), 3.0 / 120.0);
  EXPECT_EQ(cam["tracks"]["false"].as<int>(), 0);
  EXPECT_EQ(cam["tracks"]["true"].as<int>(), 1);
  const YAML::Node c = cam["centroid_point_sources"];
  EXPECT_GT(c["count"].as<int>(), 100);
  EXPECT_LT(c["rms_over_crlb"].as<double>(), 1.3);
  EXPECT_GT(c["crlb_px"].as<double>(), 0.0);
  EXPECT_NEAR(cam["burnout"]["truth_t_s"].as<double>(), 5.0, 1e-9);
  EXPECT_LT(std::fabs(cam["burnout"]["error_frames"].as<double>()), 2.0);
  ASSERT_EQ(cam["phases"].size(), 2u);
}

// With the limb in the field (cameras.yaml's pose), `irtrack detect` drops
// the target while it crosses the band (DetectFrames hands the mask to the
// detector) and `irtrack score` counts those frames apart: Pd below 1 over
// all visible frames, 1 outside the band.
TEST(ScoreDataset, CountsTheLimbBandApart) {
  testutil::TempDir dir;
  testing::SyntheticDatasetSpec spec;
  spec.frames = 120;
  spec.burnout_frame = 50;
  spec.limb_u_px = 54.0;  // the target (u = 40.3 + 2 t) crosses it at t ~ 6.9 s
  testing::WriteSyntheticDataset(dir.path(), spec);
  DetectRunOptions options;
  options.quiet = true;
  options.threads = 2;
  options.detect.limb_exclusion_px = 3;
  DetectDataset(dir.path(), options);
  ScoreOptions score_options;
  score_options.limb_exclusion_px = 3;
  const std::string table = ScoreAndWriteReport(dir.path(), score_options);
  EXPECT_THAT(table, ::testing::HasSubstr("Pd outside the limb band 1.0000"));
  const YAML::Node cam =
      YAML::LoadFile((dir.path() / "detection_report.yaml").string())["cameras"][0];
  EXPECT_TRUE(cam["limb_band"]["known"].as<bool>());
  EXPECT_EQ(cam["limb_band"]["exclusion_px"].as<int>(), 3);
  // 6 columns of band at 2 px/s: ~30 frames.
  const int in_band = cam["limb_band"]["visible_frames"].as<int>();
  EXPECT_GE(in_band, 25);
  EXPECT_LE(in_band, 35);
  // A fit that lands just outside the band while the truth is just inside
  // may survive at either edge; none from the middle does.
  EXPECT_LE(cam["limb_band"]["detected"].as<int>(), 2);
  EXPECT_LT(cam["detection_probability"].as<double>(), 0.8);
  EXPECT_EQ(cam["detection_probability_outside_limb_band"].as<double>(), 1.0);
  EXPECT_EQ(cam["tracks"]["false"].as<int>(), 0);

  // Scored without the band (as if detect had not excluded it), the same
  // frames are plain misses.
  ScoreOptions no_band;
  no_band.limb_exclusion_px = 0;
  const std::vector<CameraScore> plain = ScoreDataset(dir.path(), no_band);
  EXPECT_EQ(plain[0].visible_in_limb_band, 0);
  EXPECT_EQ(plain[0].pd_outside_limb_band, plain[0].pd);
}

TEST(ScoreDataset, NeedsDetectionsFirst) {
  testutil::TempDir dir;
  testing::SyntheticDatasetSpec spec;
  spec.frames = 5;
  testing::WriteSyntheticDataset(dir.path(), spec);
  try {
    ScoreDataset(dir.path(), ScoreOptions{});
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("irtrack detect"));
  }
  ScoreOptions bad;
  bad.match_gate_px = -1.0;
  EXPECT_THROW(ScoreDataset(dir.path(), bad), ConfigError);
  ScoreOptions bad_band;
  bad_band.limb_exclusion_px = -1;
  EXPECT_THROW(ScoreDataset(dir.path(), bad_band), ConfigError);
}

}  // namespace
}  // namespace irtrack::detect
