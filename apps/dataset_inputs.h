// SPDX-License-Identifier: MIT
// What the estimate and evaluate commands read from a dataset directory.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "apps/scenario_file.h"
#include "core/detection.h"
#include "estimate/estimation_run.h"
#include "estimate/evaluation/report.h"
#include "sim/satellite_camera.h"

namespace irtrack::apps {

struct DatasetInputs {
  // The dataset's scenario.yaml; without one (frames and detections from
  // elsewhere, see LoadDatasetInputs), a default world: WGS84 gravity, the
  // light time and aberration on, no pose knowledge errors, the default
  // estimate: settings, terminal phase at 100 km.
  ScenarioFile scenario;
  bool has_scenario = true;
  std::vector<sim::SatelliteCamera> cameras;
  std::vector<Track> tracks;             // all cameras
  estimate::BurnoutEstimate burnout;     // combined over cameras
  std::vector<std::string> warnings;
};

// Reads DIR/scenario.yaml (or `scenario_path`), DIR/cameras.yaml, each
// camera's tracks.csv and burnout.yaml. A camera without tracks.csv is a
// warning (it is blind; the estimator then says whether the rest suffice).
// burnout_override_s >= 0 replaces the detected burn-out time.
// scenario_required = false (irtrack estimate): a directory without
// scenario.yaml is estimated from tracks.csv and cameras.yaml alone.
DatasetInputs LoadDatasetInputs(const std::filesystem::path& dir, const std::string& scenario_path,
                                double burnout_override_s, bool tracks_required = true,
                                bool scenario_required = true);

// One camera's burn-out and whether it was seen as the plume's flux drop
// (rather than only as the end of a track, which is a bound at best).
struct CameraBurnout {
  estimate::BurnoutEstimate burnout;
  bool from_flux_drop = false;
};

// The burn-out of the target from every camera's: the flux-drop estimates
// if there are any (else the track ends), those within 1 s + 5 sigma of
// their median (a camera whose target track broke can report a far-off
// time), combined by their inverse-variance mean.
estimate::BurnoutEstimate CombineBurnouts(const std::vector<CameraBurnout>& per_camera);
// A camera's burn-out from the detector's burnout.yaml; nullopt if it found none.
std::optional<CameraBurnout> ReadBurnoutYaml(const std::filesystem::path& path);

// A file beside an estimate: ("estimate.yaml", "_trajectory.csv") ->
// "estimate_trajectory.csv" in the same directory.
std::filesystem::path BesideEstimate(const std::filesystem::path& estimate_yaml, const std::string& suffix);
// "estimate.yaml" -> "estimate_observations.csv" beside it.
std::filesystem::path ObservationsPathFor(const std::filesystem::path& estimate_yaml);

std::string EstimateSummaryText(const estimate::EstimationResult& result);

// Re-simulates the truth from the dataset's scenario and evaluates a stored
// estimate; the Cramer-Rao bound uses the tracks' own covariances over the
// estimate's window (so the paper method is bounded by the same data).
estimate::Report EvaluateStoredEstimate(const DatasetInputs& inputs,
                                        const std::filesystem::path& estimate_yaml);

}  // namespace irtrack::apps
