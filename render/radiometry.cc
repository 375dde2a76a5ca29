// SPDX-License-Identifier: MIT
#include "render/radiometry.h"

#include <cmath>

#include "core/units.h"
#include "sim/atmosphere.h"
#include "sim/earth.h"

namespace irtrack::render {

double PhotonEnergyJ(double wavelength_m) { return kPlanck * kSpeedOfLight / wavelength_m; }

double PixelSolidAngleSr(const sim::SatelliteCamera& camera) {
  return 1.0 / (camera.intrinsics[0] * camera.intrinsics[1]);
}

Radiometry::Radiometry(const OpticsConfig& optics, const DetectorConfig& detector)
    : aperture_area_m2_(0.25 * kPi * optics.aperture_diameter_m * optics.aperture_diameter_m),
      photon_energy_j_(PhotonEnergyJ(optics.band_center_wavelength_m)),
      integration_time_s_(detector.integration_time_s) {
  electrons_per_irradiance_ = aperture_area_m2_ * optics.transmission *
                              detector.quantum_efficiency * detector.integration_time_s /
                              photon_energy_j_;
}

TargetIntensity TargetIntensityAt(const TargetSignatureConfig& signature,
                                  const sim::TruthTrajectory& truth,
                                  const sim::TrajectoryState& state, double t_emit_s) {
  TargetIntensity intensity;
  if (t_emit_s < truth.StartTime() || t_emit_s > truth.EndTime()) return intensity;
  intensity.body_w_per_sr = signature.body_intensity_w_per_sr;
  const double t_bo = truth.BurnoutTime();
  if (t_emit_s < t_bo) {
    intensity.plume_w_per_sr = signature.plume_intensity_w_per_sr;
    return intensity;
  }
  if (signature.plume_tail_off_s > 0.0) {
    intensity.plume_w_per_sr =
        signature.plume_intensity_w_per_sr * std::exp(-(t_emit_s - t_bo) / signature.plume_tail_off_s);
  }
  if (signature.reentry_heating_m2_per_sr > 0.0) {
    const double height_m = sim::EllipsoidHeight(state.position_ecef);
    const double rho = sim::Density1976(height_m);
    const double speed = state.velocity_ecef.norm();
    intensity.heating_w_per_sr = signature.reentry_heating_m2_per_sr * 0.5 * rho * speed * speed * speed;
  }
  return intensity;
}

}  // namespace irtrack::render
