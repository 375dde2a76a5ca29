// SPDX-License-Identifier: MIT
#include "sim/truth_io.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <sstream>

#include "core/config_reader.h"
#include "core/csv.h"
#include "core/error.h"
#include "core/output_dir.h"
#include "core/units.h"

namespace irtrack::sim {

namespace fs = std::filesystem;

namespace {

void EmitVector(YAML::Emitter& out, const Eigen::Vector3d& v) {
  out << YAML::Flow << YAML::BeginSeq << v.x() << v.y() << v.z() << YAML::EndSeq;
}

std::string Fixed(double value, int decimals) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.*f", decimals, value);
  return buffer;
}

}  // namespace

std::string TrajectoryCsv(const TruthTrajectory& truth, double rate_hz) {
  CsvWriter csv({"t_s", "x_m", "y_m", "z_m", "vx_mps", "vy_mps", "vz_mps", "lat_deg", "lon_deg",
                 "alt_m", "phase", "mass_kg", "thrust_n"});
  auto row = [&](const TrajectoryState& s) {
    const Geodetic g = GeodeticFromEcef(s.position_ecef);
    csv.Add(s.t_s, 10)
        .Add(s.position_ecef.x(), 12).Add(s.position_ecef.y(), 12).Add(s.position_ecef.z(), 12)
        .Add(s.velocity_ecef.x(), 10).Add(s.velocity_ecef.y(), 10).Add(s.velocity_ecef.z(), 10)
        .Add(RadToDeg(g.latitude_rad), 10).Add(RadToDeg(g.longitude_rad), 10).Add(g.height_m, 10)
        .Add(PhaseName(s.phase)).Add(s.mass_kg, 8).Add(s.thrust_n, 8);
    csv.EndRow();
  };
  const double end = truth.EndTime();
  for (long long k = 0; static_cast<double>(k) / rate_hz < end; ++k) {
    row(truth.StateAt(static_cast<double>(k) / rate_hz));
  }
  row(truth.samples().back());
  return csv.text();
}

