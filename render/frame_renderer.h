// SPDX-License-Identifier: MIT
// The renderer: one 16-bit frame of one camera at a time, deterministic
// from (scenario seed, camera id, frame index), so frames render in any
// order, on any thread, with the same bytes.
//
// Frame k of a camera is exposed for t_int around its time tag
// t_k = first_frame_s + k / frame_rate_hz (mid-exposure). Its content:
//   target: the exposure is cut into `exposure_samples` equal sub-exposures;
//     at the middle of each, sim::ApparentLineOfSight (light time +
//     aberration) gives the apparent body pixel and the emission time t_e;
//     the signature at t_e (render/radiometry.h) gives the electrons of that
//     sub-exposure. The body (+ reentry heating) is a point; the plume is a
//     line of point sources from the body along the apparent image of the
//     plume axis (-velocity, plume_length_m per e-folding, projected through
//     the same apparent line of sight), weighted by the exponential profile,
//     each an isotropic Gaussian of sigma sqrt(psf^2 + w^2), w the plume
//     width in px (the geometric mean of fx and fy converts metres to px).
//     Every source is integrated exactly over the pixels (render/psf.h); the
//     sum over sub-exposures is the motion smear. With a `render.atmosphere`
//     section each source's electrons are multiplied by the in-band
//     transmission at its own height along the apparent line of sight to the
//     satellite (render/atmosphere_transmission.h): the body's elevation and
//     geodetic up, evaluated once per sub-exposure; a plume sample at l
//     e-folding lengths is l (-plume_length_m v / |v|) . up higher (lower
//     during boost), so the low end of the plume is absorbed more. The target is drawn when
//     its mid-exposure line of sight is in front of the camera, clears the
//     Earth (sim::LineOfSightClearsEarth) and left it after launch; the parts
//     that fall on the sensor are drawn even when the body itself is just
//     outside the field.
//   background: the Earth's radiance where the pixel's line of sight hits
//     the WGS84 ellipsoid (space is black), times (1 + clutter), plus dark
//     current; see render/clutter.h.
//   sensor: fixed patterns (render/fixed_pattern.h), then shot, read noise,
//     saturation and the ADC (render/noise.h).
// Memory: fixed patterns (4 bytes per pixel per camera) and a few rows of
// scratch per call; frames are never stored.
#pragma once

#include <Eigen/Core>
#include <yaml-cpp/yaml.h>

#include <opencv2/core.hpp>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "render/atmosphere_transmission.h"
#include "render/clutter.h"
#include "render/counter_rng.h"
#include "render/fixed_pattern.h"
#include "render/psf.h"
#include "render/radiometry.h"
#include "render/render_config.h"
#include "sim/flight.h"
#include "sim/satellite_camera.h"
#include "sim/scenario.h"

namespace irtrack::render {

struct Frame {
  std::string camera_id;
  long long frame_index = 0;
  double t_s = 0.0;   // [s] mid-exposure time tag
  cv::Mat1w pixels;   // [DN] 16-bit counts as the sensor gives them
};

// What the frame shows, for scoring (never for the detector).
struct FrameTruth {
  long long frame = 0;
  double t_s = 0.0;            // [s] mid-exposure time tag
  double emit_time_s = 0.0;    // [s] emission time of the light at t_s
  double range_m = 0.0;        // [m] light path at t_s
  // Apparent body position at t_s (ApparentLineOfSight); NaN when behind.
  Eigen::Vector2d body_px = Eigen::Vector2d::Constant(std::nan(""));
  // Electron-weighted centroid of the rendered blob (plume offset, smear and
  // atmospheric transmission included) before pixel integration; NaN when
  // nothing is drawn.
  Eigen::Vector2d centroid_px = Eigen::Vector2d::Constant(std::nan(""));
  // Expected target electrons on the whole focal plane, after the
  // atmosphere (before the PRNU and saturation; equal to the sum over the
  // sensor when the blob is inside).
  double signal_e = 0.0;
  // In-band atmospheric transmission from the body to the satellite at the
  // mid-exposure emission time [1]; 1 without a render.atmosphere section.
  double transmission = 1.0;
  // Mean background electrons per pixel at the centroid (at the body when
  // nothing is drawn): Earth background with clutter + dark current.
  double background_e = 0.0;
  double peak_e = 0.0;    // [e-] largest expected target electrons in one pixel
  // peak_e / sqrt(peak_e + background_e + read^2 + gain^2/12 +
  //              (gain offset_rms)^2 + (prnu_rms sky)^2): the SNR of the
  // brightest pixel against the noise of one frame there (temporal noise
  // plus the fixed patterns, which a single frame cannot tell apart).
  double peak_snr = 0.0;
  bool in_front = false;  // projection defined
  bool in_fov = false;    // body inside the sensor at t_s
  bool visible = false;   // in_fov and the line of sight clears the Earth
  bool drawn = false;     // some target electrons reach the focal plane
  sim::Phase phase = sim::Phase::kBoost;
  TargetIntensity intensity;  // emitted (before the atmosphere), at the mid-exposure emission time
};

class FrameRenderer {
 public:
  // Copies what it needs; throws ConfigError if a camera has no pixels.
  FrameRenderer(const RenderConfig& config, const sim::Scenario& scenario,
                const sim::TruthTrajectory& truth, const std::vector<sim::SatelliteCamera>& cameras);

