// SPDX-License-Identifier: MIT
#include "apps/estimate_exports.h"

#include <string>
#include <vector>

#include "apps/dataset_inputs.h"
#include "core/output_dir.h"
#include "core/utc_time.h"
#include "estimate/estimation_config.h"
#include "estimate/trajectory_export.h"

namespace irtrack::apps {

namespace fs = std::filesystem;

namespace {

const char* const kSuffixes[] = {"_trajectory.csv", "_trajectory.oem", "_impact.geojson", "_impact.kml"};

void RemoveStale(const fs::path& estimate_yaml) {
  std::error_code ec;
  for (const char* suffix : kSuffixes) fs::remove(BesideEstimate(estimate_yaml, suffix), ec);
}

void Write(const fs::path& estimate_yaml, const ScenarioFile& scenario, const std::string& method,
           const std::vector<estimate::TrajectorySample>& samples,
           const std::vector<estimate::GroundRegion>& regions) {
  const UtcTime epoch = ParseUtc(scenario.sim.epoch_utc, "scenario.epoch_utc");
  const std::string title = scenario.sim.name + " (" + method + ")";
  estimate::OemHeader header;
  header.object_name = scenario.sim.name;
  header.object_id = scenario.sim.name + "/" + method;
  header.comment = "irtrack " + method + " estimate: the fitted trajectory from its epoch to the predicted impact";
  WriteFileAtomically(BesideEstimate(estimate_yaml, "_trajectory.csv"), estimate::TrajectoryCsv(samples, epoch));
  WriteFileAtomically(BesideEstimate(estimate_yaml, "_trajectory.oem"), estimate::OemText(samples, epoch, header));
  WriteFileAtomically(BesideEstimate(estimate_yaml, "_impact.geojson"), estimate::RegionsGeoJson(regions, epoch, title));
  WriteFileAtomically(BesideEstimate(estimate_yaml, "_impact.kml"), estimate::RegionsKml(regions, epoch, title));
}

}  // namespace

void WriteEstimateExports(const fs::path& estimate_yaml, const ScenarioFile& scenario,
                          const estimate::EstimationResult& result) {
  if (!result.IsUsable()) {
    RemoveStale(estimate_yaml);
    return;
  }
  Write(estimate_yaml, scenario, result.method, estimate::SampleEstimatedTrajectory(result),
        {estimate::ImpactRegion(result.impact)});
}

void WriteBoostExports(const fs::path& estimate_yaml, const ScenarioFile& scenario,
                       const estimate::BoostRunResult& result) {
  if (!result.IsUsable()) {
    RemoveStale(estimate_yaml);
    return;
  }
  const estimate::BoostEstimate& e = result.estimate;
  // From the fitted burn-out state, with the dynamics its impact was predicted with.
  const std::vector<estimate::TrajectorySample> samples = estimate::SampleTrajectory(
      estimate::MakeDynamics(scenario.estimate, scenario.sim), e.burnout_time_s, e.burnout_state, 0.0,
      e.burnout_covariance, e.impact.t_s, 1.0);
  estimate::GroundRegion launch;
  launch.name = "launch";
  launch.centre = e.launch;
  launch.covariance_en = e.launch_covariance_en;
  launch.t_s = e.launch_time_s;
  launch.sigma_t_s = e.launch_time_sigma_s;
  Write(estimate_yaml, scenario, "boost", samples, {launch, estimate::ImpactRegion(e.impact)});
}

}  // namespace irtrack::apps
