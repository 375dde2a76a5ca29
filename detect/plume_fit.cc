// SPDX-License-Identifier: MIT
#include "detect/plume_fit.h"

#include <ceres/tiny_solver.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "core/config_reader.h"
#include "core/error.h"
#include "detect/psf_model.h"

namespace irtrack::detect {

namespace {

constexpr int kNumParams = 8;  // cu, cv, au, av, s, f, b, q
// The weak prior q ~ N(0, 1) (a point as bright as the plume's start flux)
// keeps the normal equations regular when the line shrinks to a point,
// where the plume's and the point's fluxes are one.
constexpr double kPointPriorSigma = 1.0;
constexpr double kPixelVariancePx2 = 1.0 / 12.0;
// A solve stops when a step changes chi2 by less than this times the
// reduced chi2 (at least 1): a step worth ~1e-3 of the parameters' sigmas,
// in units where the misfit is noise (see psf_fit.cc's kFitChi2Tolerance).
constexpr double kChi2Tolerance = 1e-6;
constexpr double kStepTolerance = 1e-12;
constexpr double kGradientTolerance = 1e-20;
// Median of a chi-square of one degree of freedom: a robust scale of
// squared whitened residuals.
constexpr double kChi2OneDofMedian = 0.454936423119572;
// Rounds of outlier clipping (each a refit).
constexpr int kClipRounds = 2;
// Below this start length [px] the profile's direction does not matter:
// one start only.
constexpr double kOneStartAxisPx = 0.15;

void CheckRange(const char* name, double value, double min, double max) {
  if (!(std::isfinite(value) && value >= min && value <= max)) {
    throw ConfigError(std::string("plume fit options: ") + name + " = " + FormatNumber(value) +
                      " is outside [" + FormatNumber(min) + ", " + FormatNumber(max) + "]");
  }
}

// The segments of the truncated exponential profile.
struct Profile {
  std::vector<double> weight;  // w_i, sum 1
  std::vector<double> offset;  // l_i - lbar [e-foldings]
  double variance = 0.0;       // sum w_i (l_i - lbar)^2 [e-foldings^2]
  double mean = 0.0;           // lbar [e-foldings]: the body is at c - lbar a
};

Profile MakeProfile(const PlumeFitOptions& options) {
  Profile p;
  const int n = options.segments;
  const double k = options.profile_lengths;
  const double norm = 1.0 - std::exp(-k);
  std::vector<double> mid(n);
  double mean = 0.0;
  for (int i = 0; i < n; ++i) {
    const double l0 = k * i / n, l1 = k * (i + 1) / n;
    p.weight.push_back((std::exp(-l0) - std::exp(-l1)) / norm);
    mid[i] = 0.5 * (l0 + l1);
    mean += p.weight[i] * mid[i];
  }
  p.mean = mean;
  for (int i = 0; i < n; ++i) {
    p.offset.push_back(mid[i] - mean);
    p.variance += p.weight[i] * p.offset[i] * p.offset[i];
  }
  return p;
}

// The whitened residuals of a box as a function of the parameters, for
// TinySolver (jacobian column-major), with the weights held fixed.
class PlumeFunction {
 public:
  using Scalar = double;
  enum { NUM_RESIDUALS = Eigen::Dynamic, NUM_PARAMETERS = kNumParams };

  // point_sigma_px > 0: the body's point (PSF sigma) at the line's head,
  // flux q F0; 0: no point (q held at 0 by its prior).
  PlumeFunction(const PlumeWindow& window, const Profile& profile, double flux_scale_e,
                bool censor, double point_sigma_px)
      : window_(window), profile_(profile), flux_scale_e_(flux_scale_e),
        point_sigma_px_(point_sigma_px) {
    for (int r = 0; r < window.height_px; ++r) {
      for (int c = 0; c < window.width_px; ++c) {
        const size_t k = static_cast<size_t>(r) * window.width_px + c;
        const bool saturated = !window.saturated.empty() && window.saturated[k];
        if (saturated ? !censor : !window.valid[k]) continue;
        pixels_.push_back({c, r, window.value_e[k], 1.0, saturated});
      }
    }
    const size_t n = profile.weight.size();
    ex_.resize(n * window.width_px);
    ey_.resize(n * window.height_px);
    px_.resize(window.width_px);
    py_.resize(window.height_px);
  }
  // The pixels' residuals, then the point flux's prior.
  int NumResiduals() const { return static_cast<int>(pixels_.size()) + 1; }
  int NumPixels() const { return static_cast<int>(pixels_.size()); }
  int NumParameters() const { return kNumParams; }

