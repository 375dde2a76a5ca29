// SPDX-License-Identifier: MIT
#include "sim/atmosphere.h"

namespace irtrack::sim {

using atmosphere_internal::kR0;

double GeopotentialFromGeometric(double z) { return kR0 * z / (kR0 + z); }
double GeometricFromGeopotential(double h) { return kR0 * h / (kR0 - h); }

AtmosphereState StandardAtmosphere1976(double altitude_m) {
  AtmosphereState s;
  Us1976(altitude_m, &s.temperature_k, &s.pressure_pa, &s.density_kgpm3);
  s.speed_of_sound_mps = SpeedOfSound1976(altitude_m, s.temperature_k);
  return s;
}

}  // namespace irtrack::sim
