// SPDX-License-Identifier: MIT
// The `render:` section of a scenario file: the target's infrared signature,
// the optics, the detector and the Earth background, all in physical units,
// plus the renderer's sampling settings.
//
// Keys (units in the names; every physical quantity is required):
//   render:
//     target:     {plume_intensity_w_per_sr, plume_tail_off_s, plume_length_m,
//                  plume_width_m, body_intensity_w_per_sr,
//                  reentry_heating_m2_per_sr}
//     optics:     {aperture_diameter_m, transmission, band_center_wavelength_m,
//                  psf_sigma_px}
//     detector:   {quantum_efficiency, integration_time_s, dark_current_e_per_s,
//                  read_noise_e, gain_e_per_dn, full_well_e, adc_bits (14),
//                  bias_dn, offset_rms_dn, prnu_rms, hot_pixels,
//                  hot_pixel_dark_current_e_per_s, dead_pixels}
//     background: {earth_radiance_w_per_m2_sr, clutter_rms_fraction,
//                  clutter_scale_px, clutter_drift_px_per_s: [du, dv]}
//     sampling:   {exposure_samples (8), plume_step_px (0.25),
//                  plume_extent_lengths (4), window_sigmas (5),
//                  gaussian_shot_noise_min_e (1000), noise (true)}  (optional)
//     atmosphere: {zenith_optical_depth, absorber_scale_height_m}
//                  (optional section; both keys required in it)
//
// Target model (render/radiometry.h has the formulas): the in-band radiant
// intensity is body + plume during boost, then body + reentry heating; the
// plume decays with plume_tail_off_s after cut-off. Whether a GEO staring
// camera sees the cold body after burn-out at all is an assumption of the
// paper: body_intensity_w_per_sr = 0 makes the body dark (then only reentry
// heating, late in the terminal phase, makes it visible again).
//
// Atmosphere (render/atmosphere_transmission.h): in-band transmission of the
// target's radiance along the line of sight to the satellite, exp(-tau0
// exp(-h / H) AirMass). Without the section nothing is absorbed (the target
// is drawn from the pad on), and frames and manifests are those of a
// scenario written before the section existed.
//
// Errors read `paper.yaml:87: render.optics.psf_sigma_px: must be in
// [0.05, 50], got 0` (core/config_reader.h). Rules across sections and
// against the cameras (integration time within the frame period, bias below
// the ADC range, defects fewer than pixels) are checked by ParseRenderConfig
// with the key they concern.
#pragma once

#include <yaml-cpp/yaml.h>

#include <array>
#include <optional>
#include <string>

#include "core/config_reader.h"
#include "sim/satellite_camera.h"
#include "sim/scenario.h"

namespace irtrack::render {

struct TargetSignatureConfig {
  double plume_intensity_w_per_sr = 0.0;   // [W/sr] in-band plume, during boost
  double plume_tail_off_s = 0.0;           // [s] e-folding time of the plume after cut-off (0: instant)
  double plume_length_m = 0.0;             // [m] e-folding length of the axial plume profile
  double plume_width_m = 0.0;              // [m] FWHM of the transverse plume profile
  double body_intensity_w_per_sr = 0.0;    // [W/sr] hard body, every phase (0: dark body)
  double reentry_heating_m2_per_sr = 0.0;  // [m^2/sr] I_heat = k * rho v^3 / 2 after cut-off
};

struct OpticsConfig {
  double aperture_diameter_m = 0.0;       // [m] entrance pupil diameter (unobscured)
  double transmission = 0.0;              // [1] in-band optics transmission, (0, 1]
  double band_center_wavelength_m = 0.0;  // [m] sets the photon energy h c / lambda
  double psf_sigma_px = 0.0;              // [px] Gaussian PSF standard deviation
};

struct DetectorConfig {
  double quantum_efficiency = 0.0;              // [e-/photon] (0, 1]
  double integration_time_s = 0.0;              // [s] exposure, centred on the frame time
  double dark_current_e_per_s = 0.0;            // [e-/s] per pixel
  double read_noise_e = 0.0;                    // [e-] rms per pixel and read
  double gain_e_per_dn = 0.0;                   // [e-/DN] conversion gain
  double full_well_e = 0.0;                     // [e-] charge capacity (saturation)
  int adc_bits = 14;                            // ADC resolution; counts clip at 2^bits - 1
  double bias_dn = 0.0;                         // [DN] offset added before quantization
  double offset_rms_dn = 0.0;                   // [DN] fixed-pattern offset (DSNU) rms
  double prnu_rms = 0.0;                        // [1] fixed-pattern gain (PRNU) rms, relative
  long long hot_pixels = 0;                     // number of hot pixels per camera
  double hot_pixel_dark_current_e_per_s = 0.0;  // [e-/s] extra dark current of a hot pixel
  long long dead_pixels = 0;                    // number of dead (zero-response) pixels per camera

  // Largest count the ADC can give [DN].
  int AdcMaxDn() const { return (1 << adc_bits) - 1; }
};

struct BackgroundConfig {
  double earth_radiance_w_per_m2_sr = 0.0;  // [W/(m^2 sr)] in-band mean Earth radiance
  double clutter_rms_fraction = 0.0;        // [1] rms of the clutter relative to the mean
  double clutter_scale_px = 0.0;            // [px] node spacing of the clutter field
  std::array<double, 2> clutter_drift_px_per_s = {0.0, 0.0};  // [px/s] (u, v) drift
};

// Exponential absorber column above the target (render/atmosphere_transmission.h).
struct AtmosphereConfig {
  double zenith_optical_depth = 0.0;     // [1] in-band, vertical, from sea level to space (>= 0)
  double absorber_scale_height_m = 0.0;  // [m] e-folding height of the in-band extinction (> 0)
};

// Algorithm settings of the renderer (defaults documented here).
struct SamplingOptions {
  // Sub-samples of the exposure for the motion smear (each evaluates the
  // apparent line of sight at its own receive time).
  int exposure_samples = 8;
  // Largest spacing of the point sources that make up the plume [px].
  double plume_step_px = 0.25;
  // The exponential plume profile is cut at this many e-folding lengths (and
  // renormalised, so the plume intensity is kept).
  double plume_extent_lengths = 4.0;
  // Half-width of the rendered target window, in the largest blob sigma,
  // beyond the outermost source [sigma].
  double window_sigmas = 5.0;
  // Shot noise is Gaussian (mean, variance = mean) above this mean and
  // exactly Poisson below it [e-].
  double gaussian_shot_noise_min_e = 1000.0;
  // false: no shot or read noise (the expected image, quantized). Fixed
  // patterns stay; set their rms and counts to 0 to remove them.
  bool noise = true;
};

struct RenderConfig {
  TargetSignatureConfig target;
  OpticsConfig optics;
  DetectorConfig detector;
  BackgroundConfig background;
  SamplingOptions sampling;
  std::optional<AtmosphereConfig> atmosphere;  // absent: no absorption (transmission 1)
};

// Reads root["render"] (required). `scenario` is the already parsed sim part
// of the same file, for the checks against the cameras. Throws ConfigError
// naming file:line: render.<section>.<key>.
RenderConfig ParseRenderConfig(const ConfigReader& root, const sim::Scenario& scenario);

// The resolved configuration (defaults filled in), for the dataset manifest.
YAML::Node RenderConfigYaml(const RenderConfig& config);

}  // namespace irtrack::render
