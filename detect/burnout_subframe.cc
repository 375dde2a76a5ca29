// SPDX-License-Identifier: MIT
#include "detect/burnout_subframe.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "core/config_reader.h"
#include "core/error.h"

namespace irtrack::detect {

namespace {

// MAD of a unit Gaussian: Phi^-1(3/4).
constexpr double kMadToSigma = 1.482602218505602;
constexpr int kNumParams = 6;  // beta0, beta1, t_c, ln tau, d = D / B(t_ref), r
// Bounds of the tail's e-folding time [s]: far outside any plume's.
constexpr double kMinTauS = 1e-3;
constexpr double kMaxTauS = 1e3;
// Bound of the floor's rate of change [1/s]: a body's glow changes over seconds
// (an e-folding time >= 2 s), slower than any plume's fade, which a faster
// floor would mimic.
constexpr double kMaxFloorRatePerS = 0.5;

void CheckRange(const char* name, double value, double min, double max) {
  if (!(std::isfinite(value) && value >= min && value <= max)) {
    throw ConfigError(std::string("sub-frame cut-off options: ") + name + " = " +
                      FormatNumber(value) + " is outside [" + FormatNumber(min) + ", " +
                      FormatNumber(max) + "]");
  }
}

// The flux of the frame tagged t (model of the file comment); p as
// kNumParams, times relative to t_ref.
template <typename T>
T ModelFlux(double t, double t_int, const T* p) {
  using std::exp;
  const double ts = t - 0.5 * t_int, te = t + 0.5 * t_int;
  const T& tc = p[2];
  const T tau = exp(p[3]);
  const T floor = p[4] * exp(p[0]);
  auto level = [&](const T& at) { return exp(p[0] + p[1] * at); };
  if (te <= tc) return level(T(t));
  const T tail_amp = level(tc) * tau / t_int;
  // The floor dims at the rate r (a body heated by the air, climbing),
  // taken at the middle of the part of the exposure after t_c.
  if (ts >= tc) return tail_amp * (exp(-(ts - tc) / tau) - exp(-(te - tc) / tau)) + floor * exp(-p[5] * (T(t) - tc));
  // Straddles t_c: the boost level over [ts, t_c], the tail over the rest.
  return level(0.5 * (T(ts) + tc)) * (tc - ts) / t_int + tail_amp * (1.0 - exp(-(te - tc) / tau)) +
         floor * (te - tc) / t_int * exp(-p[5] * 0.5 * (te - tc));
}

struct LogFluxResidual {
  double t;      // relative to t_ref
  double y;      // ln flux
  double inv_sigma;
  double t_int;
  template <typename T>
  bool operator()(const T* p, T* r) const {
    using std::log;
    using std::isfinite;
    const T m = ModelFlux(t, t_int, p);
    if (!(m > 0.0) || !isfinite(m)) return false;  // a step Ceres rejects
    r[0] = (log(m) - y) * inv_sigma;
    return isfinite(r[0]);
  }
};

// Robust scatter of y about its least-squares line in t.
double LineScatter(const std::vector<double>& t, const std::vector<double>& y, double* slope,
                   double* intercept) {
  const size_t n = t.size();
  double st = 0, sy = 0, stt = 0, sty = 0;
  for (size_t i = 0; i < n; ++i) {
    st += t[i];
    sy += y[i];
    stt += t[i] * t[i];
    sty += t[i] * y[i];
  }
  const double det = n * stt - st * st;
  *slope = det > 0.0 ? (n * sty - st * sy) / det : 0.0;
  *intercept = (sy - *slope * st) / n;
  std::vector<double> dev;
  for (size_t i = 0; i < n; ++i) dev.push_back(std::fabs(y[i] - *intercept - *slope * t[i]));
  std::nth_element(dev.begin(), dev.begin() + dev.size() / 2, dev.end());
  return kMadToSigma * dev[dev.size() / 2];
}

}  // namespace

void SubframeCutoffOptions::Validate() const {
  CheckRange("before_s", before_s, 0.0, 1e4);
  CheckRange("after_s", after_s, 0.0, 1e4);
  CheckRange("min_tail_fraction", min_tail_fraction, 0.0, 1.0);
  CheckRange("min_before", min_before, 2, 100000);
  CheckRange("min_after", min_after, 1, 100000);
  CheckRange("sigma_floor_s", sigma_floor_s, 0.0, 1e3);
  CheckRange("min_sigma_sys", min_sigma_sys, 0.0, 10.0);
}

double SubframeModelFlux(double t_s, double integration_time_s, double level_e, double drift_per_s,
                         double t_ref_s, double t_cut_s, double tau_s, double floor_e) {
  const double p[kNumParams] = {std::log(level_e), drift_per_s, t_cut_s - t_ref_s, std::log(tau_s),
                                floor_e / level_e, 0.0};
  return ModelFlux(t_s - t_ref_s, integration_time_s, p);
}

SubframeCutoff FitSubframeCutoff(const std::vector<FluxSample>& samples, double t_guess_s,
                                 double integration_time_s, const SubframeCutoffOptions& options) {
  options.Validate();
  SubframeCutoff out;
  const double t_int = integration_time_s;
  if (!(std::isfinite(t_int) && t_int > 0.0)) return out;
  const double t_ref = t_guess_s;
  // The boost frames clear of the guess (a frame either side of it may
  // straddle the cut-off): the level, its drift and the scatter.
  std::vector<double> tb, yb;
  for (const FluxSample& s : samples) {
    if (!(s.flux_e > 0.0) || !std::isfinite(s.flux_e)) continue;
    const double t = s.t_s - t_ref;
    if (t >= -options.before_s && t < -1.5 * t_int) {
      tb.push_back(t);
      yb.push_back(std::log(s.flux_e));
    }
  }
  if (static_cast<int>(tb.size()) < options.min_before) return out;
  double beta1 = 0.0, beta0 = 0.0;
  const double scatter = std::max(options.min_sigma_sys, LineScatter(tb, yb, &beta1, &beta0));

  // Every frame of the window above the tail's cut.
  std::vector<LogFluxResidual> residuals;
  std::vector<double> ta, ya;  // after the guess: the start of tau
  const double min_log = beta0 + std::log(std::max(options.min_tail_fraction, 1e-300));
  for (const FluxSample& s : samples) {
    if (!(s.flux_e > 0.0) || !std::isfinite(s.flux_e)) continue;
    const double t = s.t_s - t_ref;
    if (t < -options.before_s || t > options.after_s) continue;
    const double y = std::log(s.flux_e);
    if (t > 0.0 && y < min_log) continue;
    const double rel = s.snr > 0.0 ? 1.0 / s.snr : 0.0;
    residuals.push_back({t, y, 1.0 / std::sqrt(scatter * scatter + rel * rel), t_int});
    if (t > 1.5 * t_int) {
      ta.push_back(t);
      ya.push_back(y);
    }
  }
  if (static_cast<int>(ta.size()) < options.min_after) return out;
  double tail_slope = 0.0, tail_intercept = 0.0;
  LineScatter(ta, ya, &tail_slope, &tail_intercept);
  const double tau0 = std::clamp(tail_slope < 0.0 ? -1.0 / tail_slope : 1.0, 10 * kMinTauS, 0.1 * kMaxTauS);

  // Multi-start in t_c (the cost is piecewise in which frame straddles).
  double best_cost = std::numeric_limits<double>::infinity();
  double best[kNumParams];
  double best_cov_tc = 0.0;
  for (int k = -4; k <= 4; ++k) {
    double p[kNumParams] = {beta0, beta1, 0.5 * k * t_int, std::log(tau0), 0.0, 0.0};
    ceres::Problem problem;
    for (const LogFluxResidual& r : residuals) {
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<LogFluxResidual, 1, kNumParams>(
                                   new LogFluxResidual(r)),
                               nullptr, p);
    }
    problem.SetParameterLowerBound(p, 2, -options.before_s);
    problem.SetParameterUpperBound(p, 2, options.after_s);
    problem.SetParameterLowerBound(p, 3, std::log(kMinTauS));
    problem.SetParameterUpperBound(p, 3, std::log(kMaxTauS));
    problem.SetParameterLowerBound(p, 4, 0.0);
    problem.SetParameterLowerBound(p, 5, -kMaxFloorRatePerS);
    problem.SetParameterUpperBound(p, 5, kMaxFloorRatePerS);
    ceres::Solver::Options so;
    so.max_num_iterations = 100;
    so.linear_solver_type = ceres::DENSE_QR;
    so.function_tolerance = 1e-12;
    so.parameter_tolerance = 1e-12;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    if (!summary.IsSolutionUsable() || !(summary.final_cost < best_cost)) continue;
    ceres::Covariance::Options co;
    // Without a floor (a dark body: D at its bound 0) its rate r is not
    // seen: the pseudo-inverse leaves that direction out.
    co.algorithm_type = ceres::DENSE_SVD;
    co.null_space_rank = -1;
    ceres::Covariance covariance(co);
    const std::vector<std::pair<const double*, const double*>> blocks = {{p, p}};
    if (!covariance.Compute(blocks, &problem)) continue;
    double cov[kNumParams * kNumParams];
    covariance.GetCovarianceBlock(p, p, cov);
    best_cost = summary.final_cost;
    std::copy(p, p + kNumParams, best);
    best_cov_tc = cov[2 * kNumParams + 2];
  }
  if (!std::isfinite(best_cost) || !(best_cov_tc > 0.0)) return out;
  const int dof = static_cast<int>(residuals.size()) - kNumParams;
  if (dof <= 0) return out;
  out.found = true;
  out.reduced_chi2 = 2.0 * best_cost / dof;
  out.t_s = t_ref + best[2];
  out.sigma_s = std::sqrt(best_cov_tc * std::max(1.0, out.reduced_chi2) +
                          options.sigma_floor_s * options.sigma_floor_s);
  out.tau_s = std::exp(best[3]);
  out.level_e = std::exp(best[0] + best[1] * best[2]);
  out.floor_e = best[4] * std::exp(best[0]);
  for (const LogFluxResidual& r : residuals) {
    if (r.t + 0.5 * t_int <= best[2]) ++out.before;
    if (r.t - 0.5 * t_int >= best[2]) ++out.after;
  }
  if (out.before < options.min_before || out.after < options.min_after) out.found = false;
  return out;
}

}  // namespace irtrack::detect