  // Weights 1/sigma_k from the model at `params`.
  void SetWeightsFrom(const double* params, double relative_error) {
    Fractions(params);
    const double flux = params[5] * flux_scale_e_, point = params[7] * flux_scale_e_;
    for (Pixel& p : pixels_) {
      double source = std::max(0.0, flux * Sums(p, nullptr) + point * Point(p, nullptr));
      if (p.saturated) source = std::max(source, std::max(0.0, p.value_e));
      p.weight = 1.0 / std::sqrt(window_.background_variance_e2 +
                                 window_.source_variance_per_e * source +
                                 relative_error * relative_error * source * source);
    }
  }

  bool operator()(const double* params, double* residuals, double* jacobian) const {
    if (!(params[4] > 0.0) || !std::isfinite(params[4])) return false;
    Fractions(params);
    const double flux = params[5] * flux_scale_e_, point = params[7] * flux_scale_e_;
    const double lbar = profile_.mean;
    const int nr = NumResiduals(), np = NumPixels();
    double grad[5], pgrad[2];
    for (int k = 0; k < np; ++k) {
      const Pixel& p = pixels_[k];
      const double shape = Sums(p, jacobian != nullptr ? grad : nullptr);
      const double dot = Point(p, jacobian != nullptr ? pgrad : nullptr);
      const double m = flux * shape + point * dot + params[6];
      // A saturated pixel only says m >= its level.
      const bool active = !p.saturated || m < p.value_e;
      residuals[k] = active ? p.weight * (m - p.value_e) : 0.0;
      if (jacobian != nullptr) {
        const double w = active ? p.weight : 0.0;
        // The point is at c - lbar a.
        jacobian[0 * nr + k] = w * (flux * grad[0] + point * pgrad[0]);
        jacobian[1 * nr + k] = w * (flux * grad[1] + point * pgrad[1]);
        jacobian[2 * nr + k] = w * (flux * grad[2] - lbar * point * pgrad[0]);
        jacobian[3 * nr + k] = w * (flux * grad[3] - lbar * point * pgrad[1]);
        jacobian[4 * nr + k] = w * flux * grad[4];
        jacobian[5 * nr + k] = w * flux_scale_e_ * shape;
        jacobian[6 * nr + k] = w;
        jacobian[7 * nr + k] = w * flux_scale_e_ * dot;
      }
    }
    residuals[np] = params[7] / kPointPriorSigma;
    if (jacobian != nullptr) {
      for (int j = 0; j < kNumParams; ++j) jacobian[j * nr + np] = j == 7 ? 1.0 / kPointPriorSigma : 0.0;
    }
    return true;
  }

  // Leaves out the pixels whose whitened residual at `params` exceeds
  // clip_sigma times the residuals' robust scale (at least 1): a dead or
  // hot pixel under the plume, which the detector's maps do not know.
  // Returns the number left out.
  int DropOutliers(const double* params, double clip_sigma) {
    std::vector<double> r(NumResiduals());
    if (!(*this)(params, r.data(), nullptr)) return 0;
    r.pop_back();  // the prior
    std::vector<double> r2;
    for (size_t k = 0; k < r.size(); ++k) {
      if (r[k] != 0.0) r2.push_back(r[k] * r[k]);  // censored pixels above their level: no information
    }
    if (r2.size() < 2 * kNumParams) return 0;
    std::nth_element(r2.begin(), r2.begin() + r2.size() / 2, r2.end());
    const double scale = std::sqrt(std::max(1.0, r2[r2.size() / 2] / kChi2OneDofMedian));
    const double limit = clip_sigma * scale;
    size_t kept = 0;
    for (size_t k = 0; k < pixels_.size(); ++k) {
      if (std::fabs(r[k]) <= limit) pixels_[kept++] = pixels_[k];
    }
    const int dropped = static_cast<int>(pixels_.size() - kept);
    pixels_.resize(kept);
    return dropped;
  }

