// SPDX-License-Identifier: MIT
#include "estimate/evaluation/report.h"

#include <Eigen/Dense>
#include <cmath>
#include <algorithm>
#include <cstdio>
#include <sstream>

#include "core/units.h"

namespace irtrack::estimate {

namespace {

std::string Cell(double value, int decimals) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.*f", decimals, value);
  return buffer;
}

// The predicted impact against the truth's: miss, time, Mahalanobis
// distance in the predicted ground covariance, the 90 % test.
void SetImpactErrors(const ImpactPrediction& p, const sim::FlightEvent& impact, Report* r) {
  const sim::Geodetic true_impact = sim::GeodeticFromEcef(impact.state.position_ecef);
  r->predicted_lat_deg = RadToDeg(p.geodetic.latitude_rad);
  r->predicted_lon_deg = RadToDeg(p.geodetic.longitude_rad);
  r->impact_error_km = sim::GeodesicInverse(p.geodetic, true_impact).distance_m / 1e3;
  r->impact_time_error_s = p.t_s - impact.state.t_s;
  const Eigen::Vector2d offset = EastNorthOffset(p.geodetic, impact.state.position_ecef);
  r->impact_mahalanobis2 = offset.dot(p.covariance_en.ldlt().solve(offset));
  r->inside_90 = r->impact_mahalanobis2 <= ChiSquareQuantile(2.0, 0.9);
  r->ellipse = p.ellipse;
}

}  // namespace

Report MakeReport(const sim::TruthTrajectory& truth, const EstimationResult& result,
                  const std::vector<Observation>& crlb_observations) {
  Report r;
  r.method = result.method;
  r.window = result.window;
  r.usable = result.IsUsable();
  r.failure = result.Failure();
  r.epoch_s = result.model.epoch_s;
  // The detected burn-out is when the cameras saw the flux drop: the light
  // left the target one light time (~0.125 s from GEO) earlier.
  double light_time_s = 0.0;
  if (!result.model.cameras.empty()) {
    const Eigen::Vector3d at_burnout = truth.StateAt(truth.BurnoutTime()).position_ecef;
    for (const sim::SatelliteCamera& c : result.model.cameras) {
      light_time_s += (c.position_ecef - at_burnout).norm() / kSpeedOfLight / result.model.cameras.size();
    }
  }
  r.burnout_error_s = result.burnout.t_s - light_time_s - truth.BurnoutTime();
  r.num_observations = result.estimate.summary.num_observations;
  r.rms_residual_px = result.estimate.summary.rms_residual_px;
  r.rms_normalized = result.estimate.summary.rms_normalized;
  r.estimate_time_s = result.run_time_s;
  r.truth_cd_scale = truth.cd_scale();
  const sim::TrajectoryState true_state = truth.StateAt(result.model.epoch_s);
  sim::Vector6<double> x_true;
  x_true << true_state.position_ecef, true_state.velocity_ecef;
  const sim::FlightEvent& impact = truth.Event("impact");
  const sim::Geodetic true_impact = sim::GeodeticFromEcef(impact.state.position_ecef);
  r.true_lat_deg = RadToDeg(true_impact.latitude_rad);
  r.true_lon_deg = RadToDeg(true_impact.longitude_rad);

  // The bound needs only the truth and the observations: it is reported
  // even when the estimate failed.
  if (!crlb_observations.empty()) {
    const Matrix7d crlb = CramerRaoBound(crlb_observations, result.model, x_true, result.drag_log_sigma);
    r.crlb_position_sigma_m = std::sqrt(crlb.topLeftCorner<3, 3>().trace());
    r.crlb_velocity_sigma_mps = std::sqrt(crlb.block<3, 3>(3, 3).trace());
    const ImpactPrediction at_truth =
        PredictImpact(result.model.epoch_s, x_true, 0.0, crlb, result.model.dynamics);
    if (at_truth.valid) {
      r.crlb_cep50_km = at_truth.ellipse.cep50_m / 1e3;
      r.crlb_cep90_km = at_truth.ellipse.cep90_m / 1e3;
    }
    if (!result.estimate.consider_covariance.isZero()) {
      const ImpactPrediction with_pose = PredictImpact(result.model.epoch_s, x_true, 0.0,
                                                       crlb + result.estimate.consider_covariance,
                                                       result.model.dynamics);
      if (with_pose.valid) r.crlb_with_pose_cep50_km = with_pose.ellipse.cep50_m / 1e3;
    }
    const ErrorModel& error_model = result.estimate.error_model;
    if (!error_model.IsWhite() && error_model.cameras.size() == result.model.cameras.size()) {
      const Matrix7d colored =
          CramerRaoBound(crlb_observations, result.model, x_true, result.drag_log_sigma, &error_model);
      const ImpactPrediction colored_impact =
          PredictImpact(result.model.epoch_s, x_true, 0.0, colored, result.model.dynamics);
      if (colored_impact.valid) r.crlb_correlated_cep50_km = colored_impact.ellipse.cep50_m / 1e3;
    }
  }
  std::vector<std::string> camera_ids;
  for (const sim::SatelliteCamera& c : result.model.cameras) camera_ids.push_back(c.id);
  r.error_model = DescribeErrorModel(result.estimate.error_model, camera_ids);
  if (!r.usable) return r;

  const sim::Vector6<double> e = result.estimate.state - x_true;
  r.position_error_m = e.head<3>();
  r.velocity_error_mps = e.tail<3>();
  r.nees = e.dot(result.estimate.covariance.ldlt().solve(e));
  const Eigen::Matrix<double, 6, 6> white = result.estimate.white_covariance.topLeftCorner<6, 6>();
  r.nees_white = white.isZero() ? r.nees : e.dot(white.ldlt().solve(e));
  SetImpactErrors(result.impact, impact, &r);
  return r;
}

