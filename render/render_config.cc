// SPDX-License-Identifier: MIT
#include "render/render_config.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace irtrack::render {

namespace {

// Upper bounds that only catch unit mistakes (a value this large is never
// meant); the physics has no sharper limit.
constexpr double kMaxIntensityWPerSr = 1e12;
constexpr double kMaxLengthM = 1e6;
constexpr double kMaxElectrons = 1e12;
// The smallest PSF sigma accepted [px]: below ~0.3 px the position inside a
// pixel is barely measurable, but such optics are legal to simulate.
constexpr double kMinPsfSigmaPx = 0.05;
constexpr double kMaxPsfSigmaPx = 50.0;

TargetSignatureConfig ReadTarget(const ConfigReader& r) {
  TargetSignatureConfig t;
  t.plume_intensity_w_per_sr = r.Number("plume_intensity_w_per_sr", 0.0, kMaxIntensityWPerSr);
  t.plume_tail_off_s = r.Number("plume_tail_off_s", 0.0, 1000.0);
  t.plume_length_m = r.Number("plume_length_m", 0.0, kMaxLengthM);
  t.plume_width_m = r.Number("plume_width_m", 0.0, kMaxLengthM);
  t.body_intensity_w_per_sr = r.Number("body_intensity_w_per_sr", 0.0, kMaxIntensityWPerSr);
  t.reentry_heating_m2_per_sr = r.Number("reentry_heating_m2_per_sr", 0.0, 1e6);
  r.RejectUnknownKeys();
  return t;
}

OpticsConfig ReadOptics(const ConfigReader& r) {
  OpticsConfig o;
  o.aperture_diameter_m = r.Number("aperture_diameter_m", 1e-3, 100.0);
  o.transmission = r.Number("transmission", 1e-6, 1.0);
  o.band_center_wavelength_m = r.Number("band_center_wavelength_m", 1e-7, 1e-3);
  o.psf_sigma_px = r.Number("psf_sigma_px", kMinPsfSigmaPx, kMaxPsfSigmaPx);
  r.RejectUnknownKeys();
  return o;
}

DetectorConfig ReadDetector(const ConfigReader& r, const sim::Scenario& scenario) {
  DetectorConfig d;
  d.quantum_efficiency = r.Number("quantum_efficiency", 1e-6, 1.0);
  d.integration_time_s = r.Number("integration_time_s", 1e-6, 3600.0);
  for (size_t i = 0; i < scenario.satellites.size(); ++i) {
    const double period_s = 1.0 / scenario.satellites[i].camera.frame_rate_hz;
    if (d.integration_time_s > period_s) {
      r.Fail("integration_time_s",
             "= " + FormatNumber(d.integration_time_s) + " s exceeds the frame period " +
                 FormatNumber(period_s) + " s of satellites[" + std::to_string(i) +
                 "].camera.frame_rate_hz");
    }
  }
  d.dark_current_e_per_s = r.Number("dark_current_e_per_s", 0.0, kMaxElectrons);
  d.read_noise_e = r.Number("read_noise_e", 0.0, 1e6);
  d.gain_e_per_dn = r.Number("gain_e_per_dn", 1e-3, 1e6);
  d.full_well_e = r.Number("full_well_e", 1.0, kMaxElectrons);
  d.adc_bits = static_cast<int>(r.IntegerOr("adc_bits", 14, 8, 16));
  d.bias_dn = r.Number("bias_dn", 0.0, 65535.0);
  if (!(d.bias_dn < d.AdcMaxDn())) {
    r.Fail("bias_dn", "= " + FormatNumber(d.bias_dn) + " must be below the ADC maximum " +
                          std::to_string(d.AdcMaxDn()) + " DN of adc_bits = " +
                          std::to_string(d.adc_bits));
  }
  d.offset_rms_dn = r.Number("offset_rms_dn", 0.0, 65535.0);
  d.prnu_rms = r.Number("prnu_rms", 0.0, 0.5);
  long long min_pixels = 1LL << 62;
  for (const sim::SatelliteConfig& sat : scenario.satellites) {
    min_pixels = std::min<long long>(min_pixels, 1LL * sat.camera.width_px * sat.camera.height_px);
  }
  // Defects are drawn without repetition; keep them a small share of the
  // sensor so the draw always terminates quickly.
  const long long max_defects = min_pixels / 100;
  d.hot_pixels = r.Integer("hot_pixels", 0, max_defects);
  d.hot_pixel_dark_current_e_per_s = r.Number("hot_pixel_dark_current_e_per_s", 0.0, kMaxElectrons);
  d.dead_pixels = r.Integer("dead_pixels", 0, max_defects);
  r.RejectUnknownKeys();
  return d;
}

BackgroundConfig ReadBackground(const ConfigReader& r) {
  BackgroundConfig b;
  b.earth_radiance_w_per_m2_sr = r.Number("earth_radiance_w_per_m2_sr", 0.0, 1e4);
  b.clutter_rms_fraction = r.Number("clutter_rms_fraction", 0.0, 1.0);
  b.clutter_scale_px = r.Number("clutter_scale_px", 2.0, 1e5);
  const std::vector<double> drift = r.Numbers("clutter_drift_px_per_s", 2, -1e4, 1e4);
  b.clutter_drift_px_per_s = {drift[0], drift[1]};
  r.RejectUnknownKeys();
  return b;
}

SamplingOptions ReadSampling(const std::optional<ConfigReader>& r) {
  SamplingOptions s;
  if (!r) return s;
  s.exposure_samples = static_cast<int>(r->IntegerOr("exposure_samples", s.exposure_samples, 1, 1024));
  s.plume_step_px = r->NumberOr("plume_step_px", s.plume_step_px, 0.01, 10.0);
  s.plume_extent_lengths = r->NumberOr("plume_extent_lengths", s.plume_extent_lengths, 0.5, 20.0);
  s.window_sigmas = r->NumberOr("window_sigmas", s.window_sigmas, 3.0, 20.0);
  s.gaussian_shot_noise_min_e =
      r->NumberOr("gaussian_shot_noise_min_e", s.gaussian_shot_noise_min_e, 100.0, 1e9);
  s.noise = r->BoolOr("noise", s.noise);
  r->RejectUnknownKeys();
  return s;
}

// An optical depth this large (T = exp(-1e6)) is a unit mistake; the scale
// height is bounded by the atmosphere's own size (1 m to 100 km).
std::optional<AtmosphereConfig> ReadAtmosphere(const std::optional<ConfigReader>& r) {
  if (!r) return std::nullopt;
  AtmosphereConfig a;
  a.zenith_optical_depth = r->Number("zenith_optical_depth", 0.0, 1e6);
  a.absorber_scale_height_m = r->Number("absorber_scale_height_m", 1.0, 1e5);
  r->RejectUnknownKeys();
  return a;
}

}  // namespace

