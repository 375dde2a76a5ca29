// SPDX-License-Identifier: MIT
#include "render/clutter.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/vector_clones.h"

namespace irtrack::render {

namespace {

// Samples per node interval for the variance normalisation (the integrand
// is a degree-6 polynomial in f: the midpoint rule with 64 samples is exact
// to 1e-6).
constexpr int kNormalizationSamples = 64;

float NodeNormal(PhiloxKey key, long long i, long long j) {
  const PhiloxBlock w = Philox4x32(FrameCounter(static_cast<std::uint32_t>(i), j), key);
  // Box-Muller in double (a few hundred nodes per frame).
  const double u1 = UniformOpenDouble(w[0], w[1]);
  const double u2 = UniformOpenDouble(w[2], w[3]);
  return static_cast<float>(std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2));
}

IRTRACK_VECTOR_CLONES
void BackgroundKernel(const float* __restrict r0, const float* __restrict r1,
                      const float* __restrict r2, const float* __restrict r3, float w0, float w1,
                      float w2, float w3, float sky_e, const std::int16_t* __restrict gain_q,
                      float gain_step, float dark, int n, float* __restrict mean) {
  for (int x = 0; x < n; ++x) {
    const float c = w0 * r0[x] + w1 * r1[x] + w2 * r2[x] + w3 * r3[x];
    const float gain = 1.0f + gain_step * static_cast<float>(gain_q[x]);
    mean[x] = gain * (sky_e * std::max(0.0f, 1.0f + c)) + dark;
  }
}

IRTRACK_VECTOR_CLONES
void FlatKernel(float sky_e, const std::int16_t* __restrict gain_q, float gain_step, float dark, int n,
                float* __restrict mean) {
  for (int x = 0; x < n; ++x) {
    const float gain = 1.0f + gain_step * static_cast<float>(gain_q[x]);
    mean[x] = gain * sky_e + dark;
  }
}

}  // namespace

void BackgroundRow(const ClutterFrame* clutter, int y, float rms_fraction, float sky_e,
                   const std::int16_t* gain_q, float gain_step, float dark, int begin, int end,
                   int width, float* mean) {
  std::fill(mean, mean + std::min(begin, width), dark);
  if (end > begin) {
    if (clutter != nullptr) {
      const std::array<float, 4>& w = clutter->Weights(y);
      BackgroundKernel(clutter->GridRow(y, 0) + begin, clutter->GridRow(y, 1) + begin,
                       clutter->GridRow(y, 2) + begin, clutter->GridRow(y, 3) + begin,
                       w[0] * rms_fraction, w[1] * rms_fraction, w[2] * rms_fraction,
                       w[3] * rms_fraction, sky_e, gain_q + begin, gain_step, dark, end - begin,
                       mean + begin);
    } else {
      FlatKernel(sky_e, gain_q + begin, gain_step, dark, end - begin, mean + begin);
    }
  }
  std::fill(mean + std::max(end, 0), mean + width, dark);
}

std::array<double, 4> CatmullRomWeights(double f) {
  const double f2 = f * f;
  const double f3 = f2 * f;
  return {-0.5 * f3 + f2 - 0.5 * f, 1.5 * f3 - 2.5 * f2 + 1.0, -1.5 * f3 + 2.0 * f2 + 0.5 * f,
          0.5 * f3 - 0.5 * f2};
}

ClutterField::ClutterField(PhiloxKey key, double scale_px, std::array<double, 2> drift_px_per_s)
    : key_(key), scale_px_(scale_px), drift_px_per_s_(drift_px_per_s) {
  // Average over f of sum_k w_k(f)^2 (1-D); the 2-D variance is its square.
  double mean_square = 0.0;
  for (int i = 0; i < kNormalizationSamples; ++i) {
    const auto w = CatmullRomWeights((i + 0.5) / kNormalizationSamples);
    mean_square += w[0] * w[0] + w[1] * w[1] + w[2] * w[2] + w[3] * w[3];
  }
  mean_square /= kNormalizationSamples;
  normalization_ = 1.0 / mean_square;  // 1 / sqrt(mean_square^2)
}

double ClutterField::Node(long long i, long long j) const { return NodeNormal(key_, i, j); }

double ClutterField::At(double u_px, double v_px, double t_s) const {
  const double gx = (u_px - drift_px_per_s_[0] * t_s) / scale_px_;
  const double gy = (v_px - drift_px_per_s_[1] * t_s) / scale_px_;
  const double ix = std::floor(gx), iy = std::floor(gy);
  const auto wx = CatmullRomWeights(gx - ix);
  const auto wy = CatmullRomWeights(gy - iy);
  double sum = 0.0;
  for (int m = 0; m < 4; ++m) {
    double row = 0.0;
    for (int k = 0; k < 4; ++k) {
      row += wx[k] * Node(static_cast<long long>(ix) + k - 1, static_cast<long long>(iy) + m - 1);
    }
    sum += wy[m] * row;
  }
  return sum * normalization_;
}

ClutterFrame ClutterField::Prepare(double t_s, int width_px, int height_px) const {
  ClutterFrame frame;
  frame.width_ = width_px;
  const double off_x = drift_px_per_s_[0] * t_s;
  const double off_y = drift_px_per_s_[1] * t_s;
  // Columns: first grid node and weights of every pixel column.
  std::vector<long long> col_node(width_px);
  std::vector<std::array<double, 4>> col_weight(width_px);
  long long node_col_min = 0, node_col_max = 0;
  for (int x = 0; x < width_px; ++x) {
    const double g = (x - off_x) / scale_px_;
    const double i = std::floor(g);
    col_node[x] = static_cast<long long>(i) - 1;
    col_weight[x] = CatmullRomWeights(g - i);
    if (x == 0) node_col_min = col_node[x];
    node_col_max = col_node[x] + 3;
  }
  long long node_row_min = 0, node_row_max = 0;
  frame.row_node_.resize(height_px);
  frame.row_weight_.resize(height_px);
  for (int y = 0; y < height_px; ++y) {
    const double g = (y - off_y) / scale_px_;
    const double j = std::floor(g);
    const long long first = static_cast<long long>(j) - 1;
    if (y == 0) node_row_min = first;
    node_row_max = first + 3;
    const auto w = CatmullRomWeights(g - j);
    // The row weights carry the variance normalisation of the 2-D field.
    frame.row_weight_[y] = {static_cast<float>(w[0] * normalization_),
                            static_cast<float>(w[1] * normalization_),
                            static_cast<float>(w[2] * normalization_),
                            static_cast<float>(w[3] * normalization_)};
    frame.row_node_[y] = static_cast<int>(first - node_row_min);
  }
  const long long n_cols = node_col_max - node_col_min + 1;
  std::vector<double> nodes(static_cast<size_t>(n_cols));
  frame.rows_.resize(static_cast<size_t>(node_row_max - node_row_min + 1));
  for (long long j = node_row_min; j <= node_row_max; ++j) {
    for (long long i = 0; i < n_cols; ++i) nodes[i] = Node(node_col_min + i, j);
    std::vector<float>& row = frame.rows_[static_cast<size_t>(j - node_row_min)];
    row.resize(width_px);
    for (int x = 0; x < width_px; ++x) {
      const double* g = &nodes[static_cast<size_t>(col_node[x] - node_col_min)];
      const auto& w = col_weight[x];
      row[x] = static_cast<float>(w[0] * g[0] + w[1] * g[1] + w[2] * g[2] + w[3] * g[3]);
    }
  }
  return frame;
}

}  // namespace irtrack::render
