// SPDX-License-Identifier: MIT
#include "estimate/boost_observations.h"

#include <algorithm>
#include <cmath>

#include <ceres/ceres.h>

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

// The tail's flux after the cut-off t_c: the fading plume and the body's
// own glow, F(t) = A e^-(t - t_c) / tau + D e^-d (t - t_c) (a body heated by
// the air dims as it climbs into thinner air), fitted to ln F.
struct TailFit {
  double ln_a = 0.0, ln_tau = 0.0, ln_d = -1e300, d_rate = 0.0;
  double Plume(double dt) const { return std::exp(ln_a - dt / std::exp(ln_tau)); }
  double Body(double dt) const { return std::exp(ln_d - d_rate * dt); }
};

struct TailResidual {
  double dt, y;
  template <typename T>
  bool operator()(const T* p, T* r) const {
    using std::exp;
    using std::log;
    const T m = exp(p[0] - T(dt) / exp(p[1])) + exp(p[2] - p[3] * T(dt));
    r[0] = log(m) - T(y);
    return true;
  }
};

// The fit over the frames of (t_c + skip_s, t_c + span_s] (a frame
// straddling t_c holds boost too); false without six of them or without a
// fall. A tail without a floor in sight fits D at its lower bound (1e-6 A).
bool FitTail(const std::vector<Observation>& observations, const std::vector<size_t>& sequence, double t_c,
             double skip_s, double span_s, TailFit* fit) {
  std::vector<TailResidual> data;
  for (const size_t i : sequence) {
    const Observation& o = observations[i];
    const double dt = o.t_s - t_c;
    if (o.flux_e > 0.0 && dt > skip_s && dt <= span_s) data.push_back({dt, std::log(o.flux_e)});
  }
  if (data.size() < 6) return false;
  // Start: the plume from the first second (log-linear), the floor at the
  // last flux.
  double sw = 0, st = 0, sy = 0, stt = 0, sty = 0;
  for (const TailResidual& d : data) {
    if (d.dt > 1.0) continue;
    sw += 1;
    st += d.dt;
    sy += d.y;
    stt += d.dt * d.dt;
    sty += d.dt * d.y;
  }
  const double det = sw * stt - st * st;
  if (!(sw >= 3 && det > 0.0)) return false;
  const double slope = (sw * sty - st * sy) / det;
  if (!(slope < 0.0)) return false;
  // (The start inside the bounds below: Ceres refuses an infeasible one.)
  const double ln_a = (sy - slope * st) / sw;
  double p[4] = {ln_a, std::clamp(std::log(-1.0 / slope), std::log(0.011), std::log(90.0)),
                 std::max(data.back().y - 1.0, ln_a + std::log(2e-6)), 0.0};
  ceres::Problem problem;
  for (const TailResidual& d : data) {
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<TailResidual, 1, 4>(new TailResidual(d)), nullptr, p);
  }
  problem.SetParameterLowerBound(p, 1, std::log(0.01));
  problem.SetParameterUpperBound(p, 1, std::log(100.0));
  problem.SetParameterLowerBound(p, 2, p[0] + std::log(1e-6));
  problem.SetParameterLowerBound(p, 3, -1.0);
  problem.SetParameterUpperBound(p, 3, 5.0);
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = 100;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  if (!summary.IsSolutionUsable()) return false;
  *fit = TailFit{p[0], p[1], p[2], p[3]};
  return true;
}

}  // namespace

std::vector<Observation> SelectBoostObservations(const std::vector<Track>& tracks,
                                                 const std::vector<sim::SatelliteCamera>& cameras,
                                                 double burnout_time_s, const BoostOptions& options,
                                                 std::vector<PlumeSight>* plume_share,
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
  // Per camera: the drop, the cut-off, the tail after it and the plateau
  // before it.
  std::vector<double> drop_s(cameras.size()), cut_s(cameras.size()), plateau(cameras.size(), 0.0);
  std::vector<bool> has_tail(cameras.size(), false);
  std::vector<TailFit> tail(cameras.size());
  for (size_t c = 0; c < cameras.size(); ++c) {
    drop_s[c] = FluxDrop(observations, by_camera[c], burnout_time_s);
    // The detector's cut-off (timed inside its frame) where it agrees with
    // this camera's drop, else the drop.
    cut_s[c] = std::fabs(burnout_time_s - drop_s[c]) <= options.max_cutoff_drop_gap_s ? burnout_time_s : drop_s[c];
    has_tail[c] = FitTail(observations, by_camera[c], cut_s[c], options.tail_skip_s, options.tail_s + options.tail_fit_extra_s,
                          &tail[c]);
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
    PlumeSight sight;
    // During boost the plume outshines the body (taken as dark: a body's
    // own glow after burn-out says nothing of it before), seen through the
    // air's optical depth -ln(F / plateau); after the cut-off, the fitted
    // plume's share of the tail's flux.
    // (Before the cut-off only: a frame between the cut-off and the drop is
    // fading, not absorbed.)
    const double dc = o.t_s - cut_s[c];
    if (dc <= 0.0 && o.flux_e > 0.0 && plateau[c] > 0.0) sight.depth = std::max(0.0, std::log(plateau[c] / o.flux_e));
    if (dc > options.tail_skip_s && has_tail[c]) {
      const double plume = tail[c].Plume(dc), body = tail[c].Body(dc);
      sight.share = plume / (plume + body);
    }
    kept.push_back(o);
    plume_share->push_back(sight);
  }
  return kept;
}

}  // namespace irtrack::estimate
