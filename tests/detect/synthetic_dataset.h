// SPDX-License-Identifier: MIT
// A small dataset in the renderer's layout (cameras.yaml, <camera>/frames/,
// <camera>/truth.csv) drawn with the synthetic frames of synthetic_frame.h:
// a point target moving in a straight line whose flux drops by
// `burnout_drop` at frame `burnout_frame` (phase boost before, midcourse
// after), and one hot pixel. The camera looks from GEO away from the Earth,
// unless limb_u_px puts the Earth's limb (in the pose only: the frames do
// not draw the Earth) along that column.
#pragma once

#include <filesystem>
#include <limits>
#include <string>
#include <vector>

namespace irtrack::detect::testing {

struct SyntheticCamera {
  std::string id = "cam";
  bool fits = false;           // FITS (with T_S) instead of PNG
  double first_frame_s = 0.0;  // [s]
  double u0_px = 40.3, v0_px = 50.7;           // target at t = first_frame_s
  double du_px_s = 2.0, dv_px_s = 1.0;         // [px/s]
};

struct SyntheticDatasetSpec {
  int width_px = 160;
  int height_px = 120;
  double frame_rate_hz = 10.0;
  int frames = 80;
  int burnout_frame = 40;
  double boost_flux_e = 2e5;
  double burnout_drop = 20.0;  // flux ratio before / after
  double psf_sigma_px = 1.0;
  std::vector<SyntheticCamera> cameras = {SyntheticCamera{}};
  std::vector<int> skip_frames;  // frames not written (missing)
  // The pose tilted so that the limb of the WGS84 equator runs down this
  // column, the Earth to its left; NaN: no Earth in the field.
  double limb_u_px = std::numeric_limits<double>::quiet_NaN();
  unsigned seed = 1;
};

// Writes the dataset under `dir` (which must exist).
void WriteSyntheticDataset(const std::filesystem::path& dir, const SyntheticDatasetSpec& spec);

}  // namespace irtrack::detect::testing