Report MakeBoostReport(const sim::TruthTrajectory& truth, const BoostRunResult& result) {
  const BoostEstimate& e = result.estimate;
  Report r;
  r.method = "boost";
  r.window = "boost";
  r.usable = result.IsUsable();
  r.failure = result.Failure();
  r.has_launch = true;
  r.epoch_s = e.burnout_time_s;
  r.num_observations = e.summary.num_observations;
  r.rms_residual_px = e.summary.rms_residual_px;
  r.rms_normalized = e.summary.rms_normalized;
  r.estimate_time_s = result.run_time_s;
  r.truth_cd_scale = truth.cd_scale();
  r.error_model = "white, x " + Cell(e.summary.covariance_scale, 2) + " (reduced chi2)";
  const sim::FlightEvent& impact = truth.Event("impact");
  const sim::Geodetic true_impact = sim::GeodeticFromEcef(impact.state.position_ecef);
  r.true_lat_deg = RadToDeg(true_impact.latitude_rad);
  r.true_lon_deg = RadToDeg(true_impact.longitude_rad);
  if (!r.usable) return r;
  // The fitted cut-off (target time) against the truth's.
  r.burnout_error_s = e.burnout_time_s - truth.BurnoutTime();
  const sim::TrajectoryState& bo = truth.Event("burnout").state;
  sim::Vector6<double> x_true;
  x_true << bo.position_ecef, bo.velocity_ecef;
  const sim::Vector6<double> err = e.burnout_state - x_true;
  r.position_error_m = err.head<3>();
  r.velocity_error_mps = err.tail<3>();
  const Eigen::Matrix<double, 6, 6> p6 = e.burnout_covariance.topLeftCorner<6, 6>();
  r.nees = err.dot(p6.ldlt().solve(err));
  const Eigen::Matrix<double, 6, 6> c6 = e.burnout_crlb.topLeftCorner<6, 6>();
  r.nees_white = err.dot(c6.ldlt().solve(err));
  r.crlb_position_sigma_m = std::sqrt(c6.topLeftCorner<3, 3>().trace());
  r.crlb_velocity_sigma_mps = std::sqrt(c6.bottomRightCorner<3, 3>().trace());
  const sim::FlightEvent& launch = truth.Event("launch");
  const sim::Geodetic true_pad = sim::GeodeticFromEcef(launch.state.position_ecef);
  r.launch_point_error_m = sim::GeodesicInverse(e.launch, true_pad).distance_m;
  r.launch_time_error_s = e.launch_time_s - launch.state.t_s;
  const Eigen::Vector2d pad_offset = EastNorthOffset(e.launch, launch.state.position_ecef);
  r.launch_mahalanobis2 = pad_offset.dot(e.launch_covariance_en.ldlt().solve(pad_offset));
  r.launch_cep50_m = e.launch_ellipse.cep50_m;
  SetImpactErrors(e.impact, impact, &r);
  r.crlb_cep50_km = e.crlb_impact_ellipse.cep50_m / 1e3;
  r.crlb_cep90_km = e.crlb_impact_ellipse.cep90_m / 1e3;
  return r;
}


