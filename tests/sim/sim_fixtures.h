// SPDX-License-Identifier: MIT
// Shared inputs of the sim/ tests: the reference scenario and its truth,
// parsed and flown once per test binary.
#pragma once

#include "sim/flight.h"
#include "sim/satellite_camera.h"
#include "sim/scenario.h"

namespace irtrack::sim::testing {

// data/scenarios/paper.yaml, parsed by sim::ParseScenario.
const Scenario& PaperScenario();
// Its truth flight (default FlightOptions of the file) and cameras.
const TruthTrajectory& PaperTruth();
const std::vector<SatelliteCamera>& PaperCameras();

// The paper vehicle flown with other options (e.g. vacuum, non-rotating).
TruthTrajectory FlyPaperVehicle(const FlightOptions& options);

}  // namespace irtrack::sim::testing
