// SPDX-License-Identifier: MIT
#include "detect/burnout.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/config_reader.h"
#include "core/error.h"

namespace irtrack::detect {

namespace {

const double kSqrt12 = std::sqrt(12.0);
// MAD of a unit Gaussian: Phi^-1(3/4).
constexpr double kMadToSigma = 1.482602218505602;

void CheckRange(const char* name, double value, double min, double max) {
  if (!(std::isfinite(value) && value >= min && value <= max)) {
    throw ConfigError(std::string("burnout options: ") + name + " = " + FormatNumber(value) +
                      " is outside [" + FormatNumber(min) + ", " + FormatNumber(max) + "]");
  }
}

}  // namespace

void BurnoutOptions::Validate() const {
  CheckRange("min_drop_log10", min_drop_log10, 0.01, 20.0);
  CheckRange("min_samples_each_side", min_samples_each_side, 1, 100000);
  CheckRange("max_join_gap_s", max_join_gap_s, 0.0, 1e6);
  CheckRange("max_join_distance_px", max_join_distance_px, 0.0, 1e6);
  CheckRange("min_followed_s", min_followed_s, 0.0, 1e6);
  CheckRange("knee_sigma", knee_sigma, 0.0, 1e3);
  CheckRange("knee_min_drop_log10", knee_min_drop_log10, 0.0, 10.0);
  CheckRange("knee_window_s", knee_window_s, 0.0, 1e4);
  CheckRange("integration_time_s", integration_time_s, 0.0, 1e4);
  CheckRange("max_subframe_shift_s", max_subframe_shift_s, 0.0, 1e6);
  CheckRange("max_subframe_sigma_s", max_subframe_sigma_s, 0.0, 1e6);
  subframe.Validate();
}

BurnoutEstimate EstimateBurnoutFromSeries(const std::vector<Detection>& series,
                                          const BurnoutOptions& options) {
  options.Validate();
  std::vector<const Detection*> s;
  std::vector<double> y;
  for (const Detection& d : series) {
    if (d.flux_e > 0.0 && std::isfinite(d.flux_e)) {
      s.push_back(&d);
      y.push_back(std::log10(d.flux_e));
    }
  }
  BurnoutEstimate best;
  const int n = static_cast<int>(s.size());
  const int m = options.min_samples_each_side;
  if (n >= 2 * m) {
    // Prefix sums give each split's two means and sum of squares in O(1).
    std::vector<double> c1(n + 1, 0.0), c2(n + 1, 0.0);
    for (int i = 0; i < n; ++i) {
      c1[i + 1] = c1[i] + y[i];
      c2[i + 1] = c2[i] + y[i] * y[i];
    }
    double best_sse = std::numeric_limits<double>::infinity();
    int best_k = -1;
    for (int k = m; k <= n - m; ++k) {  // split before sample k
      const double n1 = k, n2 = n - k;
      const double m1 = c1[k] / n1, m2 = (c1[n] - c1[k]) / n2;
      const double sse = (c2[k] - n1 * m1 * m1) + (c2[n] - c2[k] - n2 * m2 * m2);
      if (m1 - m2 >= options.min_drop_log10 && sse < best_sse) {
        best_sse = sse;
        best_k = k;
      }
    }
    if (best_k > 0) {
      const double m1 = c1[best_k] / best_k;
      const double m2 = (c1[n] - c1[best_k]) / (n - best_k);
      // Reassign samples near the step to the nearer level, so one partly
      // exposed frame does not shift it.
      int k = best_k;
      while (k > 1 && std::fabs(y[k - 1] - m2) < std::fabs(y[k - 1] - m1)) --k;
      while (k < n - 1 && std::fabs(y[k] - m1) < std::fabs(y[k] - m2)) ++k;
      // The plume does not vanish at once: it decays over seconds. The
      // burn-out is where the flux first leaves the boost level for good,
      // judged against the local level (the median of the knee_window_s
      // before a sample) with the band max(knee_sigma * scatter,
      // knee_min_drop_log10), the scatter a sample's own (robust spread of
      // consecutive differences over sqrt 2): the boost's level drifts by
      // decades as the plume climbs out of the absorbing air, which a
      // global median and spread would take for scatter.
      std::vector<double> diffs;
      for (int i = 1; i < k; ++i) diffs.push_back(std::fabs(y[i] - y[i - 1]));
      double scatter = 0.0;
      if (!diffs.empty()) {
        std::nth_element(diffs.begin(), diffs.begin() + diffs.size() / 2, diffs.end());
        scatter = kMadToSigma * diffs[diffs.size() / 2] / std::sqrt(2.0);
      }
      const double band = std::max(options.knee_sigma * scatter, options.knee_min_drop_log10);
      auto level_before = [&](int i, double* level) {
        std::vector<double> window;
        for (int j = i - 1; j >= 0 && s[j]->t_s >= s[i]->t_s - options.knee_window_s; --j) {
          window.push_back(y[j]);
        }
        if (window.empty()) return false;
        std::nth_element(window.begin(), window.begin() + window.size() / 2, window.end());
        *level = window[window.size() / 2];
        return true;
      };
      // The plateau's top: the highest local level before the step (a body
      // heated by the air can glow for seconds after the cut-off, dimming
      // slowly as it climbs, and put the step deep in that glow). From
      // there forward, the knee is the first sample below its local level by
      // the band with the next two too (for good: not one faint frame).
      int top = -1;
      double top_level = -std::numeric_limits<double>::infinity();
      std::vector<double> local(static_cast<size_t>(k), std::numeric_limits<double>::quiet_NaN());
      for (int i = 1; i < k; ++i) {
        double level;
        if (!level_before(i, &level)) continue;
        local[static_cast<size_t>(i)] = level;
        if (level > top_level) {
          top_level = level;
          top = i;
        }
      }
      if (top > 0) {
        for (int i = top; i + 2 < n && i <= k; ++i) {
          const double level = i < k ? local[static_cast<size_t>(i)] : std::numeric_limits<double>::quiet_NaN();
          if (!std::isfinite(level)) continue;
          if (y[i] < level - band && y[i + 1] < level - band && y[i + 2] < level - band) {
            k = i;
            break;
          }
        }
      }
      const double t_before = s[k - 1]->t_s;
      const double t_after = s[k]->t_s;
      best.found = true;
      best.method = "log_flux_step";
      best.t_s = 0.5 * (t_before + t_after);
      best.sigma_s = (t_after - t_before) / kSqrt12;
      best.drop_log10 = m1 - m2;
      best.level_before_log10_e = m1;
      best.level_after_log10_e = m2;
      best.last_bright_frame = s[k - 1]->frame_index;
      best.first_dim_frame = s[k]->frame_index;
      if (options.subframe_timing && options.integration_time_s > 0.0) {
        std::vector<FluxSample> flux;
        for (const Detection* d : s) flux.push_back({d->t_s, d->flux_e, d->snr});
        const SubframeCutoff cut =
            FitSubframeCutoff(flux, best.t_s, options.integration_time_s, options.subframe);
        if (cut.found && std::fabs(cut.t_s - best.t_s) <= options.max_subframe_shift_s &&
            cut.sigma_s <= options.max_subframe_sigma_s) {
          best.method = "subframe_flux";
          best.t_s = cut.t_s;
          best.sigma_s = cut.sigma_s;
        }
      }
    }
  }
  return best;
}

namespace {

// The series of track `first` joined with the later tracks that continue it
// (each the earliest to start within max_join_gap_s and
// max_join_distance_px of where the series ended).
std::vector<Detection> ChainFrom(const std::vector<Track>& tracks, size_t first,
                                 const BurnoutOptions& options, std::vector<int>* ids) {
  std::vector<Detection> series = tracks[first].detections;
  ids->assign(1, tracks[first].track_id);
  std::vector<char> used(tracks.size(), 0);
  used[first] = 1;
  for (bool joined = !series.empty(); joined;) {
    joined = false;
    const Detection& end = series.back();
    size_t pick = tracks.size();
    double pick_t = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < tracks.size(); ++i) {
      if (used[i] || tracks[i].detections.empty()) continue;
      const Detection& start = tracks[i].detections.front();
      const double gap = start.t_s - end.t_s;
      if (gap <= 0.0 || gap > options.max_join_gap_s) continue;
      if ((start.pixel - end.pixel).norm() > options.max_join_distance_px) continue;
      if (start.t_s < pick_t) {
        pick_t = start.t_s;
        pick = i;
      }
    }
    if (pick < tracks.size()) {
      used[pick] = 1;
      series.insert(series.end(), tracks[pick].detections.begin(), tracks[pick].detections.end());
      ids->push_back(tracks[pick].track_id);
      joined = true;
    }
  }
  return series;
}

}  // namespace

