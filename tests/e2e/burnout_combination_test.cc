// SPDX-License-Identifier: MIT
#include <gtest/gtest.h>

#include "apps/dataset_inputs.h"

namespace irtrack::apps {
namespace {

TEST(CombineBurnouts, InverseVarianceMeanOfAgreeingCameras) {
  const estimate::BurnoutEstimate b = CombineBurnouts({{{80.25, 0.03}, true}, {{80.35, 0.03}, true}});
  EXPECT_NEAR(b.t_s, 80.30, 1e-12);
  EXPECT_NEAR(b.sigma_s, 0.03 / std::sqrt(2.0), 1e-12);
}

// On the reference run one camera's target track broke and its burn-out
// came back as the track's end at 618.6 s; the drop seen by the other
// camera must win.
TEST(CombineBurnouts, Issue4BrokenTrackEndDoesNotPoisonTheFluxDrop) {
  const estimate::BurnoutEstimate b = CombineBurnouts({{{80.25, 0.029}, true}, {{618.59, 0.029}, false}});
  EXPECT_NEAR(b.t_s, 80.25, 1e-12);
  const estimate::BurnoutEstimate c = CombineBurnouts({{{80.25, 0.029}, true}, {{300.0, 0.029}, true}});
  EXPECT_NEAR(c.t_s, 80.25, 1e-12);
}

TEST(CombineBurnouts, TrackEndsOnlyWhenNoCameraSawADrop) {
  const estimate::BurnoutEstimate b = CombineBurnouts({{{81.0, 0.05}, false}, {{81.1, 0.05}, false}});
  EXPECT_NEAR(b.t_s, 81.05, 1e-12);
}

}  // namespace
}  // namespace irtrack::apps
