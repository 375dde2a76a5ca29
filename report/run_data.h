// SPDX-License-Identifier: MIT
// What `irtrack report` reads from a run directory (apps/pipeline.h
// WriteRun: what `irtrack run SCENARIO --out DIR` writes) and the series it
// derives from it for the plots.
//
// Files read (every error names the file and what was expected):
//   scenario.yaml, cameras.yaml                   required
//   truth/trajectory.csv, truth/events.yaml       required (sim/truth_io.h)
//   <camera>/track.csv                            required per camera of cameras.yaml
//   <camera>/detections.csv, <camera>/tracks.csv  optional (a blind camera has none)
//   estimate.yaml (subpixel), estimate_paper.yaml at least one (estimate/estimate_io.h)
//   report.yaml, report_paper.yaml                optional, beside their estimate
//   run_summary.txt                               optional (the printed Table III)
//   estimate_boost.yaml                           optional (estimate/boost_run.h)
//
// Derived: the estimate's state propagated from its epoch with the
// estimator's own dynamics (estimate::MakeDynamics of the run's scenario,
// drag scaled by exp(q)) to the truth's sample times, its error against
// trajectory.csv, and the 1-sigma of each component from the 7x7 covariance
// of (state, q) carried along by the propagator's Jacobian (ceres::Jet):
// P(t) = Phi(t) P0 Phi(t)^T, Phi = d x(t) / d (x0, q).
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "apps/scenario_file.h"
#include "estimate/estimate_io.h"
#include "sim/ballistic_propagator.h"
#include "sim/satellite_camera.h"

namespace irtrack::report {

struct TruthSample {
  double t_s = 0.0;
  sim::Vector6<double> state_ecef = sim::Vector6<double>::Zero();  // [m, m/s]
  double lat_deg = 0.0, lon_deg = 0.0, alt_m = 0.0;
  std::string phase;
};
// truth/trajectory.csv (columns of sim/truth_io.h), in file order; times
// must increase.
std::vector<TruthSample> ReadTrajectoryCsv(const std::filesystem::path& path);

struct TruthEvent {
  double t_s = 0.0;
  double lat_deg = 0.0, lon_deg = 0.0, alt_m = 0.0;
};
struct TruthEvents {
  TruthEvent launch, burnout, impact;
};
TruthEvents ReadEventsYaml(const std::filesystem::path& path);

// One point of <camera>/track.csv, the true apparent track.
struct ApparentPoint {
  long long frame = 0;
  double t_s = 0.0;
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  // [px]
  bool visible = false;
};
std::vector<ApparentPoint> ReadApparentTrackCsv(const std::filesystem::path& path);

// A detection of detections.csv or tracks.csv (track_id -1 for detections.csv).
struct DetectedPoint {
  long long frame = 0;
  double t_s = 0.0;
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  // [px]
  long long track_id = -1;
};
std::vector<DetectedPoint> ReadDetectedPointsCsv(const std::filesystem::path& path);

struct CameraData {
  std::string id;
  int width_px = 0, height_px = 0;
  std::vector<ApparentPoint> truth_track;
  std::vector<DetectedPoint> detections;  // empty if detections.csv is absent
  std::vector<DetectedPoint> tracked;     // empty if tracks.csv is absent
  bool has_detections = false, has_tracks = false;
};

// The impact block of estimate.yaml.
struct StoredImpact {
  double time_s = 0.0;
  double lat_deg = 0.0, lon_deg = 0.0;
  double a_km = 0.0, b_km = 0.0, azimuth_deg = 0.0;  // 1-sigma ellipse
  double a90_km = 0.0, b90_km = 0.0;                 // 90 % ellipse
  double cep50_km = 0.0, cep90_km = 0.0;
};

// Figures of report.yaml the page shows (as written there).
struct StoredReport {
  bool usable = false;
  std::string failure;
  double impact_error_km = 0.0;
  double true_lat_deg = 0.0, true_lon_deg = 0.0;
};

// What the page draws of estimate_boost.yaml (the boost fit).
struct StoredBoost {
  bool usable = false;
  std::string failure;
  double launch_lat_deg = 0.0, launch_lon_deg = 0.0, launch_time_s = 0.0;
  double launch_a_km = 0.0, launch_b_km = 0.0, launch_azimuth_deg = 0.0;  // 1-sigma
  bool has_impact = false;
  double impact_lat_deg = 0.0, impact_lon_deg = 0.0;
  double impact_a_km = 0.0, impact_b_km = 0.0, impact_azimuth_deg = 0.0;  // 1-sigma
  double impact_cep50_km = 0.0;
};
// estimate_boost.yaml; throws naming the file and key on a bad value.
StoredBoost ReadBoostYaml(const std::filesystem::path& path);

struct MethodData {
  std::string method;  // subpixel | paper
  std::filesystem::path estimate_path;
  estimate::StoredEstimate estimate;
  std::optional<StoredImpact> impact;  // when usable
  std::optional<StoredReport> report;  // when report(_paper).yaml exists
};

struct RunData {
  std::filesystem::path dir;
  std::string scenario_name;
  apps::ScenarioFile scenario;
  std::vector<sim::SatelliteCamera> cameras;
  std::vector<TruthSample> truth;
  TruthEvents events;
  std::vector<CameraData> camera_data;  // in cameras.yaml order
  std::vector<MethodData> methods;      // subpixel first, then paper, where present
  std::string summary_text;             // run_summary.txt; empty when absent
  std::optional<StoredBoost> boost;     // estimate_boost.yaml, when present
};

// True if `dir` holds the files that make a run directory (truth/trajectory.csv
// and estimate.yaml or estimate_paper.yaml).
bool LooksLikeRunDir(const std::filesystem::path& dir);

// Reads a run directory; throws InputError (or ConfigError for a bad YAML
// value) naming the file and what was expected.
RunData ReadRunDir(const std::filesystem::path& dir);

// The estimate propagated along the truth's samples from the epoch to the
// earlier of the true and the predicted impact.
struct PropagatedEstimate {
  std::vector<double> t_s;
  std::vector<sim::Vector6<double>> state_ecef;
  std::vector<Eigen::Vector3d> position_error_m;    // estimate - truth, ECEF
  std::vector<Eigen::Vector3d> velocity_error_mps;
  std::vector<Eigen::Vector3d> position_sigma_m;    // 1-sigma per ECEF component
  std::vector<Eigen::Vector3d> velocity_sigma_mps;
};
PropagatedEstimate PropagateEstimate(const estimate::StoredEstimate& estimate, const sim::BallisticModel& dynamics,
                                     const std::vector<TruthSample>& truth, double end_s);

// The estimate state propagated to its own predicted impact time (the last
// point of the predicted ground track).
sim::Vector6<double> PropagateToTime(const estimate::StoredEstimate& estimate, const sim::BallisticModel& dynamics,
                                     double t_s);

// Points of the ellipse with semi-axes a, b (any unit) and the major axis at
// `azimuth_deg` clockwise from north, about (east0, north0): `count` + 1
// points, closed.
void EllipsePoints(double east0, double north0, double a, double b, double azimuth_deg, int count,
                   std::vector<double>* east, std::vector<double>* north);

// The Table III block of run_summary.txt ("Table III ..." then a header
// line and one line per quantity, fixed-width columns): cells sliced at the
// header's column starts. Empty header when the text has no Table III.
struct TextTable {
  std::string title;  // the "Table III (...)" line
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::string rest;  // the summary's other lines, as they are
};
TextTable ParseSummaryTable(const std::string& text, const std::string& file_name);

}  // namespace irtrack::report