  // Unit-flux model of every pixel at `params` (no background, no point).
  std::vector<double> Shapes(const double* params) const {
    Fractions(params);
    std::vector<double> out;
    for (const Pixel& p : pixels_) out.push_back(Sums(p, nullptr));
    return out;
  }
  struct Pixel {
    int col;
    int row;
    double value_e;
    double weight;
    bool saturated;
  };
  const std::vector<Pixel>& pixels() const { return pixels_; }
  int Saturated() const {
    return static_cast<int>(std::count_if(pixels_.begin(), pixels_.end(),
                                          [](const Pixel& p) { return p.saturated; }));
  }

 private:
  void Fractions(const double* params) const {
    const size_t n = profile_.weight.size();
    for (size_t i = 0; i < n; ++i) {
      const double t = profile_.offset[i];
      IntegratedGaussianRun(window_.x0_px, window_.width_px, params[0] + t * params[2], params[4],
                            &ex_[i * window_.width_px]);
      IntegratedGaussianRun(window_.y0_px, window_.height_px, params[1] + t * params[3], params[4],
                            &ey_[i * window_.height_px]);
    }
    if (point_sigma_px_ > 0.0) {
      const double lbar = profile_.mean;
      IntegratedGaussianRun(window_.x0_px, window_.width_px, params[0] - lbar * params[2],
                            point_sigma_px_, px_.data());
      IntegratedGaussianRun(window_.y0_px, window_.height_px, params[1] - lbar * params[3],
                            point_sigma_px_, py_.data());
    }
  }
  // sum_i w_i Ex Ey of pixel p and, when grad is not null, its derivatives
  // by cu, cv, au, av, s.
  double Sums(const Pixel& p, double* grad) const {
    const size_t n = profile_.weight.size();
    const int w = window_.width_px, h = window_.height_px;
    double s0 = 0.0, su = 0.0, sv = 0.0, sau = 0.0, sav = 0.0, ss = 0.0;
    for (size_t i = 0; i < n; ++i) {
      const PixelFraction& fx = ex_[i * w + p.col];
      const PixelFraction& fy = ey_[i * h + p.row];
      const double wi = profile_.weight[i];
      s0 += wi * fx.value * fy.value;
      if (grad != nullptr) {
        const double gu = wi * fx.d_center * fy.value, gv = wi * fx.value * fy.d_center;
        su += gu;
        sv += gv;
        sau += profile_.offset[i] * gu;
        sav += profile_.offset[i] * gv;
        ss += wi * (fx.d_sigma * fy.value + fx.value * fy.d_sigma);
      }
    }
    if (grad != nullptr) {
      grad[0] = su;
      grad[1] = sv;
      grad[2] = sau;
      grad[3] = sav;
      grad[4] = ss;
    }
    return s0;
  }
  // The point's unit-flux fraction on pixel p and its derivatives by its
  // position (u, v).
  double Point(const Pixel& p, double* grad) const {
    if (!(point_sigma_px_ > 0.0)) {
      if (grad != nullptr) grad[0] = grad[1] = 0.0;
      return 0.0;
    }
    const PixelFraction& fx = px_[p.col];
    const PixelFraction& fy = py_[p.row];
    if (grad != nullptr) {
      grad[0] = fx.d_center * fy.value;
      grad[1] = fx.value * fy.d_center;
    }
    return fx.value * fy.value;
  }

