// SPDX-License-Identifier: MIT
// End to end: RunPipeline on the seeded smoke scenario (paper.yaml at 2 Hz):
// rendered frames -> detections -> tracks -> burn-out -> estimate -> report.
#include "apps/pipeline.h"

#include <gtest/gtest.h>

#include <iostream>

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
}

}  // namespace
}  // namespace irtrack::apps
