// SPDX-License-Identifier: MIT
// Smooth background clutter: a seeded, band-limited random field.
//
// Model: unit normal values g(i, j) on an unbounded square grid of node
// spacing s [px] (one counter-based draw per node, so the field exists
// everywhere without being stored), interpolated with the Catmull-Rom cubic
// (bicubic convolution, a = -1/2) and scaled so that its spatially averaged
// variance is 1. The field is band-limited to wavelengths >~ 2 s and C1.
// It drifts: the value at pixel (u, v) and time t [s] is the static field
// at (u - d_u t, v - d_v t) / s, d the drift [px/s] (clouds moving over a
// scene that is fixed in the image of a camera fixed in ECEF).
// The background at a pixel is B (1 + a c(u, v, t)), a = clutter_rms_fraction,
// clipped at 0. Each camera has its own field (keyed by seed and camera id):
// the two views are not correlated, a simplification.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "render/counter_rng.h"

namespace irtrack::render {

// The field as evaluated for one frame: the grid columns and rows the
// sensor needs, already interpolated along rows.
class ClutterFrame {
 public:
  int width() const { return width_; }
  // The four interpolated grid rows and their weights for pixel row y.
  const float* GridRow(int y, int k) const { return rows_[row_node_[y] + k].data(); }
  const std::array<float, 4>& Weights(int y) const { return row_weight_[y]; }

 private:
  friend class ClutterField;
  int width_ = 0;
  std::vector<std::vector<float>> rows_;        // per grid row: values at every pixel column
  std::vector<int> row_node_;                   // per pixel row: first of its 4 grid rows
  std::vector<std::array<float, 4>> row_weight_;  // per pixel row: Catmull-Rom weights
};

class ClutterField {
 public:
  ClutterField() = default;
  ClutterField(PhiloxKey key, double scale_px, std::array<double, 2> drift_px_per_s);

  // Unit-variance field value at pixel (u, v) and time t (scalar evaluation).
  double At(double u_px, double v_px, double t_s) const;
  // The field for a whole width x height frame at time t.
  ClutterFrame Prepare(double t_s, int width_px, int height_px) const;

 private:
  double Node(long long i, long long j) const;
  PhiloxKey key_;
  double scale_px_ = 1.0;                           // [px]
  std::array<double, 2> drift_px_per_s_ = {0.0, 0.0};  // [px/s]
  double normalization_ = 1.0;  // 1 / sqrt(average variance of the interpolated unit-node field)
};

// The mean electrons of one row before the target and defects:
//   mean[x] = g(x) * sky_e * max(0, 1 + a c(x, y)) + dark   for x in [begin, end)
//   mean[x] = dark                                          elsewhere (space)
// with c from `clutter` (nullptr: no clutter), a = rms_fraction and the
// fixed-pattern gain g(x) = 1 + gain_step * gain_q[x] (render/fixed_pattern.h).
void BackgroundRow(const ClutterFrame* clutter, int y, float rms_fraction, float sky_e,
                   const std::int16_t* gain_q, float gain_step, float dark, int begin, int end,
                   int width, float* mean);

// Catmull-Rom weights of the nodes -1, 0, 1, 2 at fraction f in [0, 1).
std::array<double, 4> CatmullRomWeights(double f);

}  // namespace irtrack::render
