// SPDX-License-Identifier: MIT
#include "estimate/estimate_io.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>

#include "core/config_reader.h"
#include "core/csv.h"
#include "core/error.h"
#include "core/units.h"
#include "core/version.h"
#include "estimate/yaml_emit.h"

namespace irtrack::estimate {

namespace fs = std::filesystem;

namespace {

// `key` of `r` as a 7x7 matrix (7 rows of 7 numbers; missing is an error).
void ReadMatrix7(const ConfigReader& r, const char* key, Matrix7d* m) {
  const YAML::Node node = r.node()[key];
  if (!node || !node.IsSequence() || node.size() != 7) r.Fail(key, "must be 7 rows of 7 numbers");
  for (int i = 0; i < 7; ++i) {
    if (!node[i].IsSequence() || node[i].size() != 7) r.Fail(key, "must be 7 rows of 7 numbers");
    for (int j = 0; j < 7; ++j) (*m)(i, j) = node[i][j].as<double>();
  }
}

}  // namespace

std::string EstimateYaml(const EstimationResult& result) {
  const TrajectoryEstimate& e = result.estimate;
  const EstimateSummary& s = e.summary;
  YAML::Emitter out;
  out.SetDoublePrecision(15);
  out << YAML::BeginMap;
  out << YAML::Key << "schema_version" << YAML::Value << 1;
  out << YAML::Key << "irtrack_version" << YAML::Value << kVersion;
  out << YAML::Key << "method" << YAML::Value << result.method;
  out << YAML::Key << "usable" << YAML::Value << result.IsUsable();
  if (!result.IsUsable()) out << YAML::Key << "failure" << YAML::Value << result.Failure();
  out << YAML::Key << "converged" << YAML::Value << s.converged;
  out << YAML::Key << "iterations" << YAML::Value << s.iterations;
  out << YAML::Key << "window" << YAML::Value << result.window;
  out << YAML::Key << "window_begin_s" << YAML::Value << result.window_begin_s;
  out << YAML::Key << "window_end_s" << YAML::Value << result.window_end_s;
  out << YAML::Key << "burnout" << YAML::Value << YAML::BeginMap << YAML::Key << "t_s" << YAML::Value
      << result.burnout.t_s << YAML::Key << "sigma_s" << YAML::Value << result.burnout.sigma_s << YAML::EndMap;
  out << YAML::Key << "epoch_s" << YAML::Value << result.model.epoch_s;
  out << YAML::Key << "num_observations" << YAML::Value << s.num_observations;
  out << YAML::Key << "observations_per_camera" << YAML::Value << YAML::BeginMap;
  for (size_t c = 0; c < result.model.cameras.size() && c < s.observations_per_camera.size(); ++c) {
    out << YAML::Key << result.model.cameras[c].id << YAML::Value << s.observations_per_camera[c];
  }
  out << YAML::EndMap;
  out << YAML::Key << "estimate_time_s" << YAML::Value << result.run_time_s;
  if (result.IsUsable()) {
    out << YAML::Key << "rms_residual_px" << YAML::Value << s.rms_residual_px;
    out << YAML::Key << "rms_normalized" << YAML::Value << s.rms_normalized;
    // > 1: the residuals' robust spread [detector sigmas], by which the
    // Huber threshold was multiplied (a systematic error; 1: not widened).
    out << YAML::Key << "robust_scale" << YAML::Value << s.robust_scale;
    out << YAML::Key << "reciprocal_condition" << YAML::Value << s.reciprocal_condition;
    out << YAML::Key << "state" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "frame" << YAML::Value << "ECEF (WGS84)";
    out << YAML::Key << "position_m" << YAML::Value;
    EmitSeq(out, e.state.data(), 3);
    out << YAML::Key << "velocity_mps" << YAML::Value;
    EmitSeq(out, e.state.data() + 3, 3);
    out << YAML::EndMap;
    // Each matrix's rows and columns, in order (docs/formats.md).
    out << YAML::Key << "covariance_names" << YAML::Value << YAML::Flow
        << std::vector<std::string>{"x_m", "y_m", "z_m", "vx_mps", "vy_mps", "vz_mps"};
    out << YAML::Key << "covariance" << YAML::Value;
    EmitMatrix(out, e.covariance);
    // The drag factor (drag = exp(q) x the model's) and the joint 7x7
    // covariance of (state, q); q's row and column are zero when the
    // ballistic coefficient was not estimated.
    out << YAML::Key << "drag" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "estimated" << YAML::Value << (e.full_covariance(6, 6) > 0.0);
    out << YAML::Key << "log_factor" << YAML::Value << e.log_drag_factor;
    out << YAML::Key << "log_factor_sigma" << YAML::Value << std::sqrt(std::max(0.0, e.full_covariance(6, 6)));
    if (result.model.dynamics.drag.enabled && result.model.dynamics.drag.cd.size() == 1) {
      const double beta = result.model.dynamics.drag.mass_kg /
                          (result.model.dynamics.drag.cd[0] * result.model.dynamics.drag.reference_area_m2);
      out << YAML::Key << "ballistic_coefficient_kgpm2" << YAML::Value << beta / std::exp(e.log_drag_factor);
    }
    out << YAML::EndMap;
    out << YAML::Key << "full_covariance_names" << YAML::Value << YAML::Flow
        << std::vector<std::string>{"x_m", "y_m", "z_m", "vx_mps", "vy_mps", "vz_mps", "ln_drag_factor"};
    out << YAML::Key << "full_covariance" << YAML::Value;
    EmitMatrix(out, e.full_covariance);
    // The centroid error model the fit used (estimate/error_model.h) and,
    // for comparison, the covariance a white model would have given.
    out << YAML::Key << "error_model" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "kind" << YAML::Value << (e.error_model.IsWhite() ? "white" : "gauss_markov");
    if (!e.error_model.IsWhite()) {
      // [s] the model's normal points (0: per observation).
      out << YAML::Key << "normal_point_s" << YAML::Value << e.error_model.normal_point_s;
      out << YAML::Key << "cameras" << YAML::Value << YAML::BeginSeq;
      for (size_t c = 0; c < e.error_model.cameras.size(); ++c) {
        out << YAML::BeginMap << YAML::Key << "id" << YAML::Value
            << (c < result.model.cameras.size() ? result.model.cameras[c].id : std::to_string(c));
        // Axes of the whitened residual along and across the image motion.
        for (int axis = 0; axis < 2; ++axis) {
          const AxisErrorModel& m = e.error_model.cameras[c].axis(axis);
          out << YAML::Key << (axis == 0 ? "along" : "across") << YAML::Value << YAML::Flow << YAML::BeginMap
              << YAML::Key << "white_sigma" << YAML::Value << std::sqrt(m.white_variance) << YAML::Key
              << "correlated_sigma" << YAML::Value << std::sqrt(m.correlated_variance) << YAML::Key
              << "correlation_time_s" << YAML::Value << m.correlation_time_s << YAML::EndMap;
        }
        out << YAML::EndMap;
      }
      out << YAML::EndSeq;
      out << YAML::Key << "white_covariance" << YAML::Value;
      EmitMatrix(out, e.white_covariance);
    }
    out << YAML::EndMap;
    // The cameras' pose knowledge the covariance considers
    // (estimate/consider.h): its sigmas and what it adds to the position
    // sigma at the epoch (rms over the three axes).
    bool considered = false;
    for (const CameraKnowledge& k : result.knowledge) considered = considered || !k.IsExact();
    out << YAML::Key << "pose_knowledge" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "considered" << YAML::Value << considered;
    if (considered) {
      out << YAML::Key << "cameras" << YAML::Value << YAML::BeginSeq;
      for (size_t c = 0; c < result.knowledge.size() && c < result.model.cameras.size(); ++c) {
        out << YAML::Flow << YAML::BeginMap << YAML::Key << "id" << YAML::Value << result.model.cameras[c].id
            << YAML::Key << "pointing_sigma_urad" << YAML::Value << result.knowledge[c].pointing_sigma_rad * 1e6
            << YAML::Key << "position_sigma_m" << YAML::Value << result.knowledge[c].position_sigma_m
            << YAML::EndMap;
      }
      out << YAML::EndSeq;
      out << YAML::Key << "added_position_sigma_m" << YAML::Value
          << std::sqrt(std::max(0.0, e.consider_covariance.topLeftCorner<3, 3>().trace() / 3.0));
      out << YAML::Key << "added_velocity_sigma_mps" << YAML::Value
          << std::sqrt(std::max(0.0, e.consider_covariance.block<3, 3>(3, 3).trace() / 3.0));
      // Included in covariance, full_covariance and white_covariance already.
      out << YAML::Key << "consider_covariance" << YAML::Value;
      EmitMatrix(out, e.consider_covariance);
    }
    out << YAML::EndMap;
    const ImpactPrediction& p = result.impact;
    const double k90 = std::sqrt(ChiSquareQuantile(2.0, 0.9));
    out << YAML::Key << "impact" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "time_s" << YAML::Value << p.t_s;
    out << YAML::Key << "sigma_time_s" << YAML::Value << p.sigma_t_s;
    out << YAML::Key << "lat_deg" << YAML::Value << RadToDeg(p.geodetic.latitude_rad);
    out << YAML::Key << "lon_deg" << YAML::Value << RadToDeg(p.geodetic.longitude_rad);
    out << YAML::Key << "ellipse" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "confidence" << YAML::Value << "1-sigma";
    out << YAML::Key << "axes" << YAML::Value
        << "a_km, b_km: semi-major and semi-minor axes; azimuth_deg: of the major axis, clockwise from north, [0, 180)";
    out << YAML::Key << "a_km" << YAML::Value << p.ellipse.a_m / 1e3;
    out << YAML::Key << "b_km" << YAML::Value << p.ellipse.b_m / 1e3;
    out << YAML::Key << "azimuth_deg" << YAML::Value << RadToDeg(p.ellipse.azimuth_rad);
    out << YAML::EndMap;
    out << YAML::Key << "ellipse90" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "a_km" << YAML::Value << k90 * p.ellipse.a_m / 1e3;
    out << YAML::Key << "b_km" << YAML::Value << k90 * p.ellipse.b_m / 1e3;
    out << YAML::Key << "azimuth_deg" << YAML::Value << RadToDeg(p.ellipse.azimuth_rad);
    out << YAML::EndMap;
    out << YAML::Key << "cep50_km" << YAML::Value << p.ellipse.cep50_m / 1e3;
    out << YAML::Key << "cep90_km" << YAML::Value << p.ellipse.cep90_m / 1e3;
    out << YAML::EndMap;
  }
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

std::string ObservationsCsv(const EstimationResult& result) {
  CsvWriter csv({"camera_id", "t_s", "u_px", "v_px", "cov_uu_px2", "cov_uv_px2", "cov_vv_px2",
                 "residual_u_px", "residual_v_px"});
  const TrajectoryEstimate& e = result.estimate;
  for (size_t i = 0; i < e.observations.size(); ++i) {
    const Observation& o = e.observations[i];
    const Eigen::Vector2d r = i < e.residuals_px.size() ? e.residuals_px[i] : Eigen::Vector2d::Constant(std::nan(""));
    csv.Add(result.model.cameras[static_cast<size_t>(o.camera_index)].id).Add(o.t_s, 12)
        .Add(o.pixel.x(), 10).Add(o.pixel.y(), 10).Add(o.covariance(0, 0), 8).Add(o.covariance(0, 1), 8)
        .Add(o.covariance(1, 1), 8).Add(r.x(), 8).Add(r.y(), 8);
    csv.EndRow();
  }
  return csv.text();
}

StoredEstimate ReadEstimateYaml(const fs::path& path) {
  if (!fs::exists(path)) throw InputError(path.string() + ": missing (run `irtrack estimate` first)");
  const ConfigReader r = ConfigReader::FromFile(path.string());
  StoredEstimate s;
  r.Integer("schema_version", 1, 1);
  s.method = r.Choice("method", {"subpixel", "paper"});
  s.usable = r.Bool("usable");
  s.window = r.StringOr("window", "");
  s.window_begin_s = r.Number("window_begin_s", -1e9, 1e9);
  s.window_end_s = r.Number("window_end_s", -1e9, 1e9);
  s.num_observations = static_cast<int>(r.IntegerOr("num_observations", 0, 0, 1LL << 40));
  s.epoch_s = r.Number("epoch_s", -1e9, 1e9);
  if (const auto b = r.OptionalMap("burnout")) {
    s.burnout.t_s = b->Number("t_s", -1e9, 1e9);
    s.burnout.sigma_s = b->Number("sigma_s", 0.0, 1e9);
  }
  if (!s.usable) {
    s.failure = r.StringOr("failure", "unknown");
    return s;
  }
  s.rms_residual_px = r.Number("rms_residual_px", 0.0, 1e9);
  s.rms_normalized = r.NumberOr("rms_normalized", 0.0, 0.0, 1e9);
  s.estimate_time_s = r.NumberOr("estimate_time_s", 0.0, 0.0, 1e9);
  const ConfigReader state = r.Map("state");
  const std::vector<double> p = state.Numbers("position_m", 3, -1e9, 1e9);
  const std::vector<double> v = state.Numbers("velocity_mps", 3, -1e6, 1e6);
  s.state << p[0], p[1], p[2], v[0], v[1], v[2];
  const YAML::Node cov = r.node()["covariance"];
  if (!cov || !cov.IsSequence() || cov.size() != 6) r.Fail("covariance", "must be 6 rows of 6 numbers");
  for (int i = 0; i < 6; ++i) {
    if (!cov[i].IsSequence() || cov[i].size() != 6) r.Fail("covariance", "must be 6 rows of 6 numbers");
    for (int j = 0; j < 6; ++j) s.covariance(i, j) = cov[i][j].as<double>();
  }
  s.full_covariance.topLeftCorner<6, 6>() = s.covariance;
  if (const auto drag = r.OptionalMap("drag")) s.log_drag_factor = drag->NumberOr("log_factor", 0.0, -50.0, 50.0);
  if (r.node()["full_covariance"]) ReadMatrix7(r, "full_covariance", &s.full_covariance);
  s.white_covariance = s.full_covariance;
  if (const auto pk = r.OptionalMap("pose_knowledge")) {
    if (pk->node()["consider_covariance"]) ReadMatrix7(*pk, "consider_covariance", &s.consider_covariance);
  }
  if (const auto em = r.OptionalMap("error_model")) {
    if (em->Choice("kind", {"white", "gauss_markov"}) == "gauss_markov") {
      s.error_model.normal_point_s = em->NumberOr("normal_point_s", 0.0, 0.0, 3600.0);
      for (const ConfigReader& c : em->MapList("cameras")) {
        c.String("id");
        auto read_axis = [](const ConfigReader& r) {
          AxisErrorModel m;
          m.white_variance = std::pow(r.Number("white_sigma", 0.0, 1e6), 2);
          m.correlated_variance = std::pow(r.Number("correlated_sigma", 0.0, 1e6), 2);
          m.correlation_time_s = r.Number("correlation_time_s", 1e-6, 1e9);
          m.pairs = 1;
          return m;
        };
        // Files before the along/across axes hold one model for both.
        const auto along = c.OptionalMap("along");
        s.error_model.cameras.push_back(along ? CameraErrorModel{read_axis(*along), read_axis(c.Map("across"))}
                                              : CameraErrorModel::Isotropic(read_axis(c)));
      }
      ReadMatrix7(*em, "white_covariance", &s.white_covariance);
    }
  }
  return s;
}

std::vector<Observation> ReadObservationsCsv(const fs::path& path,
                                             const std::vector<sim::SatelliteCamera>& cameras) {
  const CsvTable table = CsvTable::Read(path);
  const size_t c_cam = table.Column("camera_id"), c_t = table.Column("t_s"), c_u = table.Column("u_px"),
               c_v = table.Column("v_px"), c_uu = table.Column("cov_uu_px2"), c_uv = table.Column("cov_uv_px2"),
               c_vv = table.Column("cov_vv_px2");
  std::vector<Observation> out;
  for (size_t i = 0; i < table.rows(); ++i) {
    Observation o;
    const std::string& id = table.Text(i, c_cam);
    const auto it = std::find_if(cameras.begin(), cameras.end(),
                                 [&](const sim::SatelliteCamera& c) { return c.id == id; });
    if (it == cameras.end()) {
      throw InputError(path.string() + ":" + std::to_string(i + 2) + ": unknown camera '" + id + "'");
    }
    o.camera_index = static_cast<int>(it - cameras.begin());
    o.t_s = table.Number(i, c_t);
    o.pixel = {table.Number(i, c_u), table.Number(i, c_v)};
    o.covariance << table.Number(i, c_uu), table.Number(i, c_uv), table.Number(i, c_uv), table.Number(i, c_vv);
    out.push_back(o);
  }
  AssignMotionAxes(&out);  // the axes a fitted error model is on, from the same pixels
  return out;
}

std::string ReportYaml(const Report& r, const Report* boost) {
  YAML::Emitter out;
  out.SetDoublePrecision(10);
  out << YAML::BeginMap;
  out << YAML::Key << "schema_version" << YAML::Value << 1;
  out << YAML::Key << "method" << YAML::Value << r.method;
  out << YAML::Key << "usable" << YAML::Value << r.usable;
  if (!r.usable) out << YAML::Key << "failure" << YAML::Value << r.failure;
  out << YAML::Key << "window" << YAML::Value << r.window;
  out << YAML::Key << "epoch_s" << YAML::Value << r.epoch_s;
  out << YAML::Key << "burnout_error_s" << YAML::Value << r.burnout_error_s;
  out << YAML::Key << "truth_cd_scale" << YAML::Value << r.truth_cd_scale;
  out << YAML::Key << "num_observations" << YAML::Value << r.num_observations;
  out << YAML::Key << "error_model" << YAML::Value << r.error_model;
  if (r.usable) {
    out << YAML::Key << "rms_residual_px" << YAML::Value << r.rms_residual_px;
    out << YAML::Key << "rms_normalized" << YAML::Value << r.rms_normalized;
    out << YAML::Key << "impact_error_km" << YAML::Value << r.impact_error_km;
    out << YAML::Key << "impact_time_error_s" << YAML::Value << r.impact_time_error_s;
    out << YAML::Key << "position_error_m" << YAML::Value;
    EmitSeq(out, r.position_error_m.data(), 3);
    out << YAML::Key << "velocity_error_mps" << YAML::Value;
    EmitSeq(out, r.velocity_error_mps.data(), 3);
    out << YAML::Key << "position_error_norm_m" << YAML::Value << r.position_error_m.norm();
    out << YAML::Key << "velocity_error_norm_mps" << YAML::Value << r.velocity_error_mps.norm();
    out << YAML::Key << "nees" << YAML::Value << r.nees;
    out << YAML::Key << "nees_white" << YAML::Value << r.nees_white;
    out << YAML::Key << "impact_mahalanobis2" << YAML::Value << r.impact_mahalanobis2;
    out << YAML::Key << "inside_90_ellipse" << YAML::Value << r.inside_90;
    out << YAML::Key << "cep50_km" << YAML::Value << r.ellipse.cep50_m / 1e3;
    out << YAML::Key << "cep90_km" << YAML::Value << r.ellipse.cep90_m / 1e3;
    out << YAML::Key << "predicted_impact" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key
        << "lat_deg" << YAML::Value << r.predicted_lat_deg << YAML::Key << "lon_deg" << YAML::Value
        << r.predicted_lon_deg << YAML::EndMap;
  }
  out << YAML::Key << "true_impact" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key << "lat_deg"
      << YAML::Value << r.true_lat_deg << YAML::Key << "lon_deg" << YAML::Value << r.true_lon_deg << YAML::EndMap;
  out << YAML::Key << "crlb" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "cep50_km" << YAML::Value << r.crlb_cep50_km;
  out << YAML::Key << "cep90_km" << YAML::Value << r.crlb_cep90_km;
  out << YAML::Key << "position_sigma_m" << YAML::Value << r.crlb_position_sigma_m;
  out << YAML::Key << "velocity_sigma_mps" << YAML::Value << r.crlb_velocity_sigma_mps;
  if (r.crlb_correlated_cep50_km > 0.0) {
    out << YAML::Key << "correlated_model_cep50_km" << YAML::Value << r.crlb_correlated_cep50_km;
  }
  if (r.crlb_with_pose_cep50_km > 0.0) {
    out << YAML::Key << "with_pose_knowledge_cep50_km" << YAML::Value << r.crlb_with_pose_cep50_km;
  }
  if (r.usable && r.crlb_cep50_km > 0.0) {
    out << YAML::Key << "impact_error_over_cep50" << YAML::Value << r.impact_error_km / r.crlb_cep50_km;
  }
  out << YAML::EndMap;
  out << YAML::Key << "estimate_time_s" << YAML::Value << r.estimate_time_s;
  if (boost != nullptr) {
    const Report& b = *boost;
    out << YAML::Key << "boost" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "usable" << YAML::Value << b.usable;
    if (!b.usable) out << YAML::Key << "failure" << YAML::Value << b.failure;
    out << YAML::Key << "num_observations" << YAML::Value << b.num_observations;
    if (b.usable) {
      out << YAML::Key << "rms_residual_px" << YAML::Value << b.rms_residual_px;
      out << YAML::Key << "rms_normalized" << YAML::Value << b.rms_normalized;
      out << YAML::Key << "launch_point_error_m" << YAML::Value << b.launch_point_error_m;
      out << YAML::Key << "launch_time_error_s" << YAML::Value << b.launch_time_error_s;
      out << YAML::Key << "launch_mahalanobis2" << YAML::Value << b.launch_mahalanobis2;
      out << YAML::Key << "launch_cep50_m" << YAML::Value << b.launch_cep50_m;
      out << YAML::Key << "burnout_time_error_s" << YAML::Value << b.burnout_error_s;
      out << YAML::Key << "burnout_position_error_m" << YAML::Value << b.position_error_m.norm();
      out << YAML::Key << "burnout_velocity_error_mps" << YAML::Value << b.velocity_error_mps.norm();
      out << YAML::Key << "impact_error_km" << YAML::Value << b.impact_error_km;
      out << YAML::Key << "impact_time_error_s" << YAML::Value << b.impact_time_error_s;
      out << YAML::Key << "cep50_km" << YAML::Value << b.ellipse.cep50_m / 1e3;
      out << YAML::Key << "cep90_km" << YAML::Value << b.ellipse.cep90_m / 1e3;
      out << YAML::Key << "crlb_cep50_km" << YAML::Value << b.crlb_cep50_km;
      if (b.crlb_cep50_km > 0.0) {
        out << YAML::Key << "impact_error_over_crlb_cep50" << YAML::Value << b.impact_error_km / b.crlb_cep50_km;
      }
      // 6-dof NEES of the burn-out state, with the reported covariance and
      // with the bound (the unscaled white covariance).
      out << YAML::Key << "nees" << YAML::Value << b.nees;
      out << YAML::Key << "nees_crlb" << YAML::Value << b.nees_white;
      out << YAML::Key << "impact_mahalanobis2" << YAML::Value << b.impact_mahalanobis2;
      out << YAML::Key << "truth_in_90_ellipse" << YAML::Value << b.inside_90;
      out << YAML::Key << "predicted_impact" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key
          << "lat_deg" << YAML::Value << b.predicted_lat_deg << YAML::Key << "lon_deg" << YAML::Value
          << b.predicted_lon_deg << YAML::EndMap;
    }
    out << YAML::Key << "estimate_time_s" << YAML::Value << b.estimate_time_s;
    out << YAML::EndMap;
  }
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

}  // namespace irtrack::estimate