std::string EventsYaml(const TruthTrajectory& truth) {
  YAML::Emitter out;
  out.SetDoublePrecision(12);
  out << YAML::BeginMap << YAML::Key << "schema_version" << YAML::Value << 1;
  out << YAML::Key << "cd_scale" << YAML::Value << truth.cd_scale();
  // The seed's other dispersions (sim/scenario.h DrawTruth), only when it
  // has some, so a file without them is unchanged.
  const TruthDraws& draws = truth.draws();
  if (draws.HasFlightDispersion()) {
    out << YAML::Key << "draws" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "thrust_scale" << YAML::Value << draws.thrust_scale;
    out << YAML::Key << "burn_time_scale" << YAML::Value << draws.burn_time_scale;
    out << YAML::Key << "kick_angle_deg" << YAML::Value << RadToDeg(draws.kick_angle_rad);
    out << YAML::Key << "azimuth_deg" << YAML::Value << RadToDeg(draws.azimuth_rad);
    out << YAML::Key << "launch_lat_deg" << YAML::Value << RadToDeg(draws.launch_site.latitude_rad);
    out << YAML::Key << "launch_lon_deg" << YAML::Value << RadToDeg(draws.launch_site.longitude_rad);
    out << YAML::Key << "site_offset_east_m" << YAML::Value << draws.site_offset_en_m.x();
    out << YAML::Key << "site_offset_north_m" << YAML::Value << draws.site_offset_en_m.y();
    out << YAML::EndMap;
  }
  out << YAML::Key << "events" << YAML::Value << YAML::BeginMap;
  for (const FlightEvent& e : truth.events()) {
    const Geodetic g = GeodeticFromEcef(e.state.position_ecef);
    out << YAML::Key << e.name << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "t_s" << YAML::Value << e.state.t_s;
    out << YAML::Key << "lat_deg" << YAML::Value << RadToDeg(g.latitude_rad);
    out << YAML::Key << "lon_deg" << YAML::Value << RadToDeg(g.longitude_rad);
    out << YAML::Key << "alt_m" << YAML::Value << g.height_m;
    out << YAML::Key << "position_ecef_m" << YAML::Value;
    EmitVector(out, e.state.position_ecef);
    out << YAML::Key << "velocity_ecef_mps" << YAML::Value;
    EmitVector(out, e.state.velocity_ecef);
    out << YAML::Key << "speed_mps" << YAML::Value << e.state.velocity_ecef.norm();
    out << YAML::Key << "mass_kg" << YAML::Value << e.state.mass_kg;
    out << YAML::EndMap;
  }
  out << YAML::EndMap << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

std::string CamerasYaml(const std::vector<SatelliteCamera>& cameras,
                        const std::vector<YAML::Node>& camera_extra) {
  IRTRACK_CHECK(camera_extra.empty() || camera_extra.size() == cameras.size())
      << "camera_extra has " << camera_extra.size() << " entries for " << cameras.size()
      << " cameras";
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::BeginMap << YAML::Key << "schema_version" << YAML::Value << 1;
  out << YAML::Key << "cameras" << YAML::Value << YAML::BeginSeq;
  for (size_t index = 0; index < cameras.size(); ++index) {
    const SatelliteCamera& c = cameras[index];
    out << YAML::BeginMap;
    out << YAML::Key << "id" << YAML::Value << c.id;
    out << YAML::Key << "position_ecef_m" << YAML::Value;
    EmitVector(out, c.position_ecef);
    out << YAML::Key << "cam_from_ecef" << YAML::Value << YAML::BeginSeq;
    for (int i = 0; i < 3; ++i) EmitVector(out, c.cam_from_ecef.row(i).transpose());
    out << YAML::EndSeq;
    out << YAML::Key << "fx_px" << YAML::Value << c.intrinsics[0];
    out << YAML::Key << "fy_px" << YAML::Value << c.intrinsics[1];
    out << YAML::Key << "cx_px" << YAML::Value << c.intrinsics[2];
    out << YAML::Key << "cy_px" << YAML::Value << c.intrinsics[3];
    out << YAML::Key << "width_px" << YAML::Value << c.width_px;
    out << YAML::Key << "height_px" << YAML::Value << c.height_px;
    out << YAML::Key << "frame_rate_hz" << YAML::Value << c.frame_rate_hz;
    out << YAML::Key << "first_frame_s" << YAML::Value << c.first_frame_s;
    out << YAML::Key << "num_frames" << YAML::Value << c.num_frames;
    if (!camera_extra.empty()) {
      for (const auto& entry : camera_extra[index]) {
        out << YAML::Key << entry.first << YAML::Value << entry.second;
      }
    }
    out << YAML::EndMap;
  }
  out << YAML::EndSeq << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

std::string TrackCsv(const std::vector<TrackPoint>& track) {
  CsvWriter csv({"frame", "t_s", "u_px", "v_px", "in_fov", "visible", "range_m"});
  for (const TrackPoint& p : track) {
    csv.Add(p.frame).Add(p.t_s, 12);
    if (p.in_front) {
      csv.Add(p.pixel.x(), 10).Add(p.pixel.y(), 10);
    } else {
      csv.Add(std::nan("")).Add(std::nan(""));
    }
    csv.Add(p.in_fov ? 1 : 0).Add(p.visible ? 1 : 0).Add(p.range_m, 12);
    csv.EndRow();
  }
  return csv.text();
}

std::vector<SatelliteCamera> ReadCamerasYaml(const fs::path& path) {
  if (!fs::exists(path)) {
    throw InputError(path.string() + ": missing (every dataset has a cameras.yaml)");
  }
  const ConfigReader root = ConfigReader::FromFile(path.string());
  root.Integer("schema_version", 1, 1);
  std::vector<SatelliteCamera> cameras;
  for (const ConfigReader& r : root.MapList("cameras")) {
    SatelliteCamera c;
    c.id = r.String("id");
    const std::vector<double> p = r.Numbers("position_ecef_m", 3, -1e10, 1e10);
    c.position_ecef = Eigen::Vector3d(p[0], p[1], p[2]);
    c.cam_from_ecef = r.RotationMatrix("cam_from_ecef");
    c.intrinsics = {r.Number("fx_px", 1e-3, 1e9), r.Number("fy_px", 1e-3, 1e9),
                    r.Number("cx_px", -1e6, 1e6), r.Number("cy_px", -1e6, 1e6)};
    c.width_px = static_cast<int>(r.Integer("width_px", 1, 1 << 20));
    c.height_px = static_cast<int>(r.Integer("height_px", 1, 1 << 20));
    c.frame_rate_hz = r.Number("frame_rate_hz", 1e-6, 1e6);
    c.first_frame_s = r.Number("first_frame_s", -1e9, 1e9);
    c.num_frames = r.IntegerOr("num_frames", 0, 0, 1LL << 40);  // optional: cameras.yaml of frames from elsewhere
    cameras.push_back(std::move(c));
  }
  return cameras;
}

std::vector<TrackPoint> ApparentTrack(const SatelliteCamera& camera, const TruthTrajectory& truth,
                                      const Scenario& scenario) {
  std::vector<TrackPoint> track;
  track.reserve(static_cast<size_t>(camera.num_frames));
  for (long long k = 0; k < camera.num_frames; ++k) {
    track.push_back(ApparentTrackPoint(camera, truth, k, scenario.line_of_sight, scenario.earth_margin_m));
  }
  return track;
}

void WriteSimulation(const fs::path& dir, const Scenario& scenario, const TruthTrajectory& truth,
                     const std::vector<SatelliteCamera>& cameras,
                     const std::vector<YAML::Node>& camera_extra) {
  fs::create_directories(dir / "truth");
  WriteFileAtomically(dir / "truth" / "trajectory.csv", TrajectoryCsv(truth, 10.0));
  WriteFileAtomically(dir / "truth" / "events.yaml", EventsYaml(truth));
  WriteFileAtomically(dir / "cameras.yaml", CamerasYaml(cameras, camera_extra));
  WriteFileAtomically(dir / "scenario.yaml", scenario.resolved_yaml);
  for (const SatelliteCamera& camera : cameras) {
    fs::create_directories(dir / camera.id);
    WriteFileAtomically(dir / camera.id / "track.csv", TrackCsv(ApparentTrack(camera, truth, scenario)));
  }
}

std::string SimulationSummary(const Scenario& scenario, const TruthTrajectory& truth,
                              const std::vector<SatelliteCamera>& cameras) {
  std::ostringstream out;
  const FlightEvent& launch = truth.Event("launch");
  const FlightEvent& burnout = truth.Event("burnout");
  const FlightEvent& impact = truth.Event("impact");
  const Geodetic g0 = GeodeticFromEcef(launch.state.position_ecef);
  const Geodetic g1 = GeodeticFromEcef(impact.state.position_ecef);
  const Geodetic gb = GeodeticFromEcef(burnout.state.position_ecef);
  const double range_km = GeodesicInverse(g0, g1).distance_m / 1e3;
  double apogee_km = 0.0;
  for (const FlightEvent& e : truth.events()) {
    if (e.name == "apogee") apogee_km = EllipsoidHeight(e.state.position_ecef) / 1e3;
  }
  out << "scenario " << scenario.name << " (" << scenario.file << ")\n";
  if (scenario.vehicle.cd_dispersion_log_sigma > 0.0) {
    out << "  C_D dispersion   x" << Fixed(DispersedCdScale(scenario), 4) << " (this seed's draw, log sigma "
        << Fixed(scenario.vehicle.cd_dispersion_log_sigma, 2) << ")\n";
  }
  // The seed's other draws (DrawTruth), each only if the scenario disperses it.
  const TruthDraws& draws = truth.draws();
  if (scenario.vehicle.thrust_dispersion_fraction > 0.0) {
    out << "  thrust           x" << Fixed(draws.thrust_scale, 4) << " = "
        << Fixed(scenario.vehicle.thrust_vac_n * draws.thrust_scale / 1e3, 1) << " kN vacuum (+-"
        << Fixed(100.0 * scenario.vehicle.thrust_dispersion_fraction, 1) << " %)\n";
  }
  if (scenario.vehicle.burn_time_dispersion_fraction > 0.0) {
    out << "  burn time        x" << Fixed(draws.burn_time_scale, 4) << " = "
        << Fixed(scenario.vehicle.burn_time_s * draws.burn_time_scale, 2) << " s (+-"
        << Fixed(100.0 * scenario.vehicle.burn_time_dispersion_fraction, 1) << " %)\n";
  }
  if (scenario.pitch_program.kick_angle_dispersion_rad > 0.0) {
    out << "  kick angle       " << Fixed(RadToDeg(draws.kick_angle_rad), 2) << " deg (nominal "
        << Fixed(RadToDeg(scenario.pitch_program.kick_angle_rad), 2) << " +- "
        << Fixed(RadToDeg(scenario.pitch_program.kick_angle_dispersion_rad), 2) << ")\n";
  }
  if (scenario.launch.azimuth_dispersion_rad > 0.0) {
    out << "  launch azimuth   " << Fixed(RadToDeg(draws.azimuth_rad), 2) << " deg (nominal "
        << Fixed(RadToDeg(scenario.launch.azimuth_rad), 2) << " +- "
        << Fixed(RadToDeg(scenario.launch.azimuth_dispersion_rad), 2) << ")\n";
  }
  if (scenario.launch.site_dispersion_m > 0.0) {
    out << "  launch site      (" << Fixed(RadToDeg(draws.launch_site.latitude_rad), 4) << ", "
        << Fixed(RadToDeg(draws.launch_site.longitude_rad), 4) << ") deg, "
        << Fixed(draws.site_offset_en_m.x() / 1e3, 1) << " km east and "
        << Fixed(draws.site_offset_en_m.y() / 1e3, 1) << " km north of the nominal pad (disc of "
        << Fixed(scenario.launch.site_dispersion_m / 1e3, 1) << " km)\n";
  }
  out << "  ground range     " << Fixed(range_km, 1) << " km\n";
  out << "  apogee           " << Fixed(apogee_km, 1) << " km\n";
  out << "  burn-out         t = " << Fixed(burnout.state.t_s, 2) << " s, h = "
      << Fixed(gb.height_m / 1e3, 1) << " km, v = " << Fixed(burnout.state.velocity_ecef.norm(), 1)
      << " m/s (ECEF), flight-path angle "
      << Fixed(RadToDeg(std::asin(burnout.state.velocity_ecef.normalized().dot(
                   EnuFromEcef(gb.latitude_rad, gb.longitude_rad).row(2).transpose()))), 1)
      << " deg\n";
  out << "  impact           t = " << Fixed(impact.state.t_s, 2) << " s at ("
      << Fixed(RadToDeg(g1.latitude_rad), 4) << ", " << Fixed(RadToDeg(g1.longitude_rad), 4)
      << ") deg, " << Fixed(impact.state.velocity_ecef.norm(), 1) << " m/s\n";
  for (const SatelliteCamera& camera : cameras) {
    const std::vector<TrackPoint> track = ApparentTrack(camera, truth, scenario);
    long long visible = 0;
    double range_sum = 0.0;
    for (const TrackPoint& p : track) {
      if (p.visible) {
        ++visible;
        range_sum += p.range_m;
      }
    }
    const double ifov_rad = 1.0 / camera.intrinsics[0];  // per pixel at the centre, across columns
    out << "  camera " << camera.id << ": " << camera.num_frames << " frames at "
        << FormatNumber(camera.frame_rate_hz) << " Hz, ";
    if (visible == 0) {
      out << "NEVER SEES THE TARGET (check its pointing and field of view)\n";
      continue;
    }
    const double mean_range = range_sum / static_cast<double>(visible);
    out << "target visible in " << Fixed(100.0 * visible / std::max<long long>(1, camera.num_frames), 1)
        << " % of frames, " << Fixed(mean_range * ifov_rad, 0) << " m/px (u) and "
        << Fixed(mean_range / camera.intrinsics[1], 0) << " m/px (v) at "
        << Fixed(mean_range / 1e3, 0) << " km mean range\n";
  }
  return out.str();
}

}  // namespace irtrack::sim
