// SPDX-License-Identifier: MIT
#include "estimate/boost_observations.h"

#include <algorithm>
#include <cmath>

#include "core/statistics.h"

namespace irtrack::estimate {

namespace {

// The fluxes of a camera's detections (indices in time order) that have
// one, with times inside [begin, end).
std::vector<double> FluxesBetween(const std::vector<Observation>& observations, const std::vector<size_t>& sequence,
                                  double begin_s, double end_s) {
  std::vector<double> f;
  for (const size_t i : sequence) {
    const Observation& o = observations[i];
    if (o.flux_e > 0.0 && o.t_s >= begin_s && o.t_s < end_s) f.push_back(o.flux_e);
  }
  return f;
}

// Where the flux leaves the boost plateau: the first detection within
// +-5 s of the detector's burn-out that is 10 % below the median of the 2 s
// before it, with the next two lower still (the detector's time when none is).
double FluxDrop(const std::vector<Observation>& observations, const std::vector<size_t>& sequence,
                double burnout_time_s) {
  std::vector<size_t> seq;
  for (const size_t i : sequence) {
    if (observations[i].flux_e > 0.0) seq.push_back(i);
  }
  auto flux = [&](size_t k) { return observations[seq[k]].flux_e; };
  for (size_t k = 0; k + 2 < seq.size(); ++k) {
    const double t = observations[seq[k]].t_s;
    if (t < burnout_time_s - 5.0 || t > burnout_time_s + 5.0) continue;
    std::vector<double> before;
    for (size_t j = 0; j < k; ++j) {
      if (observations[seq[j]].t_s >= t - 2.0) before.push_back(flux(j));
    }
    if (before.size() < 5) continue;
    if (flux(k) < 0.9 * UpperMedian(before) && flux(k + 1) < flux(k) && flux(k + 2) < flux(k + 1)) return t - 1e-6;
  }
  return burnout_time_s;
}

// ln F = c + s (t - t_drop) fitted to the fluxes of (t_drop, t_drop + span];
// false without three of them or without a fall.
bool FitFade(const std::vector<Observation>& observations, const std::vector<size_t>& sequence, double drop_s,
             double span_s, double* c, double* s) {
  double sw = 0, st = 0, sy = 0, stt = 0, sty = 0;
  for (const size_t i : sequence) {
    const Observation& o = observations[i];
    const double dt = o.t_s - drop_s;
    if (!(o.flux_e > 0.0) || dt <= 0.0 || dt > span_s) continue;
    const double y = std::log(o.flux_e);
    sw += 1;
    st += dt;
    sy += y;
    stt += dt * dt;
    sty += dt * y;
  }
  const double det = sw * stt - st * st;
  if (!(sw >= 3 && det > 0.0)) return false;
  *s = (sw * sty - st * sy) / det;
  *c = (sy - *s * st) / sw;
  return *s < 0.0;
}

}  // namespace

std::vector<Observation> SelectBoostObservations(const std::vector<Track>& tracks,
                                                 const std::vector<sim::SatelliteCamera>& cameras,
                                                 double burnout_time_s, const BoostOptions& options,
                                                 std::vector<double>* plume_share,
                                                 std::vector<double>* body_flux_e) {
  // The track to 5 s past the detector's burn-out; cut below at the drop
  // found in the fluxes + tail_s.
  const std::vector<Observation> observations =
      SelectObservations(tracks, cameras, -1e300, burnout_time_s + options.tail_s + 5.0);
  const int num_cameras = static_cast<int>(cameras.size());
  const std::vector<std::vector<size_t>> by_camera = SequencesByCamera(observations, num_cameras);
  if (body_flux_e != nullptr) {
    // The body's own level after burn-out, for the record: a body seen for
    // at least ten frames (fewer is no steady level), 0 otherwise.
    const std::vector<Observation> body = SelectObservations(
        tracks, cameras, burnout_time_s + options.body_flux_begin_s, burnout_time_s + options.body_flux_end_s);
    const std::vector<std::vector<size_t>> body_by_camera = SequencesByCamera(body, num_cameras);
    body_flux_e->assign(cameras.size(), 0.0);
    for (size_t c = 0; c < cameras.size(); ++c) {
      const std::vector<double> f = FluxesBetween(body, body_by_camera[c], -1e300, 1e300);
      if (f.size() >= 10) (*body_flux_e)[c] = UpperMedian(f);
    }
  }
  // Per camera: the drop, the fade after it and the plateau before it.
  std::vector<double> drop_s(cameras.size()), plateau(cameras.size(), 0.0);
  std::vector<bool> has_fade(cameras.size(), false);
  std::vector<double> fade_c(cameras.size(), 0.0), fade_s(cameras.size(), 0.0);
  for (size_t c = 0; c < cameras.size(); ++c) {
    drop_s[c] = FluxDrop(observations, by_camera[c], burnout_time_s);
    has_fade[c] = FitFade(observations, by_camera[c], drop_s[c], options.decay_fit_s, &fade_c[c], &fade_s[c]);
    const std::vector<double> f = FluxesBetween(observations, by_camera[c], drop_s[c] - 5.0, drop_s[c]);
    if (!f.empty()) plateau[c] = UpperMedian(f);
  }
  std::vector<Observation> kept;
  plume_share->clear();
  for (const Observation& o : observations) {
    const size_t c = static_cast<size_t>(o.camera_index);
    const double dt = o.t_s - drop_s[c];
    // The plume still burning through the absorbing air (fainter than
    // min_flux_fraction of its plateau), and past the tail: left out.
    if (dt <= 0.0 && o.flux_e > 0.0 && o.flux_e < options.min_flux_fraction * plateau[c]) continue;
    if (dt > options.tail_s) continue;
    // During boost the plume outshines the body (taken as dark: a body's
    // own glow after burn-out says nothing of it before); after the drop,
    // the extrapolated fade over the flux.
    double share = 1.0;
    if (dt > 0.0 && has_fade[c] && o.flux_e > 0.0) share = std::exp(fade_c[c] + fade_s[c] * dt) / o.flux_e;
    kept.push_back(o);
    plume_share->push_back(std::clamp(share, 0.0, 1.0));
  }
  return kept;
}

}  // namespace irtrack::estimate
