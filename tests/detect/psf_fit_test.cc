// SPDX-License-Identifier: MIT
#include "detect/psf_fit.h"

#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include <random>

#include "detect/psf_model.h"

namespace irtrack::detect {
namespace {

PsfWindow MakeWindow(double u, double v, double flux, double sigma, double background) {
  PsfWindow w;
  w.x0_px = 10;
  w.y0_px = 20;
  w.width_px = 9;
  w.height_px = 9;
  w.background_variance_e2 = 100.0;
  for (int r = 0; r < w.height_px; ++r) {
    for (int c = 0; c < w.width_px; ++c) {
      const double m = flux * IntegratedGaussian1D(w.x0_px + c, u, sigma).value *
                           IntegratedGaussian1D(w.y0_px + r, v, sigma).value +
                       background;
      w.value_e.push_back(static_cast<float>(m));
      w.valid.push_back(1);
    }
  }
  return w;
}

TEST(IntegratedGaussian1D, SumsToOneAndDerivativesMatchDifferences) {
  for (const double sigma : {0.3, 0.5, 1.0, 1.5, 3.0}) {
    for (const double u : {-0.5, -0.2, 0.0, 0.31, 0.5}) {
      double sum = 0.0;
      for (int x = -30; x <= 30; ++x) {
        const PixelFraction f = IntegratedGaussian1D(x, u, sigma);
        sum += f.value;
        // Central differences, step 1e-6: truncation ~1e-12, rounding ~1e-10.
        const double h = 1e-6;
        const double du = (IntegratedGaussian1D(x, u + h, sigma).value -
                           IntegratedGaussian1D(x, u - h, sigma).value) / (2 * h);
        const double ds = (IntegratedGaussian1D(x, u, sigma + h).value -
                           IntegratedGaussian1D(x, u, sigma - h).value) / (2 * h);
        EXPECT_NEAR(f.d_center, du, 1e-8);
        EXPECT_NEAR(f.d_sigma, ds, 1e-8);
      }
      EXPECT_NEAR(sum, 1.0, 1e-12);
    }
  }
}

// The run shares the edges of adjacent pixels: the same doubles, to the bit.
TEST(IntegratedGaussianRun, EqualsThePixelByPixelFractions) {
  for (const double sigma : {0.3, 0.7, 1.5}) {
    for (const double u : {-3.25, 0.0, 14.37}) {
      PixelFraction run[12];
      IntegratedGaussianRun(-5, 12, u, sigma, run);
      for (int i = 0; i < 12; ++i) {
        const PixelFraction f = IntegratedGaussian1D(-5 + i, u, sigma);
        EXPECT_EQ(run[i].value, f.value) << i;
        EXPECT_EQ(run[i].d_center, f.d_center) << i;
        EXPECT_EQ(run[i].d_sigma, f.d_sigma) << i;
      }
    }
  }
}

// The analytic Jacobian of the cost against numeric differences, with and
// without a free sigma, at several points.
TEST(PsfWindowCost, JacobianMatchesNumericDifferences) {
  const PsfWindow w = MakeWindow(14.3, 24.6, 5000.0, 1.1, 3.0);
  for (const bool fit_sigma : {false, true}) {
    PsfWindowCost cost(w, 14.0, 24.0, 1.0, fit_sigma);
    for (const auto& p : std::vector<std::array<double, 5>>{
             {0.3, 0.6, 5000.0, 3.0, 1.1}, {-0.4, 0.1, 2000.0, -5.0, 0.7}, {1.2, -0.9, 1e4, 0.0, 1.6}}) {
      double params[5] = {p[0], p[1], p[2], p[3], p[4]};
      cost.SetWeightsFrom(params);
      const double* blocks[] = {params};
      ceres::NumericDiffOptions numeric;
      const std::vector<const ceres::Manifold*>* euclidean = nullptr;
      ceres::GradientChecker checker(&cost, euclidean, numeric);
      ceres::GradientChecker::ProbeResults results;
      checker.Probe(blocks, 1e-6, &results);
      // Compared per column against the column's largest entry: pixels far
      // in the PSF's tail have derivatives of 1e-12 whose numeric
      // differences are all rounding. Central differences reach ~1e-8
      // relative on the large entries.
      const auto& user = results.jacobians[0];
      const auto& numeric_j = results.numeric_jacobians[0];
      for (int c = 0; c < user.cols(); ++c) {
        const double scale = user.col(c).cwiseAbs().maxCoeff();
        EXPECT_LT((user.col(c) - numeric_j.col(c)).cwiseAbs().maxCoeff(), 1e-6 * scale)
            << "column " << c << " fit_sigma " << fit_sigma;
      }
    }
  }
}

TEST(FitPsf, RecoversNoiselessSourceExactly) {
  for (const bool fit_sigma : {false, true}) {
    const PsfWindow w = MakeWindow(14.37, 24.81, 8000.0, 1.2, 2.5);
    PsfFitOptions options;
    options.fit_sigma = fit_sigma;
    const PsfFitResult r = FitPsf(w, 14.0, 25.0, fit_sigma ? 1.0 : 1.2, options);
    ASSERT_TRUE(r.usable);
    EXPECT_NEAR(r.u_px, 14.37, 1e-6);
    EXPECT_NEAR(r.v_px, 24.81, 1e-6);
    EXPECT_NEAR(r.flux_e, 8000.0, 1e-3);
    EXPECT_NEAR(r.background_e, 2.5, 1e-5);
    EXPECT_NEAR(r.sigma_px, 1.2, 1e-6);
    EXPECT_NEAR(r.chi2, 0.0, 1e-6);
  }
}

// A fitted sigma beyond its range ends at the bound: the constrained
// optimum, the same as a fit with sigma fixed there (a source centred in
// the window, so the centre is exact at any sigma; weights without the
// source's shot noise, so the optimum does not depend on the reweighting's
// start).
TEST(FitPsf, SigmaBeyondItsRangeEndsAtTheBound) {
  struct Case {
    double true_sigma, nominal_sigma, bound;
  };
  PsfFitOptions options;
  options.fit_sigma = true;
  for (const Case c : {Case{2.4, 0.5, options.max_sigma_ratio * 0.5},
                       Case{0.35, 2.0, options.min_sigma_ratio * 2.0}}) {
    PsfWindow w = MakeWindow(14.0, 24.0, 8000.0, c.true_sigma, 2.5);
    w.source_variance_per_e = 0.0;
    const PsfFitResult r = FitPsf(w, 14.2, 23.9, c.nominal_sigma, options);
    ASSERT_TRUE(r.usable) << c.true_sigma;
    EXPECT_EQ(r.sigma_px, c.bound);
    EXPECT_NEAR(r.u_px, 14.0, 1e-6);
    EXPECT_NEAR(r.v_px, 24.0, 1e-6);
    PsfFitOptions fixed_options;
    const PsfFitResult fixed = FitPsf(w, 14.2, 23.9, c.bound, fixed_options);
    ASSERT_TRUE(fixed.usable);
    EXPECT_NEAR(r.flux_e, fixed.flux_e, 1e-6 * fixed.flux_e);
    EXPECT_NEAR(r.background_e, fixed.background_e, 1e-6);
    EXPECT_GT(r.chi2, 1.0);  // the model does not fit: the shape is wrong
  }
}

// A window of noise only: whatever the fit does, it ends without a crash,
// and an unusable fit says so.
TEST(FitPsf, NoiseOnlyWindowEndsCleanly) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 10.0);
  for (const bool fit_sigma : {false, true}) {
    for (int trial = 0; trial < 20; ++trial) {
      PsfWindow w = MakeWindow(14.0, 24.0, 0.0, 1.0, 0.0);
      for (float& v : w.value_e) v = static_cast<float>(noise(rng));
      w.background_prior_sigma_e = 1.0;
      PsfFitOptions options;
      options.fit_sigma = fit_sigma;
      const PsfFitResult r = FitPsf(w, 14.0, 24.0, 1.0, options);
      if (r.usable) {
        EXPECT_GT(r.flux_e, 0.0);
        EXPECT_GT(r.u_px, w.x0_px - 0.5);
        EXPECT_LT(r.u_px, w.x0_px + w.width_px - 0.5);
        EXPECT_TRUE(r.covariance_px2.allFinite());
        if (fit_sigma) {
          EXPECT_GE(r.sigma_px, options.min_sigma_ratio * 1.0);
          EXPECT_LE(r.sigma_px, options.max_sigma_ratio * 1.0);
        }
      }
    }
  }
}

