// SPDX-License-Identifier: MIT
#include "render/radiometry.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/render/render_testing.h"

namespace irtrack::render {
namespace {

TEST(PhotonEnergyJ, IsHcOverLambda) {
  // h c = 1.98644586e-25 J m (exact SI constants).
  EXPECT_NEAR(PhotonEnergyJ(4.3e-6) / (1.98644586e-25 / 4.3e-6), 1.0, 1e-8);
}

TEST(Radiometry, ElectronsFollowTheRangeEquation) {
  OpticsConfig o;
  o.aperture_diameter_m = 0.5;
  o.transmission = 0.7;
  o.band_center_wavelength_m = 4.3e-6;
  DetectorConfig d;
  d.quantum_efficiency = 0.7;
  d.integration_time_s = 0.05;
  const Radiometry r(o, d);
  const double area = 3.14159265358979 * 0.25 * 0.25;
  const double k = area * 0.7 * 0.7 * 0.05 / PhotonEnergyJ(4.3e-6);
  EXPECT_NEAR(r.electrons_per_irradiance() / k, 1.0, 1e-12);
  // 200 W/sr at 37,500 km: 1.42e-13 W/m^2 x 1.04e17 e- m^2/W = 14,810 e-.
  const double n = r.TargetElectrons(200.0, 3.75e7);
  EXPECT_NEAR(n / (200.0 / (3.75e7 * 3.75e7) * k), 1.0, 1e-12);
  EXPECT_NEAR(n, 14810.0, 1.0);
  EXPECT_NEAR(r.TargetElectrons(200.0, 2 * 3.75e7) / (n / 4), 1.0, 1e-12);
  EXPECT_NEAR(r.BackgroundElectrons(2e-4, 1e-9) / (2e-4 * 1e-9 * k), 1.0, 1e-12);
  EXPECT_NEAR(r.DarkElectrons(2000.0), 100.0, 1e-12);
}

TEST(TargetIntensityAt, PlumeDuringBoostThenBodyAndReentryHeating) {
  const rendertest::Reference& ref = rendertest::Paper();
  const TargetSignatureConfig& sig = ref.config.target;
  const double t_bo = ref.truth.BurnoutTime();
  auto at = [&](double t) { return TargetIntensityAt(sig, ref.truth, ref.truth.StateAt(t), t); };
  EXPECT_EQ(at(-1.0).TotalWPerSr(), 0.0);  // before launch
  EXPECT_EQ(at(ref.truth.EndTime() + 1.0).TotalWPerSr(), 0.0);  // after impact
  EXPECT_EQ(at(0.5 * t_bo).plume_w_per_sr, sig.plume_intensity_w_per_sr);
  EXPECT_EQ(at(0.5 * t_bo).body_w_per_sr, sig.body_intensity_w_per_sr);
  EXPECT_NEAR(at(t_bo + sig.plume_tail_off_s).plume_w_per_sr, sig.plume_intensity_w_per_sr / std::exp(1.0),
              1e-6 * sig.plume_intensity_w_per_sr);
  const double apogee = ref.truth.Event("apogee").state.t_s;
  EXPECT_LT(at(apogee).heating_w_per_sr, 1e-3);  // ~1e-11 kg/m^3 of air at apogee
  EXPECT_NEAR(at(apogee).TotalWPerSr(), sig.body_intensity_w_per_sr, 1e-3);
  // Heating rises through the terminal phase.
  const double t_terminal = ref.truth.Event("terminal").state.t_s;
  const double impact = ref.truth.ImpactTime();
  double previous = at(t_terminal).heating_w_per_sr;
  for (double t = t_terminal + 10.0; t < impact - 25.0; t += 10.0) {
    const double h = at(t).heating_w_per_sr;
    EXPECT_GT(h, previous) << t;
    previous = h;
  }
  EXPECT_GT(previous, sig.body_intensity_w_per_sr);  // ~450 W/sr at ~45 km
}

}  // namespace
}  // namespace irtrack::render
