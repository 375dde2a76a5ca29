// SPDX-License-Identifier: MIT
// Sub-frame cut-off time from the flux of the frames around it.
//
// A frame tagged t (mid-exposure) integrates the target's intensity over
// [t - T/2, t + T/2], T the sensor's integration time; its flux is that
// integral over T. Model of the intensity in the frame clock (light time
// included: it changes by < 1e-4 s over the few seconds fitted):
//   boost, t < t_c:  B(t) = exp(beta0 + beta1 (t - t_ref)) (the level drifts
//                    with the range and the plume's growth),
//   after t_c:       B(t_c) exp(-(t - t_c) / tau) + D exp(-r (t - t_c)),
// D >= 0 a post-cut-off floor (a body that stays visible; 0 for a dark
// body) dimming at the rate r (a body heated by the air, climbing into
// thinner air). A frame that straddles t_c holds B over (t_c - t_start) / T of
// its exposure and the tail's integral over the rest; a frame after it only
// the tail, whose amplitude at t_c is tied to B (the plume fades from its
// boost level), so t_c is determined even when it falls between two
// exposures. Parameters beta0, beta1, t_c, ln(tau), D / B(t_ref), r are fitted
// by Ceres to ln(flux) of the boost frames before (the level and its
// drift), the frames after (tau, D) and the straddling frame (t_c), each
// with the variance sigma_sys^2 + 1 / snr^2, sigma_sys the boost frames'
// robust scatter about a line (the flux measure's own frame-to-frame
// error). The 1-sigma of t_c is the fit's, times sqrt of the reduced chi2
// when above 1, with sigma_floor_s added in quadrature.
// Flux measure: it must not saturate: the plume model's flux (detect/
// plume_fit.h, saturated core censored) does not; a footprint sum does.
#pragma once

#include <vector>

namespace irtrack::detect {

struct FluxSample {
  double t_s = 0.0;     // [s] mid-exposure
  double flux_e = 0.0;  // [e-] > 0
  double snr = 0.0;     // flux / its noise (<= 0: unknown)
};

struct SubframeCutoffOptions {
  double before_s = 3.0;      // [s] boost frames used, before the first guess
  double after_s = 4.0;       // [s] tail frames used, after it
  // Tail frames below this fraction of the boost level are not used: a
  // faint plume's flux is a PSF fit's (the plume model is kept for
  // extended and saturated sources), which misses ~35 % of an elongated
  // blob, and the hot body's glow takes over (measured on
  // paper_dark_body.yaml: the change comes at ~2e-2 of the boost level).
  double min_tail_fraction = 0.03;
  int min_before = 5;         // boost frames needed
  int min_after = 3;          // tail frames needed
  double sigma_floor_s = 0.002;  // [s] added in quadrature to the fit's sigma
  double min_sigma_sys = 0.002;  // [ln flux] floor of the per-frame scatter

  void Validate() const;
};

struct SubframeCutoff {
  bool found = false;
  double t_s = 0.0;          // [s] cut-off, frame clock
  double sigma_s = 0.0;      // [s] 1-sigma
  double tau_s = 0.0;        // [s] fitted e-folding time of the tail
  double level_e = 0.0;      // [e-] boost flux at the cut-off
  double floor_e = 0.0;      // [e-] D
  double reduced_chi2 = 0.0;
  int before = 0;            // frames used before and after the cut-off
  int after = 0;
};

// Samples in increasing time; t_guess_s a first cut-off (e.g. between the
// last frame at the boost level and the first below it); integration time
// T > 0 [s]. Not found when too few frames or the fit fails.
SubframeCutoff FitSubframeCutoff(const std::vector<FluxSample>& samples, double t_guess_s,
                                 double integration_time_s, const SubframeCutoffOptions& options);

// The model's flux [e-] of a frame tagged t_s, for tests.
double SubframeModelFlux(double t_s, double integration_time_s, double level_e, double drift_per_s,
                         double t_ref_s, double t_cut_s, double tau_s, double floor_e);

}  // namespace irtrack::detect
