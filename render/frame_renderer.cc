// SPDX-License-Identifier: MIT
#include "render/frame_renderer.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/wgs84.h"
#include "render/noise.h"
#include "sim/earth.h"
#include "sim/line_of_sight.h"

namespace irtrack::render {

namespace {

// FWHM of a Gaussian in units of its sigma, 2 sqrt(2 ln 2).
constexpr double kFwhmPerSigma = 2.3548200450309493;

SensorChain ChainOf(const RenderConfig& config) {
  SensorChain chain;
  chain.inv_gain_dn_per_e = static_cast<float>(1.0 / config.detector.gain_e_per_dn);
  chain.bias_dn = static_cast<float>(config.detector.bias_dn);
  chain.read_noise_e = static_cast<float>(config.detector.read_noise_e);
  chain.full_well_e = static_cast<float>(config.detector.full_well_e);
  chain.adc_max_dn = static_cast<float>(config.detector.AdcMaxDn());
  chain.gaussian_min_e = static_cast<float>(config.sampling.gaussian_shot_noise_min_e);
  chain.noise = config.sampling.noise;
  return chain;
}

}  // namespace

FrameRenderer::FrameRenderer(const RenderConfig& config, const sim::Scenario& scenario,
                             const sim::TruthTrajectory& truth,
                             const std::vector<sim::SatelliteCamera>& cameras)
    : config_(config),
      scenario_(scenario),
      truth_(truth),
      radiometry_(config.optics, config.detector),
      cameras_(cameras) {
  dark_e_ = radiometry_.DarkElectrons(config.detector.dark_current_e_per_s);
  if (config.atmosphere) atmosphere_.emplace(*config.atmosphere);
  for (const sim::SatelliteCamera& camera : cameras_) {
    if (camera.width_px <= 0 || camera.height_px <= 0) {
      throw ConfigError("camera " + camera.id + ": sensor has no pixels");
    }
    CameraState state;
    state.camera = camera;
    const int width = camera.width_px;
    const int height = camera.height_px;
    state.fixed = MakeFixedPattern(config.detector, scenario.seed, camera.id, width, height);
    state.clutter = ClutterField(KeyFor(scenario.seed, camera.id, Stream::kClutter),
                                 config.background.clutter_scale_px,
                                 config.background.clutter_drift_px_per_s);
    state.noise_key = KeyFor(scenario.seed, camera.id, Stream::kPixelNoise);
    state.poisson_key = KeyFor(scenario.seed, camera.id, Stream::kPoisson);
    state.sky_e = radiometry_.BackgroundElectrons(config.background.earth_radiance_w_per_m2_sr,
                                                  PixelSolidAngleSr(camera));
    state.blocks_per_row = (width + 3) / 4;
    // Pixels that see the Earth. The directions that hit a convex body form a
    // convex cone, so if the four corners hit, every pixel does; otherwise
    // each row's Earth pixels are one run, found by testing every pixel.
    auto hits = [&](int x, int y) {
      return RayHitsWgs84Ellipsoid(camera.position_ecef,
                              camera.DirectionFromPixel(Eigen::Vector2d(x, y)));
    };
    state.earth_begin.assign(height, 0);
    state.earth_end.assign(height, width);
    if (!(hits(0, 0) && hits(width - 1, 0) && hits(0, height - 1) && hits(width - 1, height - 1))) {
      for (int y = 0; y < height; ++y) {
        int begin = width, end = 0;
        for (int x = 0; x < width; ++x) {
          if (hits(x, y)) {
            begin = std::min(begin, x);
            end = x + 1;
          }
        }
        state.earth_begin[y] = begin < end ? begin : 0;
        state.earth_end[y] = begin < end ? end : 0;
      }
    }
    states_.push_back(std::move(state));
  }
}

const FrameRenderer::CameraState& FrameRenderer::State(size_t camera_index) const {
  IRTRACK_CHECK(camera_index < states_.size())
      << "camera index " << camera_index << " of " << states_.size() << " cameras";
  return states_[camera_index];
}

const sim::SatelliteCamera& FrameRenderer::camera(size_t camera_index) const {
  return State(camera_index).camera;
}

const FixedPattern& FrameRenderer::fixed_pattern(size_t camera_index) const {
  return State(camera_index).fixed;
}

double FrameRenderer::NominalSkyElectrons(size_t camera_index) const {
  return State(camera_index).sky_e;
}

FrameRenderer::TargetModel FrameRenderer::Model(size_t camera_index, long long frame_index) const {
  const CameraState& state = State(camera_index);
  const sim::SatelliteCamera& cam = state.camera;
  const sim::LosOptions& los_options = scenario_.line_of_sight;
  TargetModel model;
  FrameTruth& tr = model.truth;
  tr.frame = frame_index;
  tr.t_s = cam.FrameTime(frame_index);
  const sim::TrackPoint point = sim::ApparentTrackPoint(cam, truth_, frame_index, los_options,
                                                        scenario_.earth_margin_m);
  tr.emit_time_s = point.emit_time_s;
  tr.range_m = point.range_m;
  tr.in_front = point.in_front;
  tr.in_fov = point.in_fov;
  tr.visible = point.visible;
  if (point.in_front) tr.body_px = point.pixel;
  tr.phase = truth_.PhaseAt(point.emit_time_s);
  tr.intensity = TargetIntensityAt(config_.target, truth_, truth_.StateAt(point.emit_time_s),
                                   point.emit_time_s);
  auto position_at = [&](double t) { return truth_.PositionAt(t); };
  if (atmosphere_) {
    // From the body toward the satellite: the apparent line of sight at
    // t_s reversed (the light's direction; aberration and the Earth's turn
    // during the light time tilt it by ~1e-5 rad).
    const sim::ApparentLos<double> los =
        sim::ApparentLineOfSight<double>(cam.position_ecef, tr.t_s, position_at, los_options);
    tr.transmission =
        atmosphere_->PathFrom(truth_.PositionAt(los.emit_time_s), -los.direction_ecef).Transmission();
  }
  const bool drawable =
      point.in_front && point.emit_time_s >= truth_.StartTime() &&
      sim::LineOfSightClearsEarth(cam.position_ecef, truth_.PositionAt(point.emit_time_s),
                                  scenario_.earth_margin_m);
  if (!drawable) return model;

  const SamplingOptions& sampling = config_.sampling;
  const int samples = sampling.exposure_samples;
  const double t_int = config_.detector.integration_time_s;
  const double psf = config_.optics.psf_sigma_px;
  const double focal_px = std::sqrt(cam.intrinsics[0] * cam.intrinsics[1]);
  const double plume_length_m = config_.target.plume_length_m;
  const double extent = sampling.plume_extent_lengths;
  const double profile_norm = 1.0 - std::exp(-extent);
  const bool absorbs = atmosphere_.has_value();
  for (int j = 0; j < samples; ++j) {
    const double t_r = tr.t_s + ((j + 0.5) / samples - 0.5) * t_int;
    const sim::ApparentLos<double> los =
        sim::ApparentLineOfSight<double>(cam.position_ecef, t_r, position_at, los_options);
    const std::optional<Eigen::Vector2d> body = cam.PixelFromDirection(los.direction_ecef);
    if (!body) continue;
    const sim::TrajectoryState state_e = truth_.StateAt(los.emit_time_s);
    const TargetIntensity intensity =
        TargetIntensityAt(config_.target, truth_, state_e, los.emit_time_s);
    // The slant path from the body to the satellite (evaluated only with an
    // atmosphere: without one nothing is multiplied, the bytes stay).
    const SlantPath path =
        absorbs ? atmosphere_->PathFrom(state_e.position_ecef, -los.direction_ecef) : SlantPath();
    double point_e = radiometry_.TargetElectrons(intensity.PointWPerSr(), los.range_m) / samples;
    if (absorbs) point_e *= path.Transmission();
    if (point_e > 0.0) model.blobs.push_back({body->x(), body->y(), psf, point_e});
    const double plume_e = radiometry_.TargetElectrons(intensity.plume_w_per_sr, los.range_m) / samples;
    if (!(plume_e > 0.0)) continue;
    const double width_sigma_px =
        config_.target.plume_width_m / kFwhmPerSigma / los.range_m * focal_px;
    const double sigma = std::hypot(psf, width_sigma_px);
    // Image of one e-folding length of the plume axis (-velocity), through
    // the same apparent line of sight as the body.
    Eigen::Vector2d axis_px = Eigen::Vector2d::Zero();
    double rise_per_length_m = 0.0;  // height of the plume axis per e-folding length above the body
    const double speed = state_e.velocity_ecef.norm();
    if (plume_length_m > 0.0 && speed > 0.0) {
      const Eigen::Vector3d offset_ecef = -plume_length_m / speed * state_e.velocity_ecef;
      if (absorbs) rise_per_length_m = offset_ecef.dot(path.up_ecef());
      auto tail_at = [&](double t) -> Eigen::Vector3d { return truth_.PositionAt(t) + offset_ecef; };
      const sim::ApparentLos<double> tail_los =
          sim::ApparentLineOfSight<double>(cam.position_ecef, t_r, tail_at, los_options);
      if (const auto tail = cam.PixelFromDirection(tail_los.direction_ecef)) axis_px = *tail - *body;
    }
    const int segments =
        std::max(1, static_cast<int>(std::ceil(axis_px.norm() * extent / sampling.plume_step_px)));
    for (int i = 0; i < segments; ++i) {
      const double l0 = extent * i / segments;
      const double l1 = extent * (i + 1) / segments;
      const double weight = (std::exp(-l0) - std::exp(-l1)) / profile_norm;
      const double l = 0.5 * (l0 + l1);
      const Eigen::Vector2d at = *body + l * axis_px;
      double e = plume_e * weight;
      if (absorbs) e *= path.TransmissionAt(l * rise_per_length_m);
      if (e > 0.0) model.blobs.push_back({at.x(), at.y(), sigma, e});
    }
  }
  double sum = 0.0;
  Eigen::Vector2d moment = Eigen::Vector2d::Zero();
  for (const Blob& b : model.blobs) {
    sum += b.electrons;
    moment += b.electrons * Eigen::Vector2d(b.u_px, b.v_px);
  }
  tr.signal_e = sum;
  tr.drawn = sum > 0.0;
  if (tr.drawn) tr.centroid_px = moment / sum;
  return model;
}

std::vector<Blob> FrameRenderer::TargetBlobs(size_t camera_index, long long frame_index) const {
  return Model(camera_index, frame_index).blobs;
}

TargetStamp FrameRenderer::ExpectedTarget(size_t camera_index, long long frame_index) const {
  const CameraState& state = State(camera_index);
  return RenderBlobs(Model(camera_index, frame_index).blobs, state.camera.width_px,
                     state.camera.height_px, config_.sampling.window_sigmas);
}

double FrameRenderer::SkyElectrons(size_t camera_index, double u_px, double v_px, double t_s) const {
  const CameraState& state = State(camera_index);
  if (!RayHitsWgs84Ellipsoid(state.camera.position_ecef,
                        state.camera.DirectionFromPixel(Eigen::Vector2d(u_px, v_px)))) {
    return 0.0;
  }
  const double a = config_.background.clutter_rms_fraction;
  const double clutter = a > 0.0 ? a * state.clutter.At(u_px, v_px, t_s) : 0.0;
  return state.sky_e * std::max(0.0, 1.0 + clutter);
}

void FrameRenderer::CompleteTruth(size_t camera_index, const TargetStamp& stamp,
                                  FrameTruth* truth) const {
  truth->peak_e = stamp.Max();
  const Eigen::Vector2d at = truth->drawn ? truth->centroid_px : truth->body_px;
  const double sky = at.allFinite() ? SkyElectrons(camera_index, at.x(), at.y(), truth->t_s) : 0.0;
  truth->background_e = sky + dark_e_;
  const DetectorConfig& d = config_.detector;
  const double offset_e = d.gain_e_per_dn * d.offset_rms_dn;
  const double prnu_e = d.prnu_rms * sky;
  const double variance = truth->peak_e + truth->background_e + d.read_noise_e * d.read_noise_e +
                          d.gain_e_per_dn * d.gain_e_per_dn / 12.0 + offset_e * offset_e +
                          prnu_e * prnu_e;
  truth->peak_snr = truth->peak_e > 0.0 ? truth->peak_e / std::sqrt(variance) : 0.0;
}

FrameTruth FrameRenderer::Truth(size_t camera_index, long long frame_index) const {
  const CameraState& state = State(camera_index);
  TargetModel model = Model(camera_index, frame_index);
  const TargetStamp stamp = RenderBlobs(model.blobs, state.camera.width_px, state.camera.height_px,
                                        config_.sampling.window_sigmas);
  CompleteTruth(camera_index, stamp, &model.truth);
  return model.truth;
}

void FrameRenderer::MeanRow(const CameraState& state, const ClutterFrame* clutter,
                            const TargetStamp* stamp, int y, float* mean) const {
  const std::int16_t* gain_q = state.fixed.gain_q[y];
  const float gain_step = state.fixed.gain_step;
  BackgroundRow(clutter, y, static_cast<float>(config_.background.clutter_rms_fraction),
                static_cast<float>(state.sky_e), gain_q, gain_step, static_cast<float>(dark_e_),
                state.earth_begin[y], state.earth_end[y], state.camera.width_px, mean);
  if (stamp != nullptr && !stamp->empty() && y >= stamp->y0 && y < stamp->y0 + stamp->electrons.rows) {
    const float* target = stamp->electrons[y - stamp->y0];
    for (int i = 0; i < stamp->electrons.cols; ++i) {
      const int x = stamp->x0 + i;
      mean[x] += (1.0f + gain_step * static_cast<float>(gain_q[x])) * target[i];
    }
  }
  for (int k = state.fixed.row_begin[y]; k < state.fixed.row_begin[y + 1]; ++k) {
    const Defect& defect = state.fixed.defects[k];
    mean[defect.x] = defect.dead ? 0.0f : mean[defect.x] + defect.extra_e;
  }
}

cv::Mat1f FrameRenderer::ExpectedElectrons(size_t camera_index, long long frame_index,
                                           bool include_target) const {
  const CameraState& state = State(camera_index);
  const int width = state.camera.width_px;
  const int height = state.camera.height_px;
  const double t_s = state.camera.FrameTime(frame_index);
  TargetStamp stamp;
  if (include_target) stamp = ExpectedTarget(camera_index, frame_index);
  ClutterFrame clutter;
  const bool has_clutter = config_.background.clutter_rms_fraction > 0.0;
  if (has_clutter) clutter = state.clutter.Prepare(t_s, width, height);
  cv::Mat1f mean(height, width);
  for (int y = 0; y < height; ++y) MeanRow(state, has_clutter ? &clutter : nullptr, &stamp, y, mean[y]);
  return mean;
}

void FrameRenderer::RenderPixels(const CameraState& state, long long frame_index,
                                 const TargetStamp& stamp, cv::Mat1w* pixels) const {
  const int width = state.camera.width_px;
  const int height = state.camera.height_px;
  const int nb = state.blocks_per_row;
  pixels->create(height, width);
  ClutterFrame clutter;
  const bool has_clutter = config_.background.clutter_rms_fraction > 0.0;
  if (has_clutter) clutter = state.clutter.Prepare(state.camera.FrameTime(frame_index), width, height);
  const SensorChain chain = ChainOf(config_);
  std::vector<float> mean(width), z(4 * static_cast<size_t>(nb), 0.0f);
  for (int y = 0; y < height; ++y) {
    MeanRow(state, has_clutter ? &clutter : nullptr, &stamp, y, mean.data());
    if (chain.noise) {
      RowNormals(state.noise_key, static_cast<std::uint32_t>(y * nb), frame_index, nb, z.data());
    }
    std::uint16_t* out = (*pixels)[y];
    const std::int16_t* offset_q = state.fixed.offset_q[y];
    const float step = state.fixed.offset_step_dn;
    int low = 0;
    QuantizeRow(chain, mean.data(), z.data(), offset_q, step, width, out, &low);
    if (low > 0) {
      FixLowSignalPixels(chain, state.poisson_key, static_cast<std::uint32_t>(y * width),
                         frame_index, mean.data(), z.data(), offset_q, step, width, out);
    }
  }
}

void FrameRenderer::RenderInto(size_t camera_index, long long frame_index, cv::Mat1w* pixels,
                               FrameTruth* truth) const {
  const CameraState& state = State(camera_index);
  TargetModel model = Model(camera_index, frame_index);
  const TargetStamp stamp = RenderBlobs(model.blobs, state.camera.width_px, state.camera.height_px,
                                        config_.sampling.window_sigmas);
  RenderPixels(state, frame_index, stamp, pixels);
  if (truth != nullptr) {
    CompleteTruth(camera_index, stamp, &model.truth);
    *truth = model.truth;
  }
}

Frame FrameRenderer::Render(size_t camera_index, long long frame_index) const {
  Frame frame;
  frame.camera_id = camera(camera_index).id;
  frame.frame_index = frame_index;
  frame.t_s = camera(camera_index).FrameTime(frame_index);
  RenderInto(camera_index, frame_index, &frame.pixels);
  return frame;
}

YAML::Node FrameRenderer::SensorYaml(size_t camera_index) const {
  const CameraState& state = State(camera_index);
  const DetectorConfig& d = config_.detector;
  YAML::Node n;
  n["psf_sigma_px"] = config_.optics.psf_sigma_px;
  n["gain_e_per_dn"] = d.gain_e_per_dn;
  n["read_noise_e"] = d.read_noise_e;
  n["bias_dn"] = d.bias_dn;
  n["adc_bits"] = d.adc_bits;
  n["full_well_e"] = d.full_well_e;
  n["integration_time_s"] = d.integration_time_s;
  // Counts at which the well is full (a pixel at or above it is saturated).
  n["saturation_dn"] = std::min<double>(d.AdcMaxDn(), std::floor(d.full_well_e / d.gain_e_per_dn + d.bias_dn));
  n["adc_max_dn"] = d.AdcMaxDn();
  n["dark_current_e_per_s"] = d.dark_current_e_per_s;
  n["quantum_efficiency"] = d.quantum_efficiency;
  n["offset_rms_dn"] = d.offset_rms_dn;
  n["prnu_rms"] = d.prnu_rms;
  n["hot_pixels"] = d.hot_pixels;
  n["dead_pixels"] = d.dead_pixels;
  n["sky_background_e"] = state.sky_e;
  n["dark_e"] = dark_e_;
  n["background_e"] = state.sky_e + dark_e_;
  n["clutter_rms_fraction"] = config_.background.clutter_rms_fraction;
  n["clutter_scale_px"] = config_.background.clutter_scale_px;
  n["aperture_diameter_m"] = config_.optics.aperture_diameter_m;
  n["transmission"] = config_.optics.transmission;
  n["band_center_wavelength_m"] = config_.optics.band_center_wavelength_m;
  n["photon_energy_j"] = radiometry_.photon_energy_j();
  n["electrons_per_irradiance_e_m2_per_w"] = radiometry_.electrons_per_irradiance();
  return n;
}

}  // namespace irtrack::render
