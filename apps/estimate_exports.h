// SPDX-License-Identifier: MIT
// Beside an estimate file (estimate.yaml, estimate_paper.yaml,
// estimate_boost.yaml), the files other tools read
// (estimate/trajectory_export.h): <stem>_trajectory.csv and .oem,
// <stem>_impact.geojson and .kml. Written only for a usable estimate; an
// unusable one removes any left from an earlier run, so the files beside an
// estimate are always its own.
#pragma once

#include <filesystem>

#include "apps/scenario_file.h"
#include "estimate/boost_run.h"
#include "estimate/estimation_run.h"

namespace irtrack::apps {

void WriteEstimateExports(const std::filesystem::path& estimate_yaml, const ScenarioFile& scenario,
                          const estimate::EstimationResult& result);
void WriteBoostExports(const std::filesystem::path& estimate_yaml, const ScenarioFile& scenario,
                       const estimate::BoostRunResult& result);

}  // namespace irtrack::apps
