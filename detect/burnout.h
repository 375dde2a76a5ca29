// SPDX-License-Identifier: MIT
// Burn-out time from a target's signature.
//
// During boost the plume is orders of magnitude brighter than the body; at
// burn-out the flux drops sharply. Model: log10(flux) is one constant level
// before the burn-out and another after it (a step), fitted by least squares
// over every split between consecutive samples; the split with the smallest
// sum of squares wins if its drop is at least min_drop_log10 decades and each
// side has min_samples_each_side samples. A plume decays over seconds after
// burn-out (and a body heated by the air glows on, dimming for seconds),
// so the step is then moved to the knee: from the plateau's top (the
// highest local level before the step: the median of the knee_window_s
// before a sample) forward, the first sample that, with the next two, lies
// below its local level by more than the larger of knee_sigma times a
// sample's scatter (robust, from consecutive differences) and
// knee_min_drop_log10. The
// burn-out lies between the last sample at the boost level and the first
// below it: the estimate is the middle of that interval, its 1-sigma the
// interval over sqrt(12) (uniform).
// When the integration time is known, the step is then timed inside the
// frames around it from their fluxes (detect/burnout_subframe.h: the
// boost level before, the plume's exponential fading after, the frame that
// straddles the cut-off in between): method "subframe_flux", with the
// fit's 1-sigma; the interval above stays the fallback.
// If there is no such drop but the brightest track simply ends (a body too
// dark to see after burn-out), the end of the track (half a sample step after
// its last detection) is reported with method "track_end": that is only a
// bound if the target left the field of view or went behind the Earth, which
// the detector cannot tell.
// A series is a confirmed track joined with a later track that starts
// within max_join_gap_s of its end and within max_join_distance_px of where
// it ended (at burn-out the plume's centroid jumps to the body, which can
// break a track), and so on. Every track starts such a chain; the target's
// drop is the earliest that its chain follows for min_followed_s after it
// (without one: the drop followed longest). Without any drop, the chain of the
// track with the brightest detection gives "track_end".
#pragma once

#include <string>
#include <vector>

#include "core/detection.h"
#include "detect/burnout_subframe.h"

namespace irtrack::detect {

struct BurnoutOptions {
  double min_drop_log10 = 1.0;        // [decades] smallest flux drop called a burn-out
  int min_samples_each_side = 3;      // samples needed before and after the step
  double max_join_gap_s = 3.0;        // [s] gap allowed when joining two tracks
  double max_join_distance_px = 15.0; // [px]
  double min_followed_s = 20.0;       // [s] a drop the target's track goes on after
  // The knee: the first sample of the decay below the median of the
  // knee_window_s before it by max(knee_sigma * a sample's scatter,
  // knee_min_drop_log10).
  double knee_sigma = 5.0;            // [sigma of log10 flux]
  double knee_min_drop_log10 = 0.05;  // [decades]
  double knee_window_s = 1.0;         // [s]
  // Sub-frame timing (detect/burnout_subframe.h) of a log_flux_step drop,
  // when the sensor's integration time is known (> 0; `irtrack detect`
  // takes it from cameras.yaml's sensor block): method "subframe_flux".
  bool subframe_timing = true;
  double integration_time_s = 0.0;    // [s] exposure of a frame; 0: unknown
  // A sub-frame time farther than this from the knee's, or with a larger
  // 1-sigma, is not trusted.
  double max_subframe_shift_s = 0.5;  // [s]
  double max_subframe_sigma_s = 0.1;  // [s]
  SubframeCutoffOptions subframe;

  void Validate() const;
};

struct BurnoutEstimate {
  bool found = false;
  double t_s = 0.0;              // [s] burn-out time since the epoch
  double sigma_s = 0.0;          // [s] 1-sigma
  // "subframe_flux", "log_flux_step", "track_end" or "none"
  std::string method = "none";
  double drop_log10 = 0.0;       // [decades] fitted drop (log_flux_step)
  double level_before_log10_e = 0.0;  // fitted log10 flux [log10 e-] before
  double level_after_log10_e = 0.0;   // and after
  long long last_bright_frame = -1;
  long long first_dim_frame = -1;
  std::vector<int> track_ids;    // tracks the series came from
};

// From one time series (times increasing, fluxes > 0; others are skipped).
BurnoutEstimate EstimateBurnoutFromSeries(const std::vector<Detection>& series,
                                          const BurnoutOptions& options);

// From a camera's confirmed tracks (see the file comment).
BurnoutEstimate EstimateBurnout(const std::vector<Track>& tracks, const BurnoutOptions& options);

}  // namespace irtrack::detect