  const PlumeWindow& window_;
  const Profile& profile_;
  double flux_scale_e_;
  double point_sigma_px_;
  std::vector<Pixel> pixels_;
  mutable std::vector<PixelFraction> ex_, ey_, px_, py_;
};

struct Solution {
  bool ok = false;
  Eigen::Matrix<double, kNumParams, 1> x;
  double chi2 = std::numeric_limits<double>::infinity();
  int iterations = 0;
  bool converged = false;
};

Solution Solve(PlumeFunction* function, Eigen::Matrix<double, kNumParams, 1> x,
               const PlumeFitOptions& options) {
  using Solver = ceres::TinySolver<PlumeFunction>;
  Solver solver;
  solver.options.max_num_iterations = options.max_iterations + 1;
  solver.options.parameter_tolerance = kStepTolerance;
  solver.options.gradient_tolerance = kGradientTolerance;
  Solution out;
  const int dof = std::max(1, function->NumResiduals() - kNumParams);
  double reduced = 1.0;
  for (int pass = 0; pass < options.reweight_passes; ++pass) {
    function->SetWeightsFrom(x.data(), options.relative_model_error);
    solver.options.function_tolerance = kChi2Tolerance * std::max(1.0, reduced);
    const Solver::Summary& summary = solver.Solve(*function, &x);
    out.iterations += summary.iterations;
    if (!x.allFinite()) return out;
    out.converged = summary.status != Solver::HIT_MAX_ITERATIONS;
    reduced = 2.0 * summary.final_cost / dof;
  }
  Eigen::VectorXd r(function->NumResiduals());
  if (!(*function)(x.data(), r.data(), nullptr)) return out;
  out.ok = true;
  out.x = x;
  out.chi2 = r.squaredNorm();
  return out;
}

}  // namespace

void PlumeFitOptions::Validate() const {
  CheckRange("profile_lengths", profile_lengths, 0.1, 50.0);
  CheckRange("segments", segments, 1, 1024);
  CheckRange("relative_model_error", relative_model_error, 0.0, 1.0);
  CheckRange("max_iterations", max_iterations, 1, 10000);
  CheckRange("reweight_passes", reweight_passes, 1, 100);
  CheckRange("min_sigma_ratio", min_sigma_ratio, 0.01, 1.0);
  CheckRange("max_sigma_ratio", max_sigma_ratio, 1.0, 1000.0);
  CheckRange("max_axis_px", max_axis_px, 0.0, 1e6);
  CheckRange("clip_sigma", clip_sigma, 0.0, 1e6);
}

double PlumeModelAt(int x_px, int y_px, double cu_px, double cv_px, double au_px, double av_px,
                    double sigma_px, double flux_e, const PlumeFitOptions& options) {
  const Profile profile = MakeProfile(options);
  double sum = 0.0;
  for (size_t i = 0; i < profile.weight.size(); ++i) {
    const double t = profile.offset[i];
    sum += profile.weight[i] * IntegratedGaussian1D(x_px, cu_px + t * au_px, sigma_px).value *
           IntegratedGaussian1D(y_px, cv_px + t * av_px, sigma_px).value;
  }
  return flux_e * sum;
}

void PlumeMeasureOptions::Validate() const {
  fit.Validate();
  CheckRange("sigma_floor_px", sigma_floor_px, 0.0, 100.0);
  CheckRange("unsaturated_sigma_floor_px", unsaturated_sigma_floor_px, 0.0, 100.0);
  CheckRange("max_negative_point_fraction", max_negative_point_fraction, 0.0, 1e6);
  CheckRange("negative_point_sigma_px", negative_point_sigma_px, 0.0, 100.0);
  CheckRange("min_box_half_width_px", min_box_half_width_px, 0, 1000);
  CheckRange("max_shift_px", max_shift_px, 0.0, 1e6);
}

cv::Rect FootprintBox(const cv::Mat1b& mask, int x, int y, int margin_px) {
  int bx0 = x, by0 = y, bx1 = x, by1 = y;
  auto any_in_row = [&](int yy, int xa, int xb) {
    for (int xx = xa; xx <= xb; ++xx)
      if (mask(yy, xx)) return true;
    return false;
  };
  auto any_in_col = [&](int xx, int ya, int yb) {
    for (int yy = ya; yy <= yb; ++yy)
      if (mask(yy, xx)) return true;
    return false;
  };
  for (bool grew = true; grew;) {
    grew = false;
    if (by0 > 0 && any_in_row(by0 - 1, bx0, bx1)) { --by0; grew = true; }
    if (by1 < mask.rows - 1 && any_in_row(by1 + 1, bx0, bx1)) { ++by1; grew = true; }
    if (bx0 > 0 && any_in_col(bx0 - 1, by0, by1)) { --bx0; grew = true; }
    if (bx1 < mask.cols - 1 && any_in_col(bx1 + 1, by0, by1)) { ++bx1; grew = true; }
  }
  bx0 = std::max(0, bx0 - margin_px);
  by0 = std::max(0, by0 - margin_px);
  bx1 = std::min(mask.cols - 1, bx1 + margin_px);
  by1 = std::min(mask.rows - 1, by1 + margin_px);
  return cv::Rect(bx0, by0, bx1 - bx0 + 1, by1 - by0 + 1);
}

bool MeasurePlume(const cv::Mat1w& frame, const BackgroundMesh& mesh, const cv::Rect& footprint,
                  double gain_e_per_dn, double saturation_dn, double noise_e, double psf_sigma_px,
                  const PlumeMeasureOptions& options, Detection* detection) {
  // The footprint's box, grown to min_box_half_width_px around its centroid
  // (a fading plume's faint end is below the threshold mask).
  const int cx = static_cast<int>(std::lround(detection->pixel.x()));
  const int cy = static_cast<int>(std::lround(detection->pixel.y()));
  const int r = options.min_box_half_width_px;
  const cv::Rect grown = footprint | cv::Rect(cx - r, cy - r, 2 * r + 1, 2 * r + 1);
  const cv::Rect box = grown & cv::Rect(0, 0, frame.cols, frame.rows);
  if (box.empty()) return false;
  PlumeWindow w;
  w.x0_px = box.x;
  w.y0_px = box.y;
  w.width_px = box.width;
  w.height_px = box.height;
  const size_t n = static_cast<size_t>(box.width) * box.height;
  w.value_e.resize(n);
  w.valid.resize(n);
  w.saturated.resize(n);
  w.background_variance_e2 = noise_e * noise_e;
  for (int r = 0; r < box.height; ++r) {
    for (int c = 0; c < box.width; ++c) {
      const int x = box.x + c, y = box.y + r;
      const size_t k = static_cast<size_t>(r) * box.width + c;
      const std::uint16_t dn = frame(y, x);
      w.value_e[k] = static_cast<float>((dn - mesh.LevelAt(x, y)) * gain_e_per_dn);
      w.saturated[k] = dn >= saturation_dn ? 1 : 0;
      w.valid[k] = w.saturated[k] ? 0 : 1;
    }
  }
  const PlumeFitResult fit =
      FitPlume(w, detection->pixel.x(), detection->pixel.y(), psf_sigma_px, options.fit);
  // A fit that ran off (a line far longer than the footprint, a centroid
  // far from the footprint's) is not the plume.
  const double shift = std::hypot(fit.u_px - detection->pixel.x(), fit.v_px - detection->pixel.y());
  if (!fit.usable || 4.0 * fit.axis_px.norm() > std::max(box.width, box.height) ||
      shift > options.max_shift_px + fit.axis_px.norm()) {
    return false;
  }
  const bool flux_only = fit.saturated_px == 0 && !options.fit_unsaturated;
  if (flux_only) {
    // The footprint keeps the position; the model's flux is the better one.
    detection->flux_e = fit.flux_e;
    detection->snr = std::min(detection->snr, fit.flux_e / fit.flux_sigma_e);
    return true;
  }
  const double inflation =
      options.chi2_inflation && fit.dof > 0 ? std::max(1.0, fit.chi2 / fit.dof) : 1.0;
  // Floors for what the chi2 does not show: the model error of a saturated
  // fit; the larger one of a fit without a saturated pixel (the plume still
  // in the absorbing air, whose lower part is dimmed, or fading); and the
  // footprint's systematic allowance for a fit whose body term went
  // negative (the line's head and the point traded flux: a shape misfit,
  // seen 0.03-0.3 px off on the fading tail, docs/plume.md).
  double floor = fit.saturated_px > 0 ? options.sigma_floor_px : options.unsaturated_sigma_floor_px;
  if (fit.point_flux_e < -options.max_negative_point_fraction * fit.flux_e) {
    floor = std::max(floor, options.negative_point_sigma_px);
  }
  const double floor2 = floor * floor;
  const Eigen::Vector2d fitted(fit.u_px, fit.v_px);
  detection->pixel_covariance = inflation * fit.covariance_px2 + floor2 * Eigen::Matrix2d::Identity();
  detection->pixel = fitted;
  detection->plume_axis_px = fit.axis_px;
  detection->flux_e = fit.flux_e;
  detection->snr = fit.flux_e / (std::sqrt(inflation) * fit.flux_sigma_e);
  detection->flags |= kFlagPlumeFit;
  return true;
}

PlumeFitResult FitPlume(const PlumeWindow& window, double u0_px, double v0_px, double psf_sigma_px,
                        const PlumeFitOptions& options) {
  PlumeFitResult result;
  const Profile profile = MakeProfile(options);

  // Start: the moments of the box (saturated pixels at their level when
  // censored, else left out as in the fit).
  double s = 0.0, su = 0.0, sv = 0.0;
  for (int r = 0; r < window.height_px; ++r) {
    for (int c = 0; c < window.width_px; ++c) {
      const size_t k = static_cast<size_t>(r) * window.width_px + c;
      const bool saturated = options.censor_saturated && !window.saturated.empty() && window.saturated[k];
      if (!(window.valid[k] || saturated) || !(window.value_e[k] > 0.0f)) continue;
      s += window.value_e[k];
      su += window.value_e[k] * (window.x0_px + c);
      sv += window.value_e[k] * (window.y0_px + r);
    }
  }
  if (!(s > 0.0)) return result;
  const double mu = su / s, mv = sv / s;
  Eigen::Matrix2d m2 = Eigen::Matrix2d::Zero();
  for (int r = 0; r < window.height_px; ++r) {
    for (int c = 0; c < window.width_px; ++c) {
      const size_t k = static_cast<size_t>(r) * window.width_px + c;
      const bool saturated = options.censor_saturated && !window.saturated.empty() && window.saturated[k];
      if (!(window.valid[k] || saturated) || !(window.value_e[k] > 0.0f)) continue;
      const Eigen::Vector2d e(window.x0_px + c - mu, window.y0_px + r - mv);
      m2 += window.value_e[k] * e * e.transpose();
    }
  }
  m2 /= s;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(m2);
  const Eigen::Vector2d major = eig.eigenvectors().col(1);
  double skew = 0.0;
  for (int r = 0; r < window.height_px; ++r) {
    for (int c = 0; c < window.width_px; ++c) {
      const size_t k = static_cast<size_t>(r) * window.width_px + c;
      const bool saturated = options.censor_saturated && !window.saturated.empty() && window.saturated[k];
      if (!(window.valid[k] || saturated) || !(window.value_e[k] > 0.0f)) continue;
      const double t = major.dot(Eigen::Vector2d(window.x0_px + c - mu, window.y0_px + r - mv));
      skew += window.value_e[k] * t * t * t;
    }
  }
  const double excess = std::max(0.0, eig.eigenvalues()(1) - std::max(0.0, eig.eigenvalues()(0)));
  const double length0 = std::min(options.max_axis_px, std::sqrt(excess / profile.variance));
  const double sigma0 = std::max(
      psf_sigma_px, std::sqrt(std::max(0.0, eig.eigenvalues()(0) - kPixelVariancePx2)));

  PlumeFunction function(window, profile, s, options.censor_saturated,
                         options.fit_point ? psf_sigma_px : 0.0);
  if (function.NumPixels() <= kNumParams) return result;
  Solution best;
  const double first_sign = skew >= 0.0 ? 1.0 : -1.0;
  const int starts = length0 > kOneStartAxisPx ? 2 : 1;
  for (int start = 0; start < starts; ++start) {
    const double sign = start == 0 ? first_sign : -first_sign;
    Eigen::Matrix<double, kNumParams, 1> x;
    x << u0_px, v0_px, sign * length0 * major.x(), sign * length0 * major.y(), sigma0, 1.0, 0.0, 0.0;
    // Linear flux of the start shape over the unsaturated pixels.
    const std::vector<double> shape = function.Shapes(x.data());
    double sdm = 0.0, smm = 0.0;
    for (size_t k = 0; k < shape.size(); ++k) {
      if (function.pixels()[k].saturated) continue;
      sdm += shape[k] * function.pixels()[k].value_e;
      smm += shape[k] * shape[k];
    }
    if (smm > 0.0 && sdm > 0.0) x(5) = sdm / smm / s;
    const Solution sol = Solve(&function, x, options);
    result.iterations += sol.iterations;
    if (sol.ok && sol.chi2 < best.chi2) best = sol;
  }
  if (!best.ok) return result;
  // Dead and hot pixels: left out, then the best start refitted.
  if (options.clip_sigma > 0.0) {
    for (int round = 0; round < kClipRounds; ++round) {
      function.SetWeightsFrom(best.x.data(), options.relative_model_error);
      const int dropped = function.DropOutliers(best.x.data(), options.clip_sigma);
      if (dropped == 0 || function.NumPixels() <= kNumParams) break;
      result.outliers_px += dropped;
      const Solution sol = Solve(&function, best.x, options);
      result.iterations += sol.iterations;
      if (!sol.ok) return result;
      best = sol;
    }
  }

  // Covariance from the whitened Jacobian at the solution, with its weights.
  const Eigen::Matrix<double, kNumParams, 1>& x = best.x;
  function.SetWeightsFrom(x.data(), options.relative_model_error);
  const int n = function.NumResiduals();
  Eigen::VectorXd r(n);
  Eigen::MatrixXd j(n, kNumParams);
  if (!function(x.data(), r.data(), j.data())) return result;
  const Eigen::MatrixXd h = j.transpose() * j;
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(h);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return result;
  const Eigen::MatrixXd cov = ldlt.solve(Eigen::MatrixXd::Identity(kNumParams, kNumParams));

  // The intensity centroid of line and point: c - w lbar a, w = P / (F + P),
  // and its Jacobian by the parameters.
  const double lbar = profile.mean;
  const double f = x(5), q = x(7), total = f + q;
  if (!(total > 0.0)) return result;
  const double w = q / total;
  const Eigen::Vector2d a(x(2), x(3));
  Eigen::Matrix<double, 2, kNumParams> g = Eigen::Matrix<double, 2, kNumParams>::Zero();
  g(0, 0) = g(1, 1) = 1.0;
  g(0, 2) = g(1, 3) = -w * lbar;
  g.col(5) = (q / (total * total)) * lbar * a;
  g.col(7) = -(f / (total * total)) * lbar * a;
  result.u_px = x(0) - w * lbar * a.x();
  result.v_px = x(1) - w * lbar * a.y();
  result.axis_px = a;
  result.sigma_px = x(4);
  result.flux_e = total * s;
  result.point_flux_e = q * s;
  Eigen::Matrix<double, 1, kNumParams> gf = Eigen::Matrix<double, 1, kNumParams>::Zero();
  gf(5) = gf(7) = s;
  result.flux_sigma_e = std::sqrt(std::max(0.0, (gf * cov * gf.transpose())(0, 0)));
  result.background_e = x(6);
  result.covariance_px2 = g * cov * g.transpose();
  const Eigen::Matrix2d cov_a = cov.block<2, 2>(2, 2);
  result.axis_chi2 = cov_a.determinant() > 0.0 ? a.dot(cov_a.inverse() * a) : 0.0;
  result.chi2 = r.squaredNorm();
  result.dof = function.NumPixels() - kNumParams;
  result.saturated_px = function.Saturated();
  result.usable = best.converged && result.flux_e > 0.0 && result.covariance_px2.allFinite() &&
                  result.covariance_px2(0, 0) > 0.0 && result.covariance_px2(1, 1) > 0.0 &&
                  x(4) >= options.min_sigma_ratio * psf_sigma_px &&
                  x(4) <= options.max_sigma_ratio * psf_sigma_px &&
                  result.axis_px.norm() <= options.max_axis_px &&
                  result.u_px > window.x0_px - 0.5 &&
                  result.u_px < window.x0_px + window.width_px - 0.5 &&
                  result.v_px > window.y0_px - 0.5 &&
                  result.v_px < window.y0_px + window.height_px - 0.5;
  return result;
}

}  // namespace irtrack::detect