TEST(LinearFluxAt, RecoversTheFluxOfANoiselessSourceAtItsPosition) {
  PsfWindow w = MakeWindow(14.37, 24.81, 8000.0, 1.2, 0.0);
  EXPECT_NEAR(LinearFluxAt(w, 14.37, 24.81, 1.2), 8000.0, 1e-3);
  w.valid[static_cast<size_t>(4 * w.width_px + 4)] = 0;  // a pixel left out changes nothing
  EXPECT_NEAR(LinearFluxAt(w, 14.37, 24.81, 1.2), 8000.0, 1e-3);
  EXPECT_LT(LinearFluxAt(w, 16.5, 27.0, 1.2), 8000.0);  // off the source: less
  std::fill(w.valid.begin(), w.valid.end(), 0);
  EXPECT_EQ(LinearFluxAt(w, 14.37, 24.81, 1.2), 0.0);
}

TEST(WindowedCentroid, StartsNearTheSource) {
  const PsfWindow w = MakeWindow(14.37, 24.81, 8000.0, 1.0, 0.0);
  double u = 14.0, v = 25.0;
  ASSERT_TRUE(WindowedCentroid(w, std::sqrt(1.0 + 1.0 / 12.0), &u, &v));
  EXPECT_NEAR(u, 14.37, 0.02);
  EXPECT_NEAR(v, 24.81, 0.02);
  PsfWindow empty = w;
  std::fill(empty.value_e.begin(), empty.value_e.end(), -1.0f);
  EXPECT_FALSE(WindowedCentroid(empty, 1.0, &u, &v));
}

}  // namespace
}  // namespace irtrack::detect