std::string ReportTable(const std::vector<Report>& reports, bool with_paper_column) {
  std::vector<std::string> header = {"quantity"};
  for (const Report& r : reports) header.push_back("irtrack " + r.method);
  if (with_paper_column) header.push_back("paper (published)");
  std::vector<std::vector<std::string>> rows;
  auto add = [&](const std::string& name, auto value_of, const std::string& paper) {
    std::vector<std::string> row = {name};
    for (const Report& r : reports) row.push_back(r.usable ? value_of(r) : "-");
    if (with_paper_column) row.push_back(paper);
    rows.push_back(row);
  };
  add("rms residual [px]", [](const Report& r) { return Cell(r.rms_residual_px, 3); },
      Cell(PaperTable3::kCostPx, 3) + " (cost)");
  add("impact error [km]", [](const Report& r) { return Cell(r.impact_error_km, 3); },
      Cell(PaperTable3::kImpactErrorKm, 3));
  add("x_e error [m]", [](const Report& r) { return Cell(r.position_error_m.x(), 1); }, Cell(PaperTable3::kXErrorM, 1));
  add("y_e error [m]", [](const Report& r) { return Cell(r.position_error_m.y(), 1); }, Cell(PaperTable3::kYErrorM, 1));
  add("z_e error [m]", [](const Report& r) { return Cell(r.position_error_m.z(), 1); }, "-");
  add("vx_e error [m/s]", [](const Report& r) { return Cell(r.velocity_error_mps.x(), 3); },
      Cell(PaperTable3::kVxErrorMps, 3));
  add("vy_e error [m/s]", [](const Report& r) { return Cell(r.velocity_error_mps.y(), 3); },
      Cell(PaperTable3::kVyErrorMps, 3));
  add("vz_e error [m/s]", [](const Report& r) { return Cell(r.velocity_error_mps.z(), 3); },
      Cell(PaperTable3::kThirdVelocityMps, 3) + " (unlabelled)");
  add("impact time error [s]", [](const Report& r) { return Cell(r.impact_time_error_s, 2); }, "-");
  add("CEP50 / CEP90 [km]",
      [](const Report& r) { return Cell(r.ellipse.cep50_m / 1e3, 3) + " / " + Cell(r.ellipse.cep90_m / 1e3, 3); }, "-");
  add("CRLB CEP50 [km]", [](const Report& r) { return Cell(r.crlb_cep50_km, 3); }, "-");
  add("error / CRLB CEP50", [](const Report& r) {
    return r.crlb_cep50_km > 0 ? Cell(r.impact_error_km / r.crlb_cep50_km, 2) : std::string("-"); }, "-");
  add("CRLB CEP50 + pose knowledge [km]", [](const Report& r) {
    return r.crlb_with_pose_cep50_km > 0 ? Cell(r.crlb_with_pose_cep50_km, 3) : std::string("-"); }, "-");
  add("CRLB CEP50, correlated model [km]", [](const Report& r) {
    return r.crlb_correlated_cep50_km > 0 ? Cell(r.crlb_correlated_cep50_km, 3) : std::string("-"); }, "-");
  add("state NEES (6 dof)", [](const Report& r) { return Cell(r.nees, 2); }, "-");
  add("state NEES, white model", [](const Report& r) { return Cell(r.nees_white, 2); }, "-");
  add("truth in 90% ellipse", [](const Report& r) { return std::string(r.inside_90 ? "yes" : "no"); }, "-");
  add("observations", [](const Report& r) { return std::to_string(r.num_observations); }, "-");
  add("burn-out error [s]", [](const Report& r) { return Cell(r.burnout_error_s, 3); }, "-");
  const bool any_launch = std::any_of(reports.begin(), reports.end(), [](const Report& r) { return r.has_launch; });
  if (any_launch) {
    add("launch point error [m]", [](const Report& r) {
      return r.has_launch ? Cell(r.launch_point_error_m, 0) : std::string("-"); }, "-");
    add("launch time error [s]", [](const Report& r) {
      return r.has_launch ? Cell(r.launch_time_error_s, 2) : std::string("-"); }, "-");
    add("launch CEP50 [m]", [](const Report& r) {
      return r.has_launch ? Cell(r.launch_cep50_m, 0) : std::string("-"); }, "-");
  }
  add("estimate time [s]", [](const Report& r) { return Cell(r.estimate_time_s, 3); }, "-");

  std::vector<size_t> width(header.size(), 0);
  for (size_t i = 0; i < header.size(); ++i) width[i] = header[i].size();
  for (const auto& row : rows) {
    for (size_t i = 0; i < row.size(); ++i) width[i] = std::max(width[i], row[i].size());
  }
  std::ostringstream out;
  auto line = [&](const std::vector<std::string>& cells) {
    for (size_t i = 0; i < cells.size(); ++i) {
      out << (i == 0 ? "" : "  ") << cells[i] << std::string(width[i] - cells[i].size(), ' ');
    }
    out << "\n";
  };
  line(header);
  for (const auto& row : rows) line(row);
  for (const Report& r : reports) {
    if (!r.usable) out << "irtrack " << r.method << " FAILED: " << r.failure << "\n";
  }
  return out.str();
}

}  // namespace irtrack::estimate
