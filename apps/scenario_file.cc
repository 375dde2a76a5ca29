// SPDX-License-Identifier: MIT
#include "apps/scenario_file.h"

namespace irtrack::apps {

ScenarioFile ParseScenarioFile(const ConfigReader& root) {
  ScenarioFile file;
  file.sim = sim::ParseScenario(root);
  if (root.Has("render")) file.render = render::ParseRenderConfig(root, file.sim);
  file.estimate = estimate::ParseEstimationConfig(root);
  root.RejectUnknownKeys();
  return file;
}

ScenarioFile LoadScenarioFile(const std::string& path) {
  return ParseScenarioFile(ConfigReader::FromFile(path));
}

}  // namespace irtrack::apps