BurnoutEstimate EstimateBurnout(const std::vector<Track>& tracks, const BurnoutOptions& options) {
  options.Validate();
  BurnoutEstimate none;
  if (tracks.empty()) return none;
  // Every track starts a chain. The target's boost is the earliest drop
  // that the tracker follows for min_followed_s after it (the body flies on
  // for minutes; a flickering fragment of the Earth's limb that dims is gone
  // in seconds, and a later track of the body can start bright where it
  // left the limb and dim); without such a drop, the one followed longest.
  // (The brightest track alone is not the target's: re-entry heating can
  // make the body brighter near impact than the plume was, and the plume's
  // track often ends at burn-out where its centroid jumps.)
  BurnoutEstimate best;
  double best_after_s = -1.0;
  bool best_followed = false;
  for (size_t i = 0; i < tracks.size(); ++i) {
    if (tracks[i].detections.empty()) continue;
    std::vector<int> ids;
    const std::vector<Detection> series = ChainFrom(tracks, i, options, &ids);
    BurnoutEstimate estimate = EstimateBurnoutFromSeries(series, options);
    if (!estimate.found) continue;
    const double after_s = series.back().t_s - estimate.t_s;
    const bool followed = after_s >= options.min_followed_s;
    bool better;
    if (!best.found || followed != best_followed) {
      better = !best.found || followed;
    } else if (followed) {
      better = estimate.t_s < best.t_s || (estimate.t_s == best.t_s && estimate.drop_log10 > best.drop_log10);
    } else {
      better = after_s > best_after_s;
    }
    if (better) {
      estimate.track_ids = ids;
      best = estimate;
      best_after_s = after_s;
      best_followed = followed;
    }
  }
  if (best.found) return best;

  // No drop anywhere: the brightest track's chain simply ends (a body too
  // dark to see after burn-out): its end, half a (median) sample step later.
  size_t bright = 0;
  double peak = -1.0;
  for (size_t i = 0; i < tracks.size(); ++i) {
    for (const Detection& d : tracks[i].detections) {
      if (d.flux_e > peak) {
        peak = d.flux_e;
        bright = i;
      }
    }
  }
  std::vector<int> ids;
  const std::vector<Detection> series = ChainFrom(tracks, bright, options, &ids);
  BurnoutEstimate estimate;
  if (series.size() >= 2) {
    std::vector<double> steps;
    for (size_t i = 1; i < series.size(); ++i) steps.push_back(series[i].t_s - series[i - 1].t_s);
    std::nth_element(steps.begin(), steps.begin() + steps.size() / 2, steps.end());
    const double step = steps[steps.size() / 2];
    estimate.found = true;
    estimate.method = "track_end";
    estimate.t_s = series.back().t_s + 0.5 * step;
    estimate.sigma_s = step / kSqrt12;
    estimate.last_bright_frame = series.back().frame_index;
  }
  estimate.track_ids = ids;
  return estimate;
}

}  // namespace irtrack::detect
