// SPDX-License-Identifier: MIT
#include "estimate/boost_run.h"

#include <yaml-cpp/yaml.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "core/error.h"
#include "core/units.h"
#include "core/version.h"
#include "estimate/boost_observations.h"
#include "estimate/yaml_emit.h"

namespace irtrack::estimate {

std::string BoostRunResult::Failure() const {
  if (!estimate.summary.IsUsable()) return estimate.summary.failure;
  if (!estimate.impact.valid) return "impact: " + estimate.impact.failure;
  return "";
}

BoostRunResult RunBoostEstimation(const std::vector<Track>& tracks,
                                  const std::vector<sim::SatelliteCamera>& cameras,
                                  const BurnoutEstimate& burnout, const EstimationConfig& config,
                                  const sim::Scenario& scenario) {
  const auto t0 = std::chrono::steady_clock::now();
  BoostRunResult result;
  result.burnout = burnout;
  result.cameras = cameras;
  std::vector<PlumeSight> shares;
  std::vector<double> body_flux;
  const std::vector<Observation> observations =
      SelectBoostObservations(tracks, cameras, burnout.t_s, config.boost, &shares, &body_flux);
  // A numerical dead end is a failed estimate, not a failed run.
  try {
    result.estimate = EstimateBoost(observations, shares, cameras, MakeLosOptions(config, scenario),
                                    MakeDynamics(config, scenario), burnout.t_s, burnout.sigma_s, config.boost);
  } catch (const RuntimeFailure& e) {
    result.estimate.summary.failure = e.what();
  }
  result.estimate.body_flux_e = body_flux;
  result.run_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

namespace {

void EmitNames(YAML::Emitter& out, const std::vector<std::string>& names) {
  out << YAML::Flow << YAML::BeginSeq;
  for (const std::string& n : names) out << n;
  out << YAML::EndSeq;
}

void EmitEllipse(YAML::Emitter& out, const GroundEllipse& e) {
  out << YAML::BeginMap;
  out << YAML::Key << "confidence" << YAML::Value << "1-sigma";
  out << YAML::Key << "semi_major_km" << YAML::Value << e.a_m / 1e3;
  out << YAML::Key << "semi_minor_km" << YAML::Value << e.b_m / 1e3;
  out << YAML::Key << "orientation_deg" << YAML::Value << RadToDeg(e.azimuth_rad);
  out << YAML::Key << "cep50_km" << YAML::Value << e.cep50_m / 1e3;
  out << YAML::Key << "cep90_km" << YAML::Value << e.cep90_m / 1e3;
  out << YAML::EndMap;
}

}  // namespace

std::string BoostYaml(const BoostRunResult& result) {
  const BoostEstimate& e = result.estimate;
  const BoostSummary& s = e.summary;
  YAML::Emitter out;
  out.SetDoublePrecision(15);
  out << YAML::BeginMap;
  out << YAML::Key << "schema_version" << YAML::Value << 1;
  out << YAML::Key << "irtrack_version" << YAML::Value << kVersion;
  out << YAML::Key << "model" << YAML::Value << "boost";
  out << YAML::Key << "usable" << YAML::Value << result.IsUsable();
  if (!result.IsUsable()) out << YAML::Key << "failure" << YAML::Value << result.Failure();
  out << YAML::Key << "burnout_detected" << YAML::Value << YAML::BeginMap << YAML::Key << "t_s" << YAML::Value
      << result.burnout.t_s << YAML::Key << "sigma_s" << YAML::Value << result.burnout.sigma_s << YAML::EndMap;
  out << YAML::Key << "num_observations" << YAML::Value << s.num_observations;
  out << YAML::Key << "observations_per_camera" << YAML::Value << YAML::BeginMap;
  for (size_t c = 0; c < result.cameras.size() && c < s.observations_per_camera.size(); ++c) {
    out << YAML::Key << result.cameras[c].id << YAML::Value << s.observations_per_camera[c];
  }
  out << YAML::EndMap;
  out << YAML::Key << "estimate_time_s" << YAML::Value << result.run_time_s;
  out << YAML::Key << "fit" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "converged" << YAML::Value << s.converged;
  out << YAML::Key << "iterations" << YAML::Value << s.iterations;
  out << YAML::Key << "rms_residual_px" << YAML::Value << s.rms_residual_px;
  out << YAML::Key << "rms_normalized" << YAML::Value << s.rms_normalized;
  out << YAML::Key << "reduced_chi2" << YAML::Value << s.reduced_chi2;
  out << YAML::Key << "num_plume_axes" << YAML::Value << s.num_plume_axes;
  out << YAML::Key << "plume_axis_rms_normalized" << YAML::Value << s.plume_axis_rms_normalized;
  out << YAML::Key << "covariance_scale" << YAML::Value << s.covariance_scale;
  out << YAML::Key << "correlation_time_samples" << YAML::Value << s.correlation_time_samples;
  out << YAML::Key << "camera_sigma_scale" << YAML::Value << YAML::BeginMap;
  for (size_t c = 0; c < result.cameras.size() && c < s.camera_sigma_scale.size(); ++c) {
    out << YAML::Key << result.cameras[c].id << YAML::Value << s.camera_sigma_scale[c];
  }
  out << YAML::EndMap;
  out << YAML::Key << "reciprocal_condition" << YAML::Value << s.reciprocal_condition;
  out << YAML::Key << "solve_time_s" << YAML::Value << s.solve_time_s;
  out << YAML::Key << "message" << YAML::Value << s.message;
  out << YAML::EndMap;
  if (s.IsUsable()) {
    std::vector<std::string> names(BoostParamNames().begin(), BoostParamNames().end());
    out << YAML::Key << "reference_point" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "latitude_deg" << YAML::Value << RadToDeg(e.model.reference.latitude_rad);
    out << YAML::Key << "longitude_deg" << YAML::Value << RadToDeg(e.model.reference.longitude_rad);
    out << YAML::Key << "height_m" << YAML::Value << e.model.pad_height_m;
    out << YAML::EndMap;
    out << YAML::Key << "kick_duration_s" << YAML::Value << e.model.kick_duration_s;
    out << YAML::Key << "plume_reference_height_m" << YAML::Value << e.model.plume_reference_height_m;
    out << YAML::Key << "parameters" << YAML::Value << YAML::BeginMap;
    for (int i = 0; i < kNumBoostParams; ++i) {
      out << YAML::Key << names[static_cast<size_t>(i)] << YAML::Value << YAML::Flow << YAML::BeginMap
          << YAML::Key << "value" << YAML::Value << e.parameters[i] << YAML::Key << "sigma" << YAML::Value
          << std::sqrt(std::max(0.0, e.covariance(i, i))) << YAML::EndMap;
    }
    out << YAML::EndMap;
    out << YAML::Key << "parameter_covariance_names" << YAML::Value;
    EmitNames(out, names);
    out << YAML::Key << "parameter_covariance" << YAML::Value;
    EmitMatrix(out, e.covariance);
    out << YAML::Key << "launch" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "latitude_deg" << YAML::Value << RadToDeg(e.launch.latitude_rad);
    out << YAML::Key << "longitude_deg" << YAML::Value << RadToDeg(e.launch.longitude_rad);
    out << YAML::Key << "height_m" << YAML::Value << e.launch.height_m;
    out << YAML::Key << "time_s" << YAML::Value << e.launch_time_s;
    out << YAML::Key << "time_sigma_s" << YAML::Value << e.launch_time_sigma_s;
    out << YAML::Key << "covariance_en_m2" << YAML::Value;
    EmitMatrix(out, e.launch_covariance_en);
    out << YAML::Key << "ellipse" << YAML::Value;
    EmitEllipse(out, e.launch_ellipse);
    out << YAML::EndMap;
    out << YAML::Key << "burnout" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "time_s" << YAML::Value << e.burnout_time_s;
    out << YAML::Key << "time_sigma_s" << YAML::Value << e.burnout_time_sigma_s;
    out << YAML::Key << "frame" << YAML::Value << "ECEF (WGS84)";
    out << YAML::Key << "position_m" << YAML::Value;
    EmitSeq(out, e.burnout_state.data(), 3);
    out << YAML::Key << "velocity_mps" << YAML::Value;
    EmitSeq(out, e.burnout_state.data() + 3, 3);
    out << YAML::Key << "covariance_names" << YAML::Value;
    EmitNames(out, {"x_m", "y_m", "z_m", "vx_mps", "vy_mps", "vz_mps", "ln_beta"});
    out << YAML::Key << "covariance" << YAML::Value;
    EmitMatrix(out, e.burnout_covariance);
    out << YAML::Key << "crlb" << YAML::Value;
    EmitMatrix(out, e.burnout_crlb);
    out << YAML::EndMap;
    if (e.impact.valid) {
      out << YAML::Key << "impact" << YAML::Value << YAML::BeginMap;
      out << YAML::Key << "time_s" << YAML::Value << e.impact.t_s;
      out << YAML::Key << "time_sigma_s" << YAML::Value << e.impact.sigma_t_s;
      out << YAML::Key << "latitude_deg" << YAML::Value << RadToDeg(e.impact.geodetic.latitude_rad);
      out << YAML::Key << "longitude_deg" << YAML::Value << RadToDeg(e.impact.geodetic.longitude_rad);
      out << YAML::Key << "covariance_en_m2" << YAML::Value;
      EmitMatrix(out, e.impact.covariance_en);
      out << YAML::Key << "ellipse" << YAML::Value;
      EmitEllipse(out, e.impact.ellipse);
      out << YAML::Key << "crlb_ellipse" << YAML::Value;
      EmitEllipse(out, e.crlb_impact_ellipse);
      out << YAML::EndMap;
    }
    out << YAML::Key << "body_flux_e" << YAML::Value << YAML::BeginMap;
    for (size_t c = 0; c < result.cameras.size() && c < e.body_flux_e.size(); ++c) {
      out << YAML::Key << result.cameras[c].id << YAML::Value << e.body_flux_e[c];
    }
    out << YAML::EndMap;
  }
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

std::string BoostObservationsCsv(const BoostRunResult& result) {
  const BoostEstimate& e = result.estimate;
  std::ostringstream out;
  out << "camera_id,t_s,u_px,v_px,sigma_u_px,sigma_v_px,flux_e,plume_share,residual_u_px,residual_v_px,"
         "plume_depth\n";
  char line[512];
  for (size_t i = 0; i < e.observations.size(); ++i) {
    const Observation& o = e.observations[i];
    const Eigen::Vector2d r = i < e.residuals_px.size() ? e.residuals_px[i] : Eigen::Vector2d(NAN, NAN);
    std::snprintf(line, sizeof(line), "%s,%.6f,%.6f,%.6f,%.6f,%.6f,%.6g,%.6f,%.6f,%.6f,%.6f\n",
                  result.cameras[static_cast<size_t>(o.camera_index)].id.c_str(), o.t_s, o.pixel.x(), o.pixel.y(),
                  std::sqrt(o.covariance(0, 0)), std::sqrt(o.covariance(1, 1)), o.flux_e, e.plume_share[i].share, r.x(),
                  r.y(), e.plume_share[i].depth);
    out << line;
  }
  return out.str();
}

std::string BoostSummaryText(const BoostRunResult& result) {
  const BoostEstimate& e = result.estimate;
  std::ostringstream out;
  char line[512];
  if (!result.IsUsable()) {
    out << "  boost: FAILED: " << result.Failure() << "\n";
    return out.str();
  }
  std::snprintf(line, sizeof(line),
                "  boost: %d observations, rms %.3f px (%.2f sigma), %d iterations, %.2f s; launch %.4f, %.4f deg "
                "at t = %.2f +/- %.2f s (CEP50 %.3f km); burn-out %.3f +/- %.3f s; impact %.4f, %.4f deg, CEP50 "
                "%.2f km (CRLB %.2f km)\n",
                e.summary.num_observations, e.summary.rms_residual_px, e.summary.rms_normalized,
                e.summary.iterations, result.run_time_s, RadToDeg(e.launch.latitude_rad),
                RadToDeg(e.launch.longitude_rad), e.launch_time_s, e.launch_time_sigma_s,
                e.launch_ellipse.cep50_m / 1e3, e.burnout_time_s, e.burnout_time_sigma_s,
                RadToDeg(e.impact.geodetic.latitude_rad), RadToDeg(e.impact.geodetic.longitude_rad),
                e.impact.ellipse.cep50_m / 1e3, e.crlb_impact_ellipse.cep50_m / 1e3);
  out << line;
  if (!e.summary.burnout_note.empty()) out << "  boost: note: " << e.summary.burnout_note << "\n";
  return out.str();
}

}  // namespace irtrack::estimate
