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
}

}  // namespace
}  // namespace irtrack::detect
