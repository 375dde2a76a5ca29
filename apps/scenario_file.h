// SPDX-License-Identifier: MIT
// Loads a whole scenario file: every module parses its own section, then no
// unknown top-level key may remain (a typo is an error, not a default).
#pragma once

#include <optional>
#include <string>

#include "core/config_reader.h"
#include "estimate/estimation_config.h"
#include "render/render_config.h"
#include "sim/scenario.h"

namespace irtrack::apps {

struct ScenarioFile {
  sim::Scenario sim;
  // The render: section; absent in files that only simulate (irtrack render
  // requires it).
  std::optional<render::RenderConfig> render;
  estimate::EstimationConfig estimate;
};

// Throws ConfigError (file:line: key: what) on any bad or unknown key.
ScenarioFile LoadScenarioFile(const std::string& path);
ScenarioFile ParseScenarioFile(const ConfigReader& root);

}  // namespace irtrack::apps
