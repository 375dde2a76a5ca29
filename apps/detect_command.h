// SPDX-License-Identifier: MIT
// `irtrack detect` and `irtrack score` (issue 4). The work is in the detect
// library (detect/dataset_io.h, detect/scoring.h); this is argument parsing.
#pragma once

#include <CLI/CLI.hpp>

namespace irtrack::apps {

// Registers the subcommands "detect" and "score".
void AddDetectCommands(CLI::App& app);

}  // namespace irtrack::apps
