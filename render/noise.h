// SPDX-License-Identifier: MIT
// Sensor noise and quantization, in bulk, one image row at a time.
//
// Model of one pixel with mean m [e-] (photo-electrons + dark current):
//   shot noise:   N ~ Poisson(m), drawn as m + sqrt(m) z (Gaussian, z ~ N(0,1))
//                 when m >= gaussian_min_e, where the Poisson skewness
//                 1/sqrt(m) <= 0.03 is invisible under read noise; exactly
//                 (inversion for m < 10, Hormann's PTRS transformed
//                 rejection above) below it;
//   read noise:   + sigma_r z' (Gaussian); on the Gaussian path shot and
//                 read noise are one normal of variance m + sigma_r^2;
//   saturation:   the electrons are clipped to [.., full well] (on the
//                 Gaussian path after the read noise is added: read noise
//                 on a saturated pixel is lost, a 1e-4 effect);
//   ADC:          DN = round(e / gain + bias + offset), clipped to
//                 [0, 2^bits - 1] (offset = the fixed-pattern offset map).
// The flat-field variance is then (m + sigma_r^2) / gain^2 + 1/12 DN^2 (the
// last term: uniform rounding error, exact when the noise spans several DN).
//
// Normals come from Philox (render/counter_rng.h) through Box-Muller (24-bit
// uniforms: |z| <= 5.77, the tail beyond holds 8e-9 of a normal) with
// branch-free float approximations of log (atanh series; absolute error
// < 4e-6, float rounding of e ln2) and of sin/cos (Taylor to degree 11 on
// [-pi/4, pi/4]; < 3e-7), written as plain loops that compilers vectorize
// (core/vector_clones.h); the Philox words come from AVX-512 or AVX2
// intrinsics when the CPU has them (integer arithmetic: the same words).
// No libm call but sqrt, so the same bytes come out on every instruction
// set (tested: render/same_bytes_on_every_isa).
// Normals of a row: the row is split into nb = ceil(width/4) blocks; block
// b uses counter index first_block + b and yields 4 normals, stored at
// z[b], z[nb + b], z[2 nb + b], z[3 nb + b], i.e. pixel x of the row takes
// slot x / nb of block x % nb.
#pragma once

#include <cstdint>

#include "render/counter_rng.h"

namespace irtrack::render {

// Standard normals for 4 * nb pixels (layout above).
void RowNormals(PhiloxKey key, std::uint32_t first_block, long long frame, int nb, float* z);

// The normal that RowNormals gives pixel x of a row whose blocks start at
// first_block (scalar, for single pixels and tests).
float PixelNormal(PhiloxKey key, std::uint32_t first_block, long long frame, int nb, int x);

struct SensorChain {
  float inv_gain_dn_per_e = 1.0f;  // [DN/e-]
  float bias_dn = 0.0f;            // [DN]
  float read_noise_e = 0.0f;       // [e-]
  float full_well_e = 0.0f;        // [e-]
  float adc_max_dn = 0.0f;         // [DN] 2^bits - 1
  float gaussian_min_e = 1000.0f;  // [e-] exact Poisson below
  bool noise = true;               // false: e = m (no shot or read noise)
};

// Quantizes one row: mean_e, z (normals, one per pixel) and the fixed
// offsets offset_step_dn * offset_q [DN] in, counts out. Pixels whose mean
// is below gaussian_min_e are returned through `low_count` (their values are
// provisional; FixLowSignalPixels redoes them exactly).
void QuantizeRow(const SensorChain& chain, const float* mean_e, const float* z,
                 const std::int16_t* offset_q, float offset_step_dn, int n, std::uint16_t* out,
                 int* low_count);

// Redoes the pixels of a row with mean < gaussian_min_e: Poisson shot noise
// drawn exactly (key = the camera's kPoisson key, counter index
// first_pixel + x), then the same read noise z, saturation and ADC.
void FixLowSignalPixels(const SensorChain& chain, PhiloxKey poisson_key, std::uint32_t first_pixel,
                        long long frame, const float* mean_e, const float* z,
                        const std::int16_t* offset_q, float offset_step_dn, int n,
                        std::uint16_t* out);

// One exact Poisson(mean) draw from the counter-based stream (mean >= 0).
std::uint32_t PoissonDraw(double mean, PhiloxKey key, std::uint32_t index, long long frame);

// Branch-free float helpers (exposed for tests).
float FastLog(float x);                          // natural log, x > 0 finite
void FastSinCosTurns(float turns, float* sin_out, float* cos_out);  // angle = 2 pi turns, turns in [0, 1)

}  // namespace irtrack::render
