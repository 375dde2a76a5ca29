// SPDX-License-Identifier: MIT
#include "render/fixed_pattern.h"

#include <algorithm>
#include <cmath>
#include <unordered_set>

#include "render/counter_rng.h"
#include "render/noise.h"

namespace irtrack::render {

namespace {

// The clipping of the stored normals [sigma] and the int16 range.
constexpr double kClipSigmas = 6.0;
constexpr double kMaxStep = 32767.0;

// Fills `map` with round(N(0, 1) / step_sigma), step_sigma = 6 / 32767,
// clipped to [min_q, 32767]; one RowNormals row per image row. Returns the
// step in units of the rms.
void NormalMap(PhiloxKey key, double min_q, cv::Mat_<std::int16_t>* map) {
  const int width = map->cols;
  const int nb = (width + 3) / 4;
  const double inv_step = kMaxStep / kClipSigmas;
  std::vector<float> z(4 * static_cast<size_t>(nb));
  for (int y = 0; y < map->rows; ++y) {
    RowNormals(key, static_cast<std::uint32_t>(y * nb), 0, nb, z.data());
    std::int16_t* row = (*map)[y];
    for (int x = 0; x < width; ++x) {
      const double q = std::clamp(std::round(z[x] * inv_step), min_q, kMaxStep);
      row[x] = static_cast<std::int16_t>(q);
    }
  }
}

cv::Mat1f Expand(const cv::Mat_<std::int16_t>& q, float step, float add) {
  cv::Mat1f out(q.size());
  for (int y = 0; y < q.rows; ++y) {
    for (int x = 0; x < q.cols; ++x) out(y, x) = add + step * static_cast<float>(q(y, x));
  }
  return out;
}

}  // namespace

cv::Mat1f FixedPattern::OffsetMap() const { return Expand(offset_q, offset_step_dn, 0.0f); }
cv::Mat1f FixedPattern::GainMap() const { return Expand(gain_q, gain_step, 1.0f); }

FixedPattern MakeFixedPattern(const DetectorConfig& d, std::uint64_t seed,
                              const std::string& camera_id, int width_px, int height_px) {
  FixedPattern fp;
  fp.offset_q.create(height_px, width_px);
  fp.gain_q.create(height_px, width_px);
  fp.offset_q.setTo(0);
  fp.gain_q.setTo(0);
  if (d.offset_rms_dn > 0.0) {
    fp.offset_step_dn = static_cast<float>(d.offset_rms_dn * kClipSigmas / kMaxStep);
    NormalMap(KeyFor(seed, camera_id, Stream::kFixedOffset), -kMaxStep, &fp.offset_q);
  }
  if (d.prnu_rms > 0.0) {
    fp.gain_step = static_cast<float>(d.prnu_rms * kClipSigmas / kMaxStep);
    // gain >= 0: q >= -1 / step (only reachable for prnu_rms > 1/6).
    const double min_q = std::max(-kMaxStep, std::ceil(-1.0 / fp.gain_step));
    NormalMap(KeyFor(seed, camera_id, Stream::kFixedGain), min_q, &fp.gain_q);
  }

  const PhiloxKey key = KeyFor(seed, camera_id, Stream::kDefects);
  const std::uint64_t pixels = static_cast<std::uint64_t>(width_px) * height_px;
  const long long wanted = d.hot_pixels + d.dead_pixels;
  std::unordered_set<std::uint64_t> taken;
  const float hot_e = static_cast<float>(d.hot_pixel_dark_current_e_per_s * d.integration_time_s);
  for (std::uint32_t k = 0; static_cast<long long>(fp.defects.size()) < wanted; ++k) {
    const PhiloxBlock w = Philox4x32(FrameCounter(k, 0), key);
    const std::uint64_t index = ((static_cast<std::uint64_t>(w[0]) << 32) | w[1]) % pixels;
    if (!taken.insert(index).second) continue;
    Defect defect;
    defect.x = static_cast<int>(index % static_cast<std::uint64_t>(width_px));
    defect.y = static_cast<int>(index / static_cast<std::uint64_t>(width_px));
    defect.dead = static_cast<long long>(fp.defects.size()) >= d.hot_pixels;
    defect.extra_e = defect.dead ? 0.0f : hot_e;
    fp.defects.push_back(defect);
  }
  std::sort(fp.defects.begin(), fp.defects.end(),
            [](const Defect& a, const Defect& b) { return a.y != b.y ? a.y < b.y : a.x < b.x; });
  fp.row_begin.assign(static_cast<size_t>(height_px) + 1, 0);
  for (const Defect& defect : fp.defects) ++fp.row_begin[static_cast<size_t>(defect.y) + 1];
  for (int y = 0; y < height_px; ++y) fp.row_begin[y + 1] += fp.row_begin[y];
  return fp;
}

}  // namespace irtrack::render
