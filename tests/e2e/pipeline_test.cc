// SPDX-License-Identifier: MIT
// End to end: RunPipeline on the seeded smoke scenario (paper.yaml at 2 Hz):
// rendered frames -> detections -> tracks -> burn-out -> estimate -> report.
#include "apps/pipeline.h"

#include <gtest/gtest.h>

#include <iostream>

#include "detect/centroid_detector.h"
#include "tests/testutil/testutil.h"

namespace irtrack::apps {
namespace {

TEST(Pipeline, SmokeScenarioFromPixelsToImpact) {
  const ScenarioFile scenario = LoadScenarioFile(testutil::DataPath("scenarios/smoke.yaml"));
  PipelineOptions options;
  const RunResult run = RunPipeline(scenario, options);
  std::cout << RunSummaryText(scenario, run);
  ASSERT_EQ(run.reports.size(), 2u);
  const estimate::Report& sub = run.reports[0];
  const estimate::Report& paper = run.reports[1];
  ASSERT_EQ(sub.method, "subpixel");
  ASSERT_TRUE(sub.usable) << sub.failure;
  ASSERT_TRUE(paper.usable) << paper.failure;
  // The burn-out is found from the plume's drop within two frames (0.5 s each)
  // plus the plume's tail-off time.
  EXPECT_LT(std::abs(sub.burnout_error_s), 2.0);
  // Centroids from rendered frames: a few hundredths of a pixel.
  EXPECT_LT(sub.rms_residual_px, 0.1);
  // Impact within a few times its own Cramer-Rao CEP50 and far better than
  // the paper's 34 km.
  ASSERT_GT(sub.crlb_cep50_km, 0.0);
  EXPECT_LT(sub.impact_error_km, 5.0 * sub.crlb_cep50_km + 0.02);
  EXPECT_LT(sub.impact_error_km, 1.0);
  EXPECT_GT(paper.impact_error_km, sub.impact_error_km);
  // Issue 4: in the midcourse (10 s after burn-out to 15 s before the
  // terminal phase) nothing is resolved: no detection is flagged extended.
  // A faint candidate whose PSF fit failed used to be measured on its
  // footprint against the mesh's smooth level and reported as a bright
  // extended source (~1.6 % of the reference run's frames), and a hot pixel
  // on this run's last row was one in every frame (5 and 1199 here).
  const double from_s = run.truth.BurnoutTime() + 10.0;
  const double to_s = run.truth.Event("terminal").state.t_s - 15.0;
  int extended = 0, frames_with_detections = 0;
  for (const std::vector<Detection>& camera : run.detections) {
    long long last_frame = -1;
    for (const Detection& d : camera) {
      if (d.t_s < from_s || d.t_s > to_s) continue;
      if (d.frame_index != last_frame) ++frames_with_detections;
      last_frame = d.frame_index;
      if (d.flags & detect::kFlagExtended) ++extended;
    }
  }
  std::cout << "midcourse: " << extended << " extended detections in " << frames_with_detections
            << " frames with detections\n";
  EXPECT_GT(frames_with_detections, 1000);
  EXPECT_LE(extended, 2);
}

}  // namespace
}  // namespace irtrack::apps
