// SPDX-License-Identifier: MIT
#include "tests/detect/synthetic_dataset.h"

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>

#include "core/csv.h"
#include "core/wgs84.h"
#include "detect/cramer_rao.h"
#include "detect/frame_io.h"
#include "tests/detect/synthetic_frame.h"

namespace irtrack::detect::testing {

namespace fs = std::filesystem;

void WriteSyntheticDataset(const fs::path& dir, const SyntheticDatasetSpec& spec) {
  SyntheticFrameSpec frame_spec;
  frame_spec.width_px = spec.width_px;
  frame_spec.height_px = spec.height_px;
  frame_spec.psf_sigma_px = spec.psf_sigma_px;
  frame_spec.adc_bits = 14;
  frame_spec.full_well_e = 60000.0;
  frame_spec.hot_pixels = {{20, 100, 3000.0}};
  std::ofstream yaml(dir / "cameras.yaml");
  yaml << "schema_version: 1\ncameras:\n";
  for (const SyntheticCamera& cam : spec.cameras) {
    constexpr double kFocalPx = 36000.0;
    constexpr double kGeoRadiusM = 42164000.0;
    const double cx = (spec.width_px - 1) / 2.0;
    std::string rotation = "[[0, 1, 0], [0, 0, 1], [1, 0, 0]]";
    if (std::isfinite(spec.limb_u_px)) {
      // Boresight tilted from nadir (-x) towards +y by theta, image right
      // the direction of growing tilt: column u looks theta + (u - cx) / f
      // off nadir, and the limb is where that equals asin(a / r).
      const double theta = std::asin(kWgs84A / kGeoRadiusM) - (spec.limb_u_px - cx) / kFocalPx;
      char buffer[256];
      std::snprintf(buffer, sizeof(buffer), "[[%.17g, %.17g, 0], [0, 0, -1], [%.17g, %.17g, 0]]",
                    std::sin(theta), std::cos(theta), -std::cos(theta), std::sin(theta));
      rotation = buffer;
    }
    yaml << "  - id: " << cam.id << "\n"
         << "    position_ecef_m: [" << kGeoRadiusM << ", 0.0, 0.0]\n"
         << "    cam_from_ecef: " << rotation << "\n"
         << "    fx_px: " << kFocalPx << "\n    fy_px: " << kFocalPx << "\n"
         << "    cx_px: " << cx << "\n    cy_px: " << (spec.height_px - 1) / 2.0 << "\n"
         << "    width_px: " << spec.width_px << "\n    height_px: " << spec.height_px << "\n"
         << "    frame_rate_hz: " << spec.frame_rate_hz << "\n"
         << "    first_frame_s: " << cam.first_frame_s << "\n"
         << "    num_frames: " << spec.frames << "\n"
         << "    sensor:\n"
         << "      psf_sigma_px: " << spec.psf_sigma_px << "\n"
         << "      gain_e_per_dn: " << frame_spec.gain_e_per_dn << "\n"
         << "      read_noise_e: " << frame_spec.read_noise_e << "\n"
         << "      bias_dn: " << frame_spec.bias_dn << "\n"
         << "      adc_bits: " << frame_spec.adc_bits << "\n"
         << "      full_well_e: " << frame_spec.full_well_e << "\n"
         << "      integration_time_s: 0.05\n";
  }
  yaml.close();
  std::mt19937_64 rng(spec.seed);
  for (const SyntheticCamera& cam : spec.cameras) {
    const fs::path frames_dir = dir / cam.id / "frames";
    fs::create_directories(frames_dir);
    CsvWriter truth({"frame", "t_s", "u_px", "v_px", "centroid_u_px", "centroid_v_px", "signal_e",
                     "background_e", "peak_snr", "in_fov", "visible", "phase"});
    for (int f = 0; f < spec.frames; ++f) {
      const double dt = f / spec.frame_rate_hz;
      const double t = cam.first_frame_s + dt;
      const double u = cam.u0_px + cam.du_px_s * dt, v = cam.v0_px + cam.dv_px_s * dt;
      const bool boost = f < spec.burnout_frame;
      const double flux = boost ? spec.boost_flux_e : spec.boost_flux_e / spec.burnout_drop;
      frame_spec.sources = {{u, v, flux}};
      const cv::Mat1w image = RenderSyntheticFrame(frame_spec, rng);
      const double snr = PointSourceCramerRao(u, v, NoiseModelOf(frame_spec, flux)).snr;
      truth.Add(static_cast<long long>(f)).Add(t).Add(u).Add(v).Add(u).Add(v).Add(flux)
          .Add(frame_spec.background_e).Add(snr).Add(1LL).Add(1LL)
          .Add(boost ? "boost" : "midcourse");
      truth.EndRow();
      if (std::find(spec.skip_frames.begin(), spec.skip_frames.end(), f) != spec.skip_frames.end()) {
        continue;
      }
      char name[32];
      std::snprintf(name, sizeof(name), "%06d", f);
      if (cam.fits) {
        WriteFits16(frames_dir / (std::string(name) + ".fits"), image, t, cam.id, f);
      } else {
        cv::imwrite((frames_dir / (std::string(name) + ".png")).string(), image);
      }
    }
    std::ofstream(dir / cam.id / "truth.csv") << truth.text();
  }
}

}  // namespace irtrack::detect::testing
