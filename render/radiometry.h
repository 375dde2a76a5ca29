// SPDX-License-Identifier: MIT
// Radiometry: from radiant intensity and radiance to electrons in a pixel.
//
// Model (in-band, grey: every quantity is a band average at the band centre
// wavelength lambda, so one photon carries E_ph = h c / lambda):
//   target:     N_t = I / R^2 * A * tau * QE * t_int / E_ph          [e-]
//   background: N_b = L * Omega_px * A * tau * QE * t_int / E_ph     [e-/px]
//   dark:       N_d = i_dark * t_int                                 [e-/px]
// with I the target's in-band radiant intensity [W/sr], R the light path
// from the target to the satellite [m] (no atmospheric loss: above ~15 km the
// path to GEO is clear in the bands irtrack models; below, the scenario's
// intensities are meant as seen from space), A = pi D^2 / 4 the aperture
// area, tau the optics transmission, QE the quantum efficiency, t_int the
// integration time, L the Earth's in-band radiance [W/(m^2 sr)] and
// Omega_px = 1 / (fx fy) the solid angle of a pixel at the image centre
// (small-angle pinhole; over a 2 deg field it varies by < 1e-3).
//
// Target signature over time (t = emission time of the light):
//   boost (t < t_bo):  I = I_body + I_plume
//   after cut-off:     I = I_body + I_plume exp(-(t - t_bo) / tau_tail)
//                            + k_heat * rho(h) |v|^3 / 2
// rho from the U.S. Standard Atmosphere 1976 (sim/atmosphere.h), |v| the
// ECEF (air-relative) speed, h the ellipsoid height; rho v^3 / 2 is the
// free-stream kinetic energy flux [W/m^2], so k_heat [m^2/sr] lumps the
// heated area, the heat-transfer coefficient and the in-band share radiated
// per steradian. It is negligible above ~90 km and rises steeply in the
// terminal phase. Outside the flight (before launch, after impact) I = 0.
#pragma once

#include "render/render_config.h"
#include "sim/flight.h"
#include "sim/satellite_camera.h"

namespace irtrack::render {

// Photon energy h c / lambda [J].
double PhotonEnergyJ(double wavelength_m);

// Solid angle of one pixel at the image centre, 1 / (fx fy) [sr].
double PixelSolidAngleSr(const sim::SatelliteCamera& camera);

class Radiometry {
 public:
  Radiometry(const OpticsConfig& optics, const DetectorConfig& detector);

  double aperture_area_m2() const { return aperture_area_m2_; }
  double photon_energy_j() const { return photon_energy_j_; }
  // Electrons collected in one integration per W/m^2 of in-band irradiance
  // at the aperture [e- m^2 / W].
  double electrons_per_irradiance() const { return electrons_per_irradiance_; }

  // N_t of a target of intensity I [W/sr] at range R [m].
  double TargetElectrons(double intensity_w_per_sr, double range_m) const {
    return intensity_w_per_sr / (range_m * range_m) * electrons_per_irradiance_;
  }
  // N_b of a scene of radiance L [W/(m^2 sr)] seen by a pixel of solid angle Omega [sr].
  double BackgroundElectrons(double radiance_w_per_m2_sr, double solid_angle_sr) const {
    return radiance_w_per_m2_sr * solid_angle_sr * electrons_per_irradiance_;
  }
  // N_d [e-/px] for a dark current [e-/s].
  double DarkElectrons(double dark_current_e_per_s) const {
    return dark_current_e_per_s * integration_time_s_;
  }

 private:
  double aperture_area_m2_ = 0.0;
  double photon_energy_j_ = 0.0;
  double integration_time_s_ = 0.0;
  double electrons_per_irradiance_ = 0.0;
};

struct TargetIntensity {
  double body_w_per_sr = 0.0;     // [W/sr] hard body
  double plume_w_per_sr = 0.0;    // [W/sr] plume (boost and tail-off)
  double heating_w_per_sr = 0.0;  // [W/sr] reentry heating
  // The point part (body + heating), drawn at the body position.
  double PointWPerSr() const { return body_w_per_sr + heating_w_per_sr; }
  double TotalWPerSr() const { return body_w_per_sr + plume_w_per_sr + heating_w_per_sr; }
};

// The signature above at emission time t [s] for a target in `state`.
TargetIntensity TargetIntensityAt(const TargetSignatureConfig& signature,
                                  const sim::TruthTrajectory& truth,
                                  const sim::TrajectoryState& state, double t_emit_s);

}  // namespace irtrack::render
