// SPDX-License-Identifier: MIT
#include "tests/sim/sim_fixtures.h"

#include "core/config_reader.h"
#include "tests/testutil/testutil.h"

namespace irtrack::sim::testing {

const Scenario& PaperScenario() {
  static const Scenario scenario =
      ParseScenario(ConfigReader::FromFile(testutil::DataPath("scenarios/paper.yaml")));
  return scenario;
}

const TruthTrajectory& PaperTruth() {
  static const TruthTrajectory truth = SimulateScenario(PaperScenario());
  return truth;
}

const std::vector<SatelliteCamera>& PaperCameras() {
  static const std::vector<SatelliteCamera> cameras = BuildCameras(PaperScenario(), PaperTruth());
  return cameras;
}

TruthTrajectory FlyPaperVehicle(const FlightOptions& options) {
  const Scenario& s = PaperScenario();
  return SimulateFlight(TruthVehicle(s), s.pitch_program, s.launch, options);
}

}  // namespace irtrack::sim::testing
