// SPDX-License-Identifier: MIT
#include "report/run_data.h"

#include <ceres/jet.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "core/config_reader.h"
#include "core/csv.h"
#include "core/error.h"
#include "core/output_dir.h"
#include "estimate/estimation_config.h"
#include "sim/truth_io.h"

namespace irtrack::report {
namespace {

namespace fs = std::filesystem;

void RequireFile(const fs::path& path, const std::string& what) {
  if (!fs::is_regular_file(path)) {
    throw InputError(path.string() + ": missing; expected " + what);
  }
}

bool ParseFlag(const CsvTable& t, size_t row, size_t col) {
  const std::string& s = t.Text(row, col);
  if (s == "1" || s == "true") return true;
  if (s == "0" || s == "false") return false;
  throw InputError(t.name() + ":" + std::to_string(row + 2) + ": column '" + t.header()[col] +
                   "' must be 0 or 1, got '" + s + "'");
}

TruthEvent ReadEvent(const ConfigReader& events, const std::string& name) {
  const ConfigReader e = events.Map(name);
  TruthEvent out;
  out.t_s = e.Number("t_s", -1e9, 1e9);
  out.lat_deg = e.Number("lat_deg", -90.0, 90.0);
  out.lon_deg = e.Number("lon_deg", -360.0, 360.0);
  out.alt_m = e.Number("alt_m", -1e7, 1e9);
  return out;
}

StoredImpact ReadImpact(const ConfigReader& estimate_yaml) {
  const ConfigReader i = estimate_yaml.Map("impact");
  StoredImpact s;
  s.time_s = i.Number("time_s", -1e9, 1e9);
  s.lat_deg = i.Number("lat_deg", -90.0, 90.0);
  s.lon_deg = i.Number("lon_deg", -360.0, 360.0);
  const ConfigReader e = i.Map("ellipse");
  s.a_km = e.Number("a_km", 0.0, 1e6);
  s.b_km = e.Number("b_km", 0.0, 1e6);
  s.azimuth_deg = e.Number("azimuth_deg", -360.0, 360.0);
  const ConfigReader e90 = i.Map("ellipse90");
  s.a90_km = e90.Number("a_km", 0.0, 1e6);
  s.b90_km = e90.Number("b_km", 0.0, 1e6);
  s.cep50_km = i.Number("cep50_km", 0.0, 1e6);
  s.cep90_km = i.Number("cep90_km", 0.0, 1e6);
  return s;
}

StoredReport ReadReport(const fs::path& path) {
  const ConfigReader r = ConfigReader::FromFile(path.string());
  StoredReport s;
  s.usable = r.Bool("usable");
  if (!s.usable) s.failure = r.StringOr("failure", "unknown");
  if (s.usable) s.impact_error_km = r.Number("impact_error_km", 0.0, 1e6);
  const ConfigReader t = r.Map("true_impact");
  s.true_lat_deg = t.Number("lat_deg", -90.0, 90.0);
  s.true_lon_deg = t.Number("lon_deg", -360.0, 360.0);
  return s;
}

std::string Trim(const std::string& s) {
  const size_t a = s.find_first_not_of(' ');
  if (a == std::string::npos) return "";
  const size_t b = s.find_last_not_of(' ');
  return s.substr(a, b - a + 1);
}

}  // namespace

std::vector<TruthSample> ReadTrajectoryCsv(const fs::path& path) {
  RequireFile(path, "the truth trajectory written by irtrack simulate/run (truth/trajectory.csv)");
  const CsvTable t = CsvTable::Read(path);
  const size_t c_t = t.Column("t_s"), c_x = t.Column("x_m"), c_y = t.Column("y_m"), c_z = t.Column("z_m"),
               c_vx = t.Column("vx_mps"), c_vy = t.Column("vy_mps"), c_vz = t.Column("vz_mps"),
               c_lat = t.Column("lat_deg"), c_lon = t.Column("lon_deg"), c_alt = t.Column("alt_m"),
               c_phase = t.Column("phase");
  std::vector<TruthSample> out;
  out.reserve(t.rows());
  for (size_t i = 0; i < t.rows(); ++i) {
    TruthSample s;
    s.t_s = t.Number(i, c_t);
    s.state_ecef << t.Number(i, c_x), t.Number(i, c_y), t.Number(i, c_z), t.Number(i, c_vx), t.Number(i, c_vy),
        t.Number(i, c_vz);
    s.lat_deg = t.Number(i, c_lat);
    s.lon_deg = t.Number(i, c_lon);
    s.alt_m = t.Number(i, c_alt);
    s.phase = t.Text(i, c_phase);
    if (!out.empty() && !(s.t_s > out.back().t_s)) {
      throw InputError(path.string() + ":" + std::to_string(i + 2) + ": t_s must increase, got " +
                       t.Text(i, c_t) + " after " + std::to_string(out.back().t_s));
    }
    out.push_back(s);
  }
  if (out.size() < 2) throw InputError(path.string() + ": expected at least 2 samples, got " + std::to_string(out.size()));
  return out;
}

TruthEvents ReadEventsYaml(const fs::path& path) {
  RequireFile(path, "the truth events written by irtrack simulate/run (truth/events.yaml)");
  const ConfigReader r = ConfigReader::FromFile(path.string());
  const ConfigReader events = r.Map("events");
  TruthEvents out;
  out.launch = ReadEvent(events, "launch");
  out.burnout = ReadEvent(events, "burnout");
  out.impact = ReadEvent(events, "impact");
  return out;
}

std::vector<ApparentPoint> ReadApparentTrackCsv(const fs::path& path) {
  RequireFile(path, "the camera's true apparent track (track.csv: frame,t_s,u_px,v_px,in_fov,visible,range_m)");
  const CsvTable t = CsvTable::Read(path);
  const size_t c_f = t.Column("frame"), c_t = t.Column("t_s"), c_u = t.Column("u_px"), c_v = t.Column("v_px"),
               c_vis = t.Column("visible");
  std::vector<ApparentPoint> out;
  out.reserve(t.rows());
  for (size_t i = 0; i < t.rows(); ++i) {
    ApparentPoint p;
    p.frame = t.Integer(i, c_f);
    p.t_s = t.Number(i, c_t);
    p.pixel = {t.Number(i, c_u, true), t.Number(i, c_v, true)};
    p.visible = ParseFlag(t, i, c_vis);
    out.push_back(p);
  }
  return out;
}

std::vector<DetectedPoint> ReadDetectedPointsCsv(const fs::path& path) {
  const CsvTable t = CsvTable::Read(path);
  const size_t c_f = t.Column("frame"), c_t = t.Column("t_s"), c_u = t.Column("u_px"), c_v = t.Column("v_px");
  const bool has_track = t.HasColumn("track_id");
  const size_t c_id = has_track ? t.Column("track_id") : 0;
  std::vector<DetectedPoint> out;
  out.reserve(t.rows());
  for (size_t i = 0; i < t.rows(); ++i) {
    DetectedPoint p;
    p.frame = t.Integer(i, c_f);
    p.t_s = t.Number(i, c_t);
    p.pixel = {t.Number(i, c_u), t.Number(i, c_v)};
    p.track_id = has_track ? t.Integer(i, c_id) : -1;
    out.push_back(p);
  }
  return out;
}

StoredBoost ReadBoostYaml(const fs::path& path) {
  const ConfigReader r = ConfigReader::FromFile(path.string());
  StoredBoost b;
  b.usable = r.Bool("usable");
  if (!b.usable) {
    b.failure = r.StringOr("failure", "not usable");
    return b;
  }
  const ConfigReader launch = r.Map("launch");
  b.launch_lat_deg = launch.Number("latitude_deg", -90.0, 90.0);
  b.launch_lon_deg = launch.Number("longitude_deg", -360.0, 360.0);
  b.launch_time_s = launch.Number("time_s", -1e7, 1e7);
  const ConfigReader le = launch.Map("ellipse");
  b.launch_a_km = le.Number("semi_major_km", 0.0, 1e5);
  b.launch_b_km = le.Number("semi_minor_km", 0.0, 1e5);
  b.launch_azimuth_deg = le.Number("orientation_deg", -360.0, 360.0);
  if (r.Has("impact")) {
    const ConfigReader impact = r.Map("impact");
    b.has_impact = true;
    b.impact_lat_deg = impact.Number("latitude_deg", -90.0, 90.0);
    b.impact_lon_deg = impact.Number("longitude_deg", -360.0, 360.0);
    const ConfigReader ie = impact.Map("ellipse");
    b.impact_a_km = ie.Number("semi_major_km", 0.0, 1e5);
    b.impact_b_km = ie.Number("semi_minor_km", 0.0, 1e5);
    b.impact_azimuth_deg = ie.Number("orientation_deg", -360.0, 360.0);
    b.impact_cep50_km = ie.Number("cep50_km", 0.0, 1e5);
  }
  return b;
}

bool LooksLikeRunDir(const fs::path& dir) {
  return fs::is_regular_file(dir / "truth" / "trajectory.csv") &&
         (fs::is_regular_file(dir / "estimate.yaml") || fs::is_regular_file(dir / "estimate_paper.yaml"));
}

RunData ReadRunDir(const fs::path& dir) {
  RunData run;
  run.dir = dir;
  const fs::path scenario_path = dir / "scenario.yaml";
  RequireFile(scenario_path, "the run's scenario as parsed (written by irtrack run --out)");
  run.scenario = apps::LoadScenarioFile(scenario_path.string());
  run.scenario_name = run.scenario.sim.name;
  const fs::path cameras_path = dir / "cameras.yaml";
  RequireFile(cameras_path, "the cameras of the run (written by irtrack simulate/run)");
  run.cameras = sim::ReadCamerasYaml(cameras_path);
  run.truth = ReadTrajectoryCsv(dir / "truth" / "trajectory.csv");
  run.events = ReadEventsYaml(dir / "truth" / "events.yaml");
  for (const sim::SatelliteCamera& c : run.cameras) {
    CameraData d;
    d.id = c.id;
    d.width_px = c.width_px;
    d.height_px = c.height_px;
    d.truth_track = ReadApparentTrackCsv(dir / c.id / "track.csv");
    const fs::path detections = dir / c.id / "detections.csv";
    if (fs::is_regular_file(detections)) {
      d.detections = ReadDetectedPointsCsv(detections);
      d.has_detections = true;
    }
    const fs::path tracks = dir / c.id / "tracks.csv";
    if (fs::is_regular_file(tracks)) {
      d.tracked = ReadDetectedPointsCsv(tracks);
      d.has_tracks = true;
    }
    run.camera_data.push_back(std::move(d));
  }
  const std::pair<const char*, const char*> files[] = {{"estimate.yaml", "report.yaml"},
                                                       {"estimate_paper.yaml", "report_paper.yaml"}};
  for (const auto& [estimate_file, report_file] : files) {
    const fs::path path = dir / estimate_file;
    if (!fs::is_regular_file(path)) continue;
    MethodData m;
    m.estimate_path = path;
    m.estimate = estimate::ReadEstimateYaml(path);
    m.method = m.estimate.method;
    if (m.estimate.usable) m.impact = ReadImpact(ConfigReader::FromFile(path.string()));
    const fs::path report_path = dir / report_file;
    if (fs::is_regular_file(report_path)) m.report = ReadReport(report_path);
    run.methods.push_back(std::move(m));
  }
  if (run.methods.empty()) {
    throw InputError((dir / "estimate.yaml").string() +
                     ": missing; expected estimate.yaml or estimate_paper.yaml (written by irtrack run --out)");
  }
  const fs::path summary = dir / "run_summary.txt";
  if (fs::is_regular_file(summary)) run.summary_text = ReadFile(summary);
  if (fs::is_regular_file(dir / "estimate_boost.yaml")) run.boost = ReadBoostYaml(dir / "estimate_boost.yaml");
  return run;
}

PropagatedEstimate PropagateEstimate(const estimate::StoredEstimate& e, const sim::BallisticModel& dynamics,
                                     const std::vector<TruthSample>& truth, double end_s) {
  PropagatedEstimate out;
  if (!e.usable) return out;
  std::vector<size_t> index;
  std::vector<double> times;
  for (size_t i = 0; i < truth.size(); ++i) {
    if (truth[i].t_s >= e.epoch_s && truth[i].t_s <= end_s) {
      index.push_back(i);
      times.push_back(truth[i].t_s);
    }
  }
  if (times.empty()) return out;
  // Jet parts 0..5: the epoch state, 6: q = ln(drag factor); so a
  // propagated Jet's derivative block is Phi = d x(t) / d (x0, q).
  using Jet = ceres::Jet<double, 7>;
  sim::Vector6<Jet> x0;
  for (int i = 0; i < 6; ++i) x0[i] = Jet(e.state[i], i);
  const Jet drag_factor = exp(Jet(e.log_drag_factor, 6));
  const std::vector<sim::Vector6<Jet>> states = sim::PropagateToTimes(dynamics, e.epoch_s, x0, times, drag_factor);
  for (size_t k = 0; k < states.size(); ++k) {
    Eigen::Matrix<double, 6, 7> phi;
    sim::Vector6<double> x;
    for (int r = 0; r < 6; ++r) {
      x[r] = states[k][r].a;
      phi.row(r) = states[k][r].v.transpose();
    }
    const Eigen::Matrix<double, 6, 6> p = phi * e.full_covariance * phi.transpose();
    const sim::Vector6<double> err = x - truth[index[k]].state_ecef;
    out.t_s.push_back(times[k]);
    out.state_ecef.push_back(x);
    out.position_error_m.push_back(err.head<3>());
    out.velocity_error_mps.push_back(err.tail<3>());
    out.position_sigma_m.push_back(p.diagonal().head<3>().cwiseMax(0.0).cwiseSqrt());
    out.velocity_sigma_mps.push_back(p.diagonal().tail<3>().cwiseMax(0.0).cwiseSqrt());
  }
  return out;
}

sim::Vector6<double> PropagateToTime(const estimate::StoredEstimate& e, const sim::BallisticModel& dynamics,
                                     double t_s) {
  return sim::PropagateTo(dynamics, e.epoch_s, e.state, t_s, std::exp(e.log_drag_factor));
}

void EllipsePoints(double east0, double north0, double a, double b, double azimuth_deg, int count,
                   std::vector<double>* east, std::vector<double>* north) {
  IRTRACK_CHECK(count >= 3) << count;
  const double az = azimuth_deg * std::numbers::pi / 180.0;
  // Major axis along azimuth az (clockwise from north): (east, north) = (sin, cos).
  const Eigen::Vector2d major(std::sin(az), std::cos(az));
  const Eigen::Vector2d minor(std::cos(az), -std::sin(az));
  east->clear();
  north->clear();
  for (int i = 0; i <= count; ++i) {
    const double th = 2.0 * std::numbers::pi * i / count;
    const Eigen::Vector2d p = a * std::cos(th) * major + b * std::sin(th) * minor;
    east->push_back(east0 + p.x());
    north->push_back(north0 + p.y());
  }
}

TextTable ParseSummaryTable(const std::string& text, const std::string& file_name) {
  TextTable table;
  std::istringstream in(text);
  std::string line;
  std::vector<size_t> starts;
  int line_number = 0;
  enum { kBefore, kHeader, kRows, kAfter } state = kBefore;
  while (std::getline(in, line)) {
    ++line_number;
    if (state == kBefore && line.rfind("Table III", 0) == 0) {
      table.title = Trim(line);
      state = kHeader;
      continue;
    }
    if (state == kHeader) {
      // Columns start after a run of two or more spaces (cells hold single
      // spaces, e.g. "irtrack subpixel").
      for (size_t i = 0; i < line.size(); ++i) {
        if (line[i] == ' ') continue;
        if (i == 0 || (i >= 2 && line[i - 1] == ' ' && line[i - 2] == ' ')) starts.push_back(i);
      }
      if (starts.size() < 2 || starts[0] != 0) {
        throw InputError(file_name + ":" + std::to_string(line_number) +
                         ": expected the Table III header (quantity, then one column per method), got '" + line + "'");
      }
      for (size_t c = 0; c < starts.size(); ++c) {
        const size_t end = c + 1 < starts.size() ? starts[c + 1] : std::string::npos;
        table.header.push_back(Trim(line.substr(starts[c], end == std::string::npos ? end : end - starts[c])));
      }
      state = kRows;
      continue;
    }
    if (state == kRows) {
      if (Trim(line).empty()) {
        state = kAfter;
        continue;
      }
      std::vector<std::string> row;
      for (size_t c = 0; c < starts.size(); ++c) {
        const size_t begin = starts[c];
        const size_t end = c + 1 < starts.size() ? starts[c + 1] : std::string::npos;
        row.push_back(begin < line.size() ? Trim(line.substr(begin, end == std::string::npos ? end : end - begin)) : "");
      }
      // A cell wider than its column would be cut: the text before the
      // next column's start must end in a space.
      for (size_t c = 1; c < starts.size(); ++c) {
        if (starts[c] < line.size() && line[starts[c] - 1] != ' ') {
          throw InputError(file_name + ":" + std::to_string(line_number) +
                           ": Table III row does not line up with the header's columns: '" + line + "'");
        }
      }
      table.rows.push_back(std::move(row));
      continue;
    }
    table.rest += line + "\n";
  }
  if (state == kHeader) throw InputError(file_name + ": 'Table III' line without a header line after it");
  return table;
}

}  // namespace irtrack::report
