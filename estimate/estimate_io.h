// SPDX-License-Identifier: MIT
// Files of `irtrack estimate` and `irtrack evaluate`:
// (Tracks come from detect/dataset_io.h, which writes and reads tracks.csv.)
//   estimate.yaml              (write/read) method, epoch_s, state, covariance_names, covariance,
//                              rms_residual_px, iterations, converged, impact {time_s,
//                              sigma_time_s, lat_deg, lon_deg, ellipse {confidence, axes,
//                              a_km, b_km, azimuth_deg}, ellipse90, cep50_km, cep90_km}, ...
//                              (every key: docs/formats.md)
//   estimate_observations.csv  (write/read) the observations as fitted, with residuals
//   report.yaml                (write) the evaluation against the truth (with a
//                              boost: section for the boost fit when it ran)
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/detection.h"
#include "estimate/estimation_run.h"
#include "estimate/evaluation/report.h"

namespace irtrack::estimate {

std::string EstimateYaml(const EstimationResult& result);
std::string ObservationsCsv(const EstimationResult& result);

// What `irtrack evaluate` needs back from an estimate.
struct StoredEstimate {
  std::string method;
  bool usable = false;
  std::string failure;
  std::string window;
  double window_begin_s = 0.0;
  double window_end_s = 0.0;
  int num_observations = 0;
  double epoch_s = 0.0;
  BurnoutEstimate burnout;
  sim::Vector6<double> state = sim::Vector6<double>::Zero();
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
  double log_drag_factor = 0.0;
  Eigen::Matrix<double, 7, 7> full_covariance = Eigen::Matrix<double, 7, 7>::Zero();
  Eigen::Matrix<double, 7, 7> white_covariance = Eigen::Matrix<double, 7, 7>::Zero();
  ErrorModel error_model;  // cameras in the order of the file (as cameras.yaml)
  // pose_knowledge.consider_covariance (zero when the pose was exact).
  Eigen::Matrix<double, 7, 7> consider_covariance = Eigen::Matrix<double, 7, 7>::Zero();
  double rms_residual_px = 0.0;
  double rms_normalized = 0.0;
  double estimate_time_s = 0.0;
};
StoredEstimate ReadEstimateYaml(const std::filesystem::path& path);
// Observations of estimate_observations.csv, camera ids mapped to indices of `cameras`.
std::vector<Observation> ReadObservationsCsv(const std::filesystem::path& path,
                                             const std::vector<sim::SatelliteCamera>& cameras);

// `boost`, when set, adds the boost fit's figures as a `boost:` section.
std::string ReportYaml(const Report& report, const Report* boost = nullptr);

}  // namespace irtrack::estimate