  size_t num_cameras() const { return cameras_.size(); }
  const sim::SatelliteCamera& camera(size_t camera_index) const;
  const std::vector<sim::SatelliteCamera>& cameras() const { return cameras_; }
  const RenderConfig& config() const { return config_; }
  const Radiometry& radiometry() const { return radiometry_; }
  const sim::Scenario& scenario() const { return scenario_; }
  const sim::TruthTrajectory& truth() const { return truth_; }

  // Thread-safe. Any frame index (frames past the last one show no target).
  Frame Render(size_t camera_index, long long frame_index) const;
  // As Render, into a reused buffer (allocated on first use), and the truth
  // of the same frame when `truth` is not null.
  void RenderInto(size_t camera_index, long long frame_index, cv::Mat1w* pixels,
                  FrameTruth* truth = nullptr) const;
  FrameTruth Truth(size_t camera_index, long long frame_index) const;

  // The point sources of the target in a frame (smear and plume samples).
  std::vector<Blob> TargetBlobs(size_t camera_index, long long frame_index) const;
  // Their expected electrons on the sensor (no PRNU, no noise).
  TargetStamp ExpectedTarget(size_t camera_index, long long frame_index) const;
  // Expected electrons of every pixel (the mean that the noise is drawn
  // around): fixed-pattern gain x (sky + target) + dark + hot, 0 for dead.
  cv::Mat1f ExpectedElectrons(size_t camera_index, long long frame_index,
                              bool include_target = true) const;
  // Earth background with clutter at a point [e-/px] (no dark current).
  double SkyElectrons(size_t camera_index, double u_px, double v_px, double t_s) const;
  // Earth background per pixel without clutter [e-/px].
  double NominalSkyElectrons(size_t camera_index) const;
  double DarkElectrons() const { return dark_e_; }
  const FixedPattern& fixed_pattern(size_t camera_index) const;

  // The `sensor:` block of cameras.yaml for a camera (what a detector may know).
  YAML::Node SensorYaml(size_t camera_index) const;

 private:
  struct CameraState {
    sim::SatelliteCamera camera;
    FixedPattern fixed;
    std::vector<int> earth_begin;  // per row: first column that sees the Earth
    std::vector<int> earth_end;    // per row: one past the last
    ClutterField clutter;
    PhiloxKey noise_key;
    PhiloxKey poisson_key;
    double sky_e = 0.0;  // [e-/px] Earth background without clutter
    int blocks_per_row = 0;
  };
  struct TargetModel {
    std::vector<Blob> blobs;
    FrameTruth truth;  // geometry and signal; peak and background filled later
  };

  const CameraState& State(size_t camera_index) const;
  TargetModel Model(size_t camera_index, long long frame_index) const;
  void CompleteTruth(size_t camera_index, const TargetStamp& stamp, FrameTruth* truth) const;
  // Mean electrons of row y into `mean`.
  void MeanRow(const CameraState& state, const ClutterFrame* clutter, const TargetStamp* stamp,
               int y, float* mean) const;
  void RenderPixels(const CameraState& state, long long frame_index, const TargetStamp& stamp,
                    cv::Mat1w* pixels) const;

  RenderConfig config_;
  sim::Scenario scenario_;
  sim::TruthTrajectory truth_;
  Radiometry radiometry_;
  std::optional<AtmosphereTransmission> atmosphere_;  // none: no absorption
  double dark_e_ = 0.0;
  std::vector<sim::SatelliteCamera> cameras_;
  std::vector<CameraState> states_;
};

}  // namespace irtrack::render
