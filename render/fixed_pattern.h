// SPDX-License-Identifier: MIT
// Fixed-pattern noise of one camera: the maps that are the same in every
// frame of the camera.
//
//   offset_dn(x, y) ~ N(0, offset_rms_dn)        [DN] added before the ADC (DSNU)
//   gain(x, y)      = max(0, 1 + N(0, prnu_rms)) [1]  multiplies the photo-signal (PRNU)
// The two maps are stored as int16 steps of 6 sigma / 32767 (the normal is
// clipped at +-6 sigma, 2e-9 of the pixels, and resolved to 1.8e-4 sigma):
// half the memory of floats, which the renderer streams once per frame.
//   hot pixels:     + hot_pixel_dark_current_e_per_s * t_int electrons (with shot noise)
//   dead pixels:    no photo-signal and no dark current (they read bias +
//                   offset + read noise)
// Drawn from the counter-based streams kFixedOffset, kFixedGain and
// kDefects with frame = 0 (render/counter_rng.h), keyed by the scenario
// seed and the camera id: identical for every frame and every run,
// different between cameras and seeds. Defect positions are distinct
// (hot and dead never share a pixel).
#pragma once

#include <opencv2/core.hpp>
#include <cstdint>
#include <string>
#include <vector>

#include "render/render_config.h"

namespace irtrack::render {

struct Defect {
  int x = 0;              // column
  int y = 0;              // row
  bool dead = false;      // dead (true) or hot (false)
  float extra_e = 0.0f;   // [e-] extra dark electrons per frame (hot)
};

struct FixedPattern {
  cv::Mat_<std::int16_t> offset_q;  // offset_dn = offset_step_dn * offset_q
  float offset_step_dn = 0.0f;      // [DN]
  cv::Mat_<std::int16_t> gain_q;    // gain = 1 + gain_step * gain_q (>= 0)
  float gain_step = 0.0f;           // [1]
  std::vector<Defect> defects;      // sorted by (y, x)
  std::vector<int> row_begin;       // defects of row y: [row_begin[y], row_begin[y + 1])

  float OffsetDn(int x, int y) const { return offset_step_dn * static_cast<float>(offset_q(y, x)); }
  float Gain(int x, int y) const { return 1.0f + gain_step * static_cast<float>(gain_q(y, x)); }
  cv::Mat1f OffsetMap() const;  // [DN] every pixel
  cv::Mat1f GainMap() const;    // [1] every pixel
};

FixedPattern MakeFixedPattern(const DetectorConfig& detector, std::uint64_t seed,
                              const std::string& camera_id, int width_px, int height_px);

}  // namespace irtrack::render
