// SPDX-License-Identifier: MIT
#include "apps/dataset_inputs.h"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <sstream>

#include "core/config_reader.h"
#include "core/error.h"
#include "core/units.h"
#include "detect/dataset_io.h"
#include "estimate/estimate_io.h"
#include "sim/truth_io.h"

namespace irtrack::apps {

namespace fs = std::filesystem;

std::optional<CameraBurnout> ReadBurnoutYaml(const fs::path& path) {
  const detect::BurnoutEstimate b = detect::ReadBurnoutYaml(path);
  if (!b.found) return std::nullopt;
  return CameraBurnout{{b.t_s, b.sigma_s}, b.method == "log_flux_step" || b.method == "subframe_flux"};
}

estimate::BurnoutEstimate CombineBurnouts(const std::vector<CameraBurnout>& per_camera) {
  IRTRACK_CHECK(!per_camera.empty()) << "no burn-out estimates";
  const bool any_drop = std::any_of(per_camera.begin(), per_camera.end(),
                                    [](const CameraBurnout& c) { return c.from_flux_drop; });
  std::vector<estimate::BurnoutEstimate> candidates;
  for (const CameraBurnout& c : per_camera) {
    if (c.from_flux_drop || !any_drop) candidates.push_back(c.burnout);
  }
  std::vector<double> times;
  for (const auto& b : candidates) times.push_back(b.t_s);
  std::sort(times.begin(), times.end());
  // Lower median: with two disagreeing cameras the earlier one wins, since a
  // broken track can only end (or restart) after the true burn-out.
  const double median = times[(times.size() - 1) / 2];
  double weight_sum = 0.0, sum = 0.0;
  for (const auto& b : candidates) {
    const double sigma = std::max(b.sigma_s, 1e-3);  // a zero sigma must not take all the weight
    if (std::abs(b.t_s - median) > 1.0 + 5.0 * sigma) continue;
    weight_sum += 1.0 / (sigma * sigma);
    sum += b.t_s / (sigma * sigma);
  }
  return {sum / weight_sum, 1.0 / std::sqrt(weight_sum)};
}

DatasetInputs LoadDatasetInputs(const fs::path& dir, const std::string& scenario_path,
                                double burnout_override_s, bool tracks_required, bool scenario_required) {
  if (!fs::is_directory(dir)) throw InputError(dir.string() + ": not a dataset directory");
  DatasetInputs in;
  const fs::path scenario = scenario_path.empty() ? dir / "scenario.yaml" : fs::path(scenario_path);
  if (!fs::exists(scenario)) {
    if (scenario_required || !scenario_path.empty()) {
      throw InputError(scenario.string() + ": missing (datasets written by irtrack carry their scenario; "
                       "give --scenario for others)");
    }
    in.has_scenario = false;
    in.scenario.sim.name = fs::absolute(dir).lexically_normal().filename().string();
    in.scenario.sim.epoch_utc = "2030-01-01T00:00:00Z";
  } else {
    in.scenario = LoadScenarioFile(scenario.string());
  }
  in.cameras = sim::ReadCamerasYaml(dir / "cameras.yaml");
  std::vector<CameraBurnout> burnouts;
  std::vector<std::string> without_burnout;  // burnout.yaml files that say found: false
  size_t track_count = 0;
  for (const sim::SatelliteCamera& camera : in.cameras) {
    const fs::path tracks = dir / camera.id / "tracks.csv";
    if (!fs::exists(tracks)) {
      if (tracks_required) in.warnings.push_back(tracks.string() + ": missing, camera " + camera.id + " is blind");
      continue;
    }
    for (Track& t : detect::ReadTracksCsv(tracks, camera.id)) {
      in.tracks.push_back(std::move(t));
      ++track_count;
    }
    const fs::path burnout = dir / camera.id / "burnout.yaml";
    if (fs::exists(burnout)) {
      if (const auto b = ReadBurnoutYaml(burnout)) {
        burnouts.push_back(*b);
      } else {
        in.warnings.push_back(burnout.string() + ": the detector found no burn-out in camera " + camera.id);
        without_burnout.push_back(burnout.string());
      }
    }
  }
  if (burnout_override_s >= 0.0) {
    in.burnout = estimate::BurnoutEstimate{burnout_override_s, 0.0};
  } else if (!burnouts.empty()) {
    in.burnout = CombineBurnouts(burnouts);
  } else if (tracks_required && !without_burnout.empty()) {
    std::string files;
    for (const std::string& f : without_burnout) files += (files.empty() ? "" : ", ") + f;
    throw InputError(dir.string() + ": no camera saw the burn-out (found: false in " + files + "; " +
                     std::to_string(track_count) + " track(s) in all): the estimate needs its time; give " +
                     "--burnout-s, or detect with settings that track the plume (irtrack detect --help)");
  } else if (tracks_required) {
    throw InputError(dir.string() + ": no <camera>/burnout.yaml found (run `irtrack detect`, or give --burnout-s)");
  }
  for (const std::string& w : in.warnings) std::cerr << "irtrack: warning: " << w << "\n";
  return in;
}

fs::path BesideEstimate(const fs::path& estimate_yaml, const std::string& suffix) {
  fs::path p = estimate_yaml;
  return p.replace_filename(p.stem().string() + suffix);
}

fs::path ObservationsPathFor(const fs::path& estimate_yaml) { return BesideEstimate(estimate_yaml, "_observations.csv"); }

std::string EstimateSummaryText(const estimate::EstimationResult& result) {
  std::ostringstream out;
  const estimate::EstimateSummary& s = result.estimate.summary;
  out << "method " << result.method << ", window " << result.window << " [" << result.window_begin_s << ", "
      << result.window_end_s << "] s, epoch " << result.model.epoch_s << " s (burn-out " << result.burnout.t_s
      << " +/- " << result.burnout.sigma_s << " s)\n";
  out << "  " << s.BriefReport() << "\n";
  if (result.IsUsable()) {
    const estimate::ImpactPrediction& p = result.impact;
    out << "  impact t = " << p.t_s << " s at (" << RadToDeg(p.geodetic.latitude_rad) << ", "
        << RadToDeg(p.geodetic.longitude_rad) << ") deg; 1-sigma ellipse " << p.ellipse.a_m / 1e3 << " x "
        << p.ellipse.b_m / 1e3 << " km at " << RadToDeg(p.ellipse.azimuth_rad) << " deg; CEP50 "
        << p.ellipse.cep50_m / 1e3 << " km, CEP90 " << p.ellipse.cep90_m / 1e3 << " km\n";
    out << "  estimate took " << result.run_time_s << " s\n";
  }
  return out.str();
}

estimate::Report EvaluateStoredEstimate(const DatasetInputs& in, const fs::path& estimate_yaml) {
  const estimate::StoredEstimate stored = estimate::ReadEstimateYaml(estimate_yaml);
  const sim::TruthTrajectory truth = sim::SimulateScenario(in.scenario.sim);
  estimate::EstimationResult result;
  result.method = stored.method;
  result.window = stored.window;
  result.window_begin_s = stored.window_begin_s;
  result.window_end_s = stored.window_end_s;
  result.burnout = stored.burnout;
  result.run_time_s = stored.estimate_time_s;
  // The pose the estimate was made with (the seed's knowledge errors).
  result.model.cameras = sim::KnownCameras(in.scenario.sim, in.cameras);
  result.model.dynamics = estimate::MakeDynamics(in.scenario.estimate, in.scenario.sim);
  result.model.los = estimate::MakeLosOptions(in.scenario.estimate, in.scenario.sim);
  result.model.epoch_s = stored.epoch_s;
  result.drag_log_sigma = in.scenario.estimate.solver.drag_log_sigma;
  result.estimate.method = stored.method;
  result.estimate.epoch_s = stored.epoch_s;
  result.estimate.summary.num_observations = stored.num_observations;
  if (stored.usable) {
    result.estimate.state = stored.state;
    result.estimate.covariance = stored.covariance;
    result.estimate.log_drag_factor = stored.log_drag_factor;
    result.estimate.full_covariance = stored.full_covariance;
    result.estimate.white_covariance = stored.white_covariance;
    result.estimate.error_model = stored.error_model;
    result.estimate.consider_covariance = stored.consider_covariance;
    result.estimate.summary.rms_residual_px = stored.rms_residual_px;
    result.estimate.summary.rms_normalized = stored.rms_normalized;
    result.impact = estimate::PredictImpact(stored.epoch_s, stored.state, stored.log_drag_factor,
                                            stored.full_covariance, result.model.dynamics);
  } else {
    result.estimate.summary.failure = stored.failure;
  }
  const std::vector<estimate::Observation> crlb_observations =
      estimate::SelectObservations(in.tracks, in.cameras, stored.window_begin_s, stored.window_end_s);
  return estimate::MakeReport(truth, result, crlb_observations);
}

}  // namespace irtrack::apps
