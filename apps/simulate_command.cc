// SPDX-License-Identifier: MIT
// irtrack simulate SCENARIO.yaml --out DIR
#include <iostream>
#include <memory>

#include "apps/commands.h"
#include "apps/scenario_file.h"
#include "core/output_dir.h"
#include "sim/truth_io.h"

namespace irtrack::apps {

void AddSimulateCommand(CLI::App& app) {
  struct Args {
    std::string scenario;
    std::string out;
    bool overwrite = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "simulate", "Fly the scenario's vehicle and write the truth trajectory, events, cameras and apparent image tracks");
  cmd->add_option("scenario", args->scenario, "scenario YAML file")->required();
  cmd->add_option("--out", args->out, "output directory (must not exist)")->required()->check(NonEmpty());
  cmd->add_flag("--overwrite", args->overwrite, "replace an existing output directory");
  cmd->callback([args]() {
    const ScenarioFile file = LoadScenarioFile(args->scenario);
    StagingDir staging(args->out, args->overwrite);
    const sim::TruthTrajectory truth = sim::SimulateScenario(file.sim);
    const std::vector<sim::SatelliteCamera> cameras = sim::BuildCameras(file.sim, truth);
    sim::WriteSimulation(staging.path(), file.sim, truth, cameras);
    staging.Commit();
    std::cout << sim::SimulationSummary(file.sim, truth, cameras);
    std::cout << "wrote " << args->out << "\n";
  });
}

}  // namespace irtrack::apps
