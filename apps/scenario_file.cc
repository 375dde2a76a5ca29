// SPDX-License-Identifier: MIT
#include "apps/scenario_file.h"

namespace irtrack::apps {

ScenarioFile ParseScenarioFile(const ConfigReader& root) {
  ScenarioFile file;
  file.sim = sim::ParseScenario(root);
  root.RejectUnknownKeys();
  return file;
}

ScenarioFile LoadScenarioFile(const std::string& path) {
  return ParseScenarioFile(ConfigReader::FromFile(path));
}

}  // namespace irtrack::apps