RenderConfig ParseRenderConfig(const ConfigReader& root, const sim::Scenario& scenario) {
  const ConfigReader r = root.Map("render");
  RenderConfig c;
  c.target = ReadTarget(r.Map("target"));
  c.optics = ReadOptics(r.Map("optics"));
  c.detector = ReadDetector(r.Map("detector"), scenario);
  c.background = ReadBackground(r.Map("background"));
  c.sampling = ReadSampling(r.OptionalMap("sampling"));
  c.atmosphere = ReadAtmosphere(r.OptionalMap("atmosphere"));
  r.RejectUnknownKeys();
  return c;
}

YAML::Node RenderConfigYaml(const RenderConfig& c) {
  YAML::Node n;
  YAML::Node t = n["target"];
  t["plume_intensity_w_per_sr"] = c.target.plume_intensity_w_per_sr;
  t["plume_tail_off_s"] = c.target.plume_tail_off_s;
  t["plume_length_m"] = c.target.plume_length_m;
  t["plume_width_m"] = c.target.plume_width_m;
  t["body_intensity_w_per_sr"] = c.target.body_intensity_w_per_sr;
  t["reentry_heating_m2_per_sr"] = c.target.reentry_heating_m2_per_sr;
  YAML::Node o = n["optics"];
  o["aperture_diameter_m"] = c.optics.aperture_diameter_m;
  o["transmission"] = c.optics.transmission;
  o["band_center_wavelength_m"] = c.optics.band_center_wavelength_m;
  o["psf_sigma_px"] = c.optics.psf_sigma_px;
  YAML::Node d = n["detector"];
  d["quantum_efficiency"] = c.detector.quantum_efficiency;
  d["integration_time_s"] = c.detector.integration_time_s;
  d["dark_current_e_per_s"] = c.detector.dark_current_e_per_s;
  d["read_noise_e"] = c.detector.read_noise_e;
  d["gain_e_per_dn"] = c.detector.gain_e_per_dn;
  d["full_well_e"] = c.detector.full_well_e;
  d["adc_bits"] = c.detector.adc_bits;
  d["bias_dn"] = c.detector.bias_dn;
  d["offset_rms_dn"] = c.detector.offset_rms_dn;
  d["prnu_rms"] = c.detector.prnu_rms;
  d["hot_pixels"] = c.detector.hot_pixels;
  d["hot_pixel_dark_current_e_per_s"] = c.detector.hot_pixel_dark_current_e_per_s;
  d["dead_pixels"] = c.detector.dead_pixels;
  YAML::Node b = n["background"];
  b["earth_radiance_w_per_m2_sr"] = c.background.earth_radiance_w_per_m2_sr;
  b["clutter_rms_fraction"] = c.background.clutter_rms_fraction;
  b["clutter_scale_px"] = c.background.clutter_scale_px;
  YAML::Node drift(YAML::NodeType::Sequence);
  drift.push_back(c.background.clutter_drift_px_per_s[0]);
  drift.push_back(c.background.clutter_drift_px_per_s[1]);
  drift.SetStyle(YAML::EmitterStyle::Flow);
  b["clutter_drift_px_per_s"] = drift;
  YAML::Node s = n["sampling"];
  s["exposure_samples"] = c.sampling.exposure_samples;
  s["plume_step_px"] = c.sampling.plume_step_px;
  s["plume_extent_lengths"] = c.sampling.plume_extent_lengths;
  s["window_sigmas"] = c.sampling.window_sigmas;
  s["gaussian_shot_noise_min_e"] = c.sampling.gaussian_shot_noise_min_e;
  s["noise"] = c.sampling.noise;
  // Only when the scenario has the section, so the manifests of scenarios
  // without it stay as they were.
  if (c.atmosphere) {
    YAML::Node a = n["atmosphere"];
    a["zenith_optical_depth"] = c.atmosphere->zenith_optical_depth;
    a["absorber_scale_height_m"] = c.atmosphere->absorber_scale_height_m;
  }
  return n;
}

}  // namespace irtrack::render
