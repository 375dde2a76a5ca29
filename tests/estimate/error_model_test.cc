// SPDX-License-Identifier: MIT
#include "estimate/error_model.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <random>

namespace irtrack::estimate {
namespace {

// Observations of two cameras, interleaved in the vector and with gaps and
// unequal steps in time, so the whitening must sort and use real lags.
std::vector<Observation> Sequence(int per_camera, double step_s, std::mt19937_64* rng) {
  std::vector<Observation> out;
  std::uniform_real_distribution<double> jitter(0.0, 0.3 * step_s);
  double t[2] = {0.0, 0.043};
  for (int k = 0; k < per_camera; ++k) {
    for (int c = 1; c >= 0; --c) {
      Observation o;
      o.camera_index = c;
      t[c] += step_s + (k % 17 == 5 ? 3 * step_s : 0.0) + jitter(*rng);  // a gap now and then
      o.t_s = t[c];
      out.push_back(o);
    }
  }
  return out;
}

// The model's covariance of the 2N whitened rows, built densely.
Eigen::MatrixXd DenseCovariance(const ErrorModel& model, const std::vector<Observation>& obs) {
  const Eigen::Index n = 2 * static_cast<Eigen::Index>(obs.size());
  Eigen::MatrixXd sigma = Eigen::MatrixXd::Zero(n, n);
  for (size_t i = 0; i < obs.size(); ++i) {
    for (size_t j = 0; j < obs.size(); ++j) {
      if (obs[i].camera_index != obs[j].camera_index) continue;
      for (int a = 0; a < 2; ++a) {
        const AxisErrorModel& m = model.cameras[static_cast<size_t>(obs[i].camera_index)].axis(a);
        sigma(2 * i + a, 2 * j + a) =
            m.correlated_variance * std::exp(-std::abs(obs[i].t_s - obs[j].t_s) / m.correlation_time_s) +
            (i == j ? m.white_variance : 0.0);
      }
    }
  }
  return sigma;
}

TEST(ErrorModel, WhiteModelLeavesRowsAlone) {
  std::mt19937_64 rng(1);
  const std::vector<Observation> obs = Sequence(10, 0.1, &rng);
  Eigen::MatrixXd rows = Eigen::MatrixXd::Random(2 * static_cast<Eigen::Index>(obs.size()), 3);
  const Eigen::MatrixXd before = rows;
  WhitenSequences(ErrorModel{}, obs, rows);
  EXPECT_EQ((rows - before).norm(), 0.0);
}

TEST(ErrorModel, WhiteningIsTheInverseSquareRootOfTheCovariance) {
  std::mt19937_64 rng(2);
  const std::vector<Observation> obs = Sequence(40, 0.1, &rng);
  ErrorModel model;
  // Each camera's axes their own parameters.
  model.cameras = {{{0.8, 0.3, 1.5, 1}, {1.3, 0.05, 6.0, 1}}, {{1.1, 2.0, 0.4, 1}, {0.6, 0.9, 3.0, 1}}};
  const Eigen::MatrixXd sigma = DenseCovariance(model, obs);
  // W Sigma W' = I for the whitening W the filter applies.
  Eigen::MatrixXd w_sigma = sigma;
  WhitenSequences(model, obs, w_sigma);
  Eigen::MatrixXd w_sigma_wt = w_sigma.transpose();
  WhitenSequences(model, obs, w_sigma_wt);
  const Eigen::MatrixXd identity = Eigen::MatrixXd::Identity(sigma.rows(), sigma.cols());
  EXPECT_LT((w_sigma_wt - identity).cwiseAbs().maxCoeff(), 1e-10);
}

TEST(ErrorModel, GeneralizedLeastSquaresNormalMatrixMatchesDenseInverse) {
  // J' Sigma^-1 J through the filter equals the dense computation.
  std::mt19937_64 rng(3);
  const std::vector<Observation> obs = Sequence(30, 0.2, &rng);
  ErrorModel model;
  model.cameras = {{{1.0, 0.5, 2.0, 1}, {0.7, 1.5, 20.0, 1}}, CameraErrorModel::Isotropic({1.0, 0.1, 10.0, 1})};
  const Eigen::MatrixXd j = Eigen::MatrixXd::Random(2 * static_cast<Eigen::Index>(obs.size()), 4);
  Eigen::MatrixXd wj = j;
  WhitenSequences(model, obs, wj);
  const Eigen::MatrixXd dense = j.transpose() * DenseCovariance(model, obs).ldlt().solve(j);
  EXPECT_LT((wj.transpose() * wj - dense).norm() / dense.norm(), 1e-10);
}

// Whitened residuals drawn from the model itself.
std::vector<Eigen::Vector2d> Draw(const std::vector<Observation>& obs, const ErrorModel& truth,
                                  std::mt19937_64* rng) {
  std::normal_distribution<double> n01;
  std::vector<Eigen::Vector2d> z(obs.size());
  Eigen::Vector2d c[2];
  double t_prev[2] = {-1.0, -1.0};
  // obs are in time order within each camera (Sequence appends in time).
  for (size_t i = 0; i < obs.size(); ++i) {
    const int cam = obs[i].camera_index;
    for (int a = 0; a < 2; ++a) {
      const AxisErrorModel& m = truth.cameras[static_cast<size_t>(cam)].axis(a);
      const double rho = std::sqrt(m.correlated_variance);
      if (t_prev[cam] < 0.0) {
        c[cam][a] = rho * n01(*rng);
      } else {
        const double phi = std::exp(-(obs[i].t_s - t_prev[cam]) / m.correlation_time_s);
        c[cam][a] = phi * c[cam][a] + rho * std::sqrt(1 - phi * phi) * n01(*rng);
      }
      z[i][a] = c[cam][a] + std::sqrt(m.white_variance) * n01(*rng);
    }
    t_prev[cam] = obs[i].t_s;
  }
  return z;
}

TEST(ErrorModel, EstimatedFromResidualsRecoversTheProcess) {
  std::mt19937_64 rng(4);
  const std::vector<Observation> obs = Sequence(12000, 0.1, &rng);  // ~25 min at 10 Hz
  ErrorModel truth;
  // Camera 0's axes differ (along: nearly white; across: slow), as the
  // fixed pattern makes them; camera 1's are alike.
  truth.cameras = {{{1.0, 0.2, 2.0, 0}, {0.8, 0.5, 6.0, 0}}, CameraErrorModel::Isotropic({0.9, 0.1, 2.0, 0})};
  ErrorModelOptions options;
  options.max_lag_s = 40.0;
  const ErrorModel fitted = EstimateErrorModel(obs, Draw(obs, truth, &rng), 2, options);
  ASSERT_EQ(fitted.cameras.size(), 2u);
  for (size_t c = 0; c < 2; ++c) {
    for (int a = 0; a < 2; ++a) {
      SCOPED_TRACE(testing::Message() << "camera " << c << " axis " << a);
      const AxisErrorModel& f = fitted.cameras[c].axis(a);
      const AxisErrorModel& t = truth.cameras[c].axis(a);
      EXPECT_NEAR(f.white_variance, t.white_variance, 0.05);
      EXPECT_NEAR(f.correlated_variance, t.correlated_variance, 0.35 * t.correlated_variance);
      EXPECT_NEAR(std::log(f.correlation_time_s), std::log(t.correlation_time_s), std::log(1.5));
      EXPECT_GT(f.pairs, 0);
    }
  }
}

TEST(ErrorModel, WhiteResidualsGiveANegligibleCorrelatedPart) {
  std::mt19937_64 rng(5);
  const std::vector<Observation> obs = Sequence(10000, 0.1, &rng);
  ErrorModel truth;
  truth.cameras = {CameraErrorModel::Isotropic({1.0, 0.0, 1.0, 0}), CameraErrorModel::Isotropic({1.0, 0.0, 1.0, 0})};
  const ErrorModel fitted = EstimateErrorModel(obs, Draw(obs, truth, &rng), 2);
  for (const CameraErrorModel& cm : fitted.cameras) {
    for (int a = 0; a < 2; ++a) {
      EXPECT_LT(cm.axis(a).correlated_variance, 0.01);
      EXPECT_NEAR(cm.axis(a).white_variance, 1.0, 0.05);
    }
  }
}

TEST(ErrorModel, ShortSequencesStayWhite) {
  std::mt19937_64 rng(6);
  const std::vector<Observation> obs = Sequence(8, 0.1, &rng);
  std::vector<Eigen::Vector2d> z(obs.size(), Eigen::Vector2d(0.5, -0.5));
  const ErrorModel fitted = EstimateErrorModel(obs, z, 2);
  for (const CameraErrorModel& cm : fitted.cameras) {
    for (int a = 0; a < 2; ++a) {
      EXPECT_EQ(cm.axis(a).correlated_variance, 0.0);
      EXPECT_EQ(cm.axis(a).pairs, 0);
    }
  }
}

// Normal points keep each camera's time order, the members of each block
// within block_s of its first, and white unit rows white: with rows that
// are constant over each block the normal matrix is unchanged.
TEST(ErrorModel, NormalPointsKeepTheInformationOfSmoothRows) {
  std::mt19937_64 rng(7);
  const std::vector<Observation> obs = Sequence(200, 0.1, &rng);
  const NormalPoints np = MakeNormalPoints(obs, 2.0);
  size_t members = 0;
  std::vector<double> last(2, -1e9);
  for (size_t p = 0; p < np.points.size(); ++p) {
    const int c = np.points[p].camera_index;
    EXPECT_GT(np.points[p].t_s, last[static_cast<size_t>(c)]);
    last[static_cast<size_t>(c)] = np.points[p].t_s;
    const double first = obs[np.members[p].front()].t_s;
    for (const size_t i : np.members[p]) {
      EXPECT_EQ(obs[i].camera_index, c);
      EXPECT_LT(obs[i].t_s - first, 2.0);
    }
    members += np.members[p].size();
  }
  EXPECT_EQ(members, obs.size());
  EXPECT_LT(np.points.size(), obs.size() / 10);
  // Rows that depend on the block only: J' J is kept exactly.
  Eigen::MatrixXd rows(2 * static_cast<Eigen::Index>(obs.size()), 3);
  for (size_t p = 0; p < np.points.size(); ++p) {
    const double t = np.points[p].t_s;
    for (const size_t i : np.members[p]) {
      rows.row(2 * static_cast<Eigen::Index>(i)) << 1.0, t / 100.0, 0.0;
      rows.row(2 * static_cast<Eigen::Index>(i) + 1) << 0.0, 1.0, std::sin(t / 30.0);
    }
  }
  const Eigen::MatrixXd compressed = CompressToNormalPoints(np, rows);
  EXPECT_LT((compressed.transpose() * compressed - rows.transpose() * rows).norm(),
            1e-9 * (rows.transpose() * rows).norm());
}

// The PSF fit's pixel-phase error oscillates once per pixel crossed and
// averages to zero over a crossing. Per frame it looks correlated; for the
// mean of 5 minutes of frames it is not. The model fitted on 2 s normal
// points must predict the variance of the mean that the errors really have
// (here sigma^2 / N: the oscillation cancels over whole periods).
TEST(ErrorModel, NormalPointsDoNotCountAPixelPhaseOscillationAsSlowError) {
  std::mt19937_64 rng(8);
  std::normal_distribution<double> white(0.0, 1.0);
  std::uniform_real_distribution<double> phase(0.0, 2.0 * M_PI);
  std::vector<Observation> obs;
  for (int k = 0; k < 3000; ++k) {
    Observation o;
    o.camera_index = 0;
    o.t_s = 0.1 * k;
    obs.push_back(o);
  }
  // The fit: a bias per axis (what a trajectory absorbs first).
  const Eigen::Index n = 2 * static_cast<Eigen::Index>(obs.size());
  Eigen::MatrixXd j = Eigen::MatrixXd::Zero(n, 2);
  for (Eigen::Index i = 0; i < n; ++i) j(i, i % 2) = 1.0;
  double predicted_per_frame = 0.0, predicted_points = 0.0;
  const int trials = 3;
  for (int trial = 0; trial < trials; ++trial) {
    Eigen::VectorXd r(n);
    const double p0 = phase(rng), p1 = phase(rng);
    for (size_t i = 0; i < obs.size(); ++i) {
      const double t = obs[i].t_s;
      // Period 0.45 s: 1.5 px per 0.67 s crossing, not a multiple of the frame step.
      r[2 * i] = white(rng) + 1.2 * std::sin(2 * M_PI * t / 0.45 + p0);
      r[2 * i + 1] = white(rng) + 1.2 * std::sin(2 * M_PI * t / 0.45 + p1);
    }
    r.array() -= r.mean();
    for (const double block_s : {0.0, 2.0}) {
      ErrorModelOptions options;
      options.normal_point_s = block_s;
      std::vector<Observation> seq = obs;
      Eigen::MatrixXd jr(n, 3);
      jr << j, r;
      NormalPoints np;
      if (block_s > 0.0) {
        np = MakeNormalPoints(obs, block_s);
        seq = np.points;
        jr = CompressToNormalPoints(np, jr);
      }
      std::vector<Eigen::Vector2d> z(seq.size());
      for (size_t i = 0; i < seq.size(); ++i) z[i] = jr.col(2).segment<2>(2 * static_cast<Eigen::Index>(i));
      ErrorModel model = RefineErrorModelReml(seq, jr.leftCols(2), jr.col(2), Eigen::MatrixXd(0, 3),
                                              EstimateErrorModel(seq, z, 1, options), options);
      model.normal_point_s = block_s;
      const Eigen::MatrixXd w = ApplyErrorModel(model, obs, j);
      const double var_bias = (w.transpose() * w).inverse()(0, 0);
      (block_s > 0.0 ? predicted_points : predicted_per_frame) += var_bias / trials;
    }
  }
  // The truth: the mean's variance is that of the white part, 1 / N.
  const double truth = 1.0 / static_cast<double>(obs.size());
  std::printf("variance of the mean / truth: model per frame %.2f, on 2 s normal points %.2f\n",
              predicted_per_frame / truth, predicted_points / truth);
  EXPECT_GT(predicted_points / truth, 0.75);
  EXPECT_LT(predicted_points / truth, 1.3);
  // Per frame, one time constant takes the oscillation for slow error (the
  // 1.7x seen on paper.yaml's real centroids).
  EXPECT_GT(predicted_per_frame / truth, 1.3);
}

// The normal-point length: the default over a long window, shorter over a
// short one (about min_normal_points per camera), not pulled down by a
// camera too short to be fitted per axis, never below the frame step.
TEST(ErrorModel, NormalPointLengthFollowsTheWindow) {
  auto frames = [](int camera, double t0, int count, double step) {
    std::vector<Observation> out;
    for (int k = 0; k < count; ++k) {
      Observation o;
      o.camera_index = camera;
      o.t_s = t0 + step * k;
      out.push_back(o);
    }
    return out;
  };
  ErrorModelOptions options;  // 10 s, 50 points
  std::vector<Observation> obs = frames(0, 0.0, 6000, 0.1);
  const std::vector<Observation> other = frames(1, 0.05, 6000, 0.1);
  obs.insert(obs.end(), other.begin(), other.end());
  EXPECT_DOUBLE_EQ(NormalPointLength(obs, options), 10.0);
  // A third camera that saw the target for 2 s.
  const std::vector<Observation> brief = frames(2, 100.0, 20, 0.1);
  obs.insert(obs.end(), brief.begin(), brief.end());
  EXPECT_DOUBLE_EQ(NormalPointLength(obs, options), 10.0);
  // 60 s of frames: 1.2 s points.
  const std::vector<Observation> minute = frames(0, 0.0, 601, 0.1);
  EXPECT_NEAR(NormalPointLength(minute, options), 1.2, 1e-12);
  // Sparse frames: the blocks are at least one frame step.
  options.min_normal_points = 20;
  const std::vector<Observation> sparse = frames(0, 0.0, 25, 2.0);
  EXPECT_NEAR(NormalPointLength(sparse, options), 2.4, 1e-12);
  options.min_normal_points = 50;
  EXPECT_DOUBLE_EQ(NormalPointLength(sparse, options), 10.0);  // too few to shorten for
  options.normal_point_s = 0.0;
  EXPECT_EQ(NormalPointLength(minute, options), 0.0);
}

}  // namespace
}  // namespace irtrack::estimate
