// SPDX-License-Identifier: MIT
#include "sim/scenario.h"

#include <Eigen/Geometry>

#include <cmath>
#include <set>

#include "core/error.h"
#include "core/mix64.h"
#include "core/units.h"

namespace irtrack::sim {

namespace {

Geodetic ReadGeodetic(const ConfigReader& r, double min_height_m, double max_height_m) {
  const double lat = r.Number("latitude_deg", -90.0, 90.0);
  const double lon = r.Number("longitude_deg", -180.0, 360.0);
  const double h = r.Number("altitude_m", min_height_m, max_height_m);
  return GeodeticFromDegrees(lat, lon, h);
}

VehicleConfig ReadVehicle(const ConfigReader& r) {
  VehicleConfig v;
  v.launch_mass_kg = r.Number("launch_mass_kg", 1.0, 1e7);
  v.propellant_mass_kg = r.Number("propellant_mass_kg", 0.0, 1e7);
  if (!(v.propellant_mass_kg < v.launch_mass_kg)) {
    r.Fail("propellant_mass_kg", "must be less than launch_mass_kg (" +
                                     FormatNumber(v.launch_mass_kg) + ")");
  }
  v.thrust_vac_n = r.Number("thrust_vac_n", 0.0, 1e9);
  v.nozzle_exit_area_m2 = r.Number("nozzle_exit_area_m2", 0.0, 100.0);
  v.burn_time_s = r.Number("burn_time_s", 0.1, 3600.0);
  v.reference_area_m2 = r.Number("reference_area_m2", 1e-4, 1000.0);
  v.cd_mach = r.Numbers("cd_mach", -1, 0.0, 100.0);
  v.cd = r.Numbers("cd", -1, 0.0, 10.0);
  if (v.cd.size() != v.cd_mach.size()) {
    r.Fail("cd", "must have as many entries as cd_mach (" + std::to_string(v.cd_mach.size()) + ")");
  }
  for (size_t i = 1; i < v.cd_mach.size(); ++i) {
    if (!(v.cd_mach[i] > v.cd_mach[i - 1])) r.Fail("cd_mach", "must be strictly ascending");
  }
  v.cd_dispersion_log_sigma = r.NumberOr("cd_dispersion_log_sigma", 0.0, 0.0, 2.0);
  v.cl_alpha_per_rad = r.Number("cl_alpha_per_rad", 0.0, 100.0);
  v.attitude_time_constant_s = r.Number("attitude_time_constant_s", 1e-3, 100.0);
  r.RejectUnknownKeys();
  return v;
}

PitchProgram ReadPitchProgram(const ConfigReader& r, double burn_time_s) {
  PitchProgram p;
  p.vertical_rise_s = r.Number("vertical_rise_s", 0.0, burn_time_s);
  p.kick_duration_s = r.Number("kick_duration_s", 1e-3, burn_time_s);
  p.kick_angle_rad = DegToRad(r.Number("kick_angle_deg", 0.0, 90.0));
  p.cutoff_time_s = r.NumberOr("cutoff_time_s", burn_time_s, 0.1, burn_time_s);
  if (p.vertical_rise_s + p.kick_duration_s > p.cutoff_time_s) {
    r.Fail("kick_duration_s", "vertical rise + kick must end before cut-off (" +
                                  FormatNumber(p.cutoff_time_s) + " s)");
  }
  r.RejectUnknownKeys();
  return p;
}

CameraConfig ReadCamera(const ConfigReader& r) {
  CameraConfig c;
  c.width_px = static_cast<int>(r.Integer("width_px", 16, 65536));
  c.height_px = static_cast<int>(r.Integer("height_px", 16, 65536));
  const std::vector<double> fov = r.Numbers("fov_deg", 2, 1e-4, 179.0);
  c.fov_x_rad = DegToRad(fov[0]);
  c.fov_y_rad = DegToRad(fov[1]);
  c.frame_rate_hz = r.Number("frame_rate_hz", 1e-3, 1e4);
  c.first_frame_s = r.Number("first_frame_s", -1e5, 1e5);
  const ConfigReader p = r.Map("pointing");
  const std::string mode = p.Choice("mode", {"look_at", "pan_tilt", "track_center"});
  if (mode == "look_at") {
    c.pointing.mode = PointingConfig::Mode::kLookAt;
    c.pointing.look_at = ReadGeodetic(p, -1e4, 1e8);
  } else if (mode == "pan_tilt") {
    c.pointing.mode = PointingConfig::Mode::kPanTilt;
    c.pointing.pan_rad = DegToRad(p.Number("pan_deg", -90.0, 90.0));
    c.pointing.tilt_rad = DegToRad(p.Number("tilt_deg", -90.0, 90.0));
  } else {
    c.pointing.mode = PointingConfig::Mode::kTrackCenter;
  }
  p.RejectUnknownKeys();
  r.RejectUnknownKeys();
  return c;
}

}  // namespace

Scenario ParseScenario(const ConfigReader& root) {
  Scenario s;
  s.file = root.file();
  s.resolved_yaml = YAML::Dump(root.node()) + "\n";
  root.Integer("schema_version", 1, 1);
  {
    const ConfigReader r = root.Map("scenario");
    s.name = r.String("name");
    s.seed = static_cast<std::uint64_t>(r.Integer("seed", 0, (1LL << 62)));
    s.epoch_utc = r.StringOr("epoch_utc", "2030-01-01T00:00:00Z");
    r.RejectUnknownKeys();
  }
  {
    const ConfigReader r = root.Map("launch");
    s.launch.geodetic = ReadGeodetic(r, -500.0, 10000.0);
    s.launch.azimuth_rad = DegToRad(r.Number("azimuth_deg", -360.0, 360.0));
    r.RejectUnknownKeys();
  }
  s.vehicle = ReadVehicle(root.Map("vehicle"));
  s.pitch_program = ReadPitchProgram(root.Map("pitch_program"), s.vehicle.burn_time_s);
  if (const auto r = root.OptionalMap("flight")) {
    s.flight.terminal_altitude_m = r->NumberOr("terminal_altitude_m", 100e3, 0.0, 1e6);
    s.flight.sample_step_s = r->NumberOr("sample_step_s", 0.02, 1e-3, 1.0);
    s.flight.max_duration_s = r->NumberOr("max_duration_s", 3600.0, 1.0, 86400.0);
    r->RejectUnknownKeys();
  }
  if (const auto r = root.OptionalMap("line_of_sight")) {
    s.line_of_sight.light_time = r->BoolOr("light_time", true);
    s.line_of_sight.aberration = r->BoolOr("aberration", true);
    s.earth_margin_m = r->NumberOr("earth_margin_m", 100e3, 0.0, 1e6);
    r->RejectUnknownKeys();
  }
  std::set<std::string> ids;
  for (const ConfigReader& r : root.MapList("satellites")) {
    SatelliteConfig sat;
    sat.id = r.String("id");
    for (char ch : sat.id) {
      if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-')) {
        r.Fail("id", "must contain only letters, digits, '_' and '-' (it names a directory)");
      }
    }
    if (!ids.insert(sat.id).second) r.Fail("id", "'" + sat.id + "' is used by another satellite");
    // Below 100 km a satellite would be inside the atmosphere (or the ground).
    sat.position = ReadGeodetic(r, 100e3, 1e9);
    sat.camera = ReadCamera(r.Map("camera"));
    if (const auto k = r.OptionalMap("knowledge")) {
      // Up to 1 mrad (37 px) and 100 km: beyond, the linear consider
      // covariance would not describe the error.
      sat.knowledge.pointing_sigma_rad = k->NumberOr("pointing_sigma_urad", 0.0, 0.0, 1000.0) * 1e-6;
      sat.knowledge.position_sigma_m = k->NumberOr("position_sigma_m", 0.0, 0.0, 1e5);
      k->RejectUnknownKeys();
    }
    r.RejectUnknownKeys();
    s.satellites.push_back(std::move(sat));
  }
  return s;
}

double DispersedCdScale(const Scenario& scenario) {
  if (scenario.vehicle.cd_dispersion_log_sigma == 0.0) return 1.0;
  // Its own stream of the seed, so the draw is independent of the
  // renderer's (which mix the seed with a camera id and a small stream id).
  constexpr std::uint64_t kCdStream = 0x43445F6469737031ull;  // "CD_disp1"
  return std::exp(scenario.vehicle.cd_dispersion_log_sigma * NormalFromSeed(scenario.seed, kCdStream));
}

PoseError DrawPoseError(const Scenario& scenario, size_t index) {
  IRTRACK_CHECK(index < scenario.satellites.size()) << "satellite " << index;
  const PoseKnowledge& k = scenario.satellites[index].knowledge;
  PoseError e;
  // Streams of their own ("POSEknw" + satellite and axis), independent of
  // the C_D draw and of the renderer's keys.
  constexpr std::uint64_t kPoseStream = 0x504F53456B6E7700ull;
  for (int axis = 0; axis < 3; ++axis) {
    const std::uint64_t base = kPoseStream + 8 * static_cast<std::uint64_t>(index);
    if (k.pointing_sigma_rad > 0.0) {
      e.rotation_rad[axis] = k.pointing_sigma_rad * NormalFromSeed(scenario.seed, base + axis);
    }
    if (k.position_sigma_m > 0.0) {
      e.position_m[axis] = k.position_sigma_m * NormalFromSeed(scenario.seed, base + 4 + axis);
    }
  }
  return e;
}

SatelliteCamera WithPoseError(const SatelliteCamera& camera, const PoseError& error) {
  SatelliteCamera known = camera;
  const double angle = error.rotation_rad.norm();
  if (angle > 0.0) {
    known.cam_from_ecef =
        Eigen::AngleAxisd(angle, error.rotation_rad / angle).toRotationMatrix() * camera.cam_from_ecef;
  }
  known.position_ecef = camera.position_ecef + error.position_m;
  return known;
}

std::vector<SatelliteCamera> KnownCameras(const Scenario& scenario,
                                          const std::vector<SatelliteCamera>& cameras) {
  std::vector<SatelliteCamera> known;
  for (const SatelliteCamera& camera : cameras) {
    size_t index = scenario.satellites.size();
    for (size_t i = 0; i < scenario.satellites.size(); ++i) {
      if (scenario.satellites[i].id == camera.id) index = i;
    }
    known.push_back(index < scenario.satellites.size()
                        ? WithPoseError(camera, DrawPoseError(scenario, index))
                        : camera);
  }
  return known;
}

VehicleConfig TruthVehicle(const Scenario& scenario) {
  VehicleConfig vehicle = scenario.vehicle;
  const double scale = DispersedCdScale(scenario);
  for (double& cd : vehicle.cd) cd *= scale;
  return vehicle;
}

TruthTrajectory SimulateScenario(const Scenario& scenario) {
  TruthTrajectory truth =
      SimulateFlight(TruthVehicle(scenario), scenario.pitch_program, scenario.launch, scenario.flight);
  truth.set_cd_scale(DispersedCdScale(scenario));
  return truth;
}

std::vector<SatelliteCamera> BuildCameras(const Scenario& scenario, const TruthTrajectory& truth) {
  std::vector<SatelliteCamera> cameras;
  for (const SatelliteConfig& sat : scenario.satellites) {
    SatelliteCamera cam;
    cam.id = sat.id;
    cam.position_ecef = EcefFromGeodetic(sat.position);
    const CameraConfig& c = sat.camera;
    switch (c.pointing.mode) {
      case PointingConfig::Mode::kLookAt:
        cam.cam_from_ecef = CamFromEcefLookAtGeodetic(cam.position_ecef, c.pointing.look_at);
        break;
      case PointingConfig::Mode::kPanTilt:
        cam.cam_from_ecef = CamFromEcefPanTilt(cam.position_ecef, c.pointing.pan_rad, c.pointing.tilt_rad);
        break;
      case PointingConfig::Mode::kTrackCenter: {
        Eigen::Vector3d mean = Eigen::Vector3d::Zero();
        for (const TrajectoryState& st : truth.samples()) mean += st.position_ecef;
        mean /= static_cast<double>(truth.samples().size());
        const Geodetic g = GeodeticFromEcef(mean);
        const Eigen::Vector3d north = EnuFromEcef(g.latitude_rad, g.longitude_rad).row(1);
        cam.cam_from_ecef = CamFromEcefLookAt(mean - cam.position_ecef, north);
        break;
      }
    }
    cam.intrinsics = PinholeModel::FromFov(c.width_px, c.height_px, c.fov_x_rad, c.fov_y_rad);
    cam.width_px = c.width_px;
    cam.height_px = c.height_px;
    cam.frame_rate_hz = c.frame_rate_hz;
    cam.first_frame_s = c.first_frame_s;
    // Frames from first_frame_s while the target flies (reception times up
    // to the impact plus the light time are still useful, but the target is
    // on the ground then; stop at the impact).
    const double span = truth.EndTime() - c.first_frame_s;
    cam.num_frames = span < 0.0 ? 0 : static_cast<long long>(std::floor(span * c.frame_rate_hz + 1e-9)) + 1;
    cameras.push_back(std::move(cam));
  }
  return cameras;
}

TrackPoint ApparentTrackPoint(const SatelliteCamera& camera, const TruthTrajectory& truth,
                              long long frame, const LosOptions& options, double earth_margin_m) {
  TrackPoint p;
  p.frame = frame;
  p.t_s = camera.FrameTime(frame);
  const ApparentLos<double> los = ApparentLineOfSight<double>(
      camera.position_ecef, p.t_s, [&](double t) { return truth.PositionAt(t); }, options);
  p.range_m = los.range_m;
  p.emit_time_s = los.emit_time_s;
  if (const auto pixel = camera.PixelFromDirection(los.direction_ecef)) {
    p.pixel = *pixel;
    p.in_front = true;
    p.in_fov = camera.InFov(*pixel);
  }
  const Eigen::Vector3d target = truth.PositionAt(los.emit_time_s);
  p.visible = p.in_fov && p.emit_time_s >= truth.StartTime() &&
              LineOfSightClearsEarth(camera.position_ecef, target, earth_margin_m);
  return p;
}

}  // namespace irtrack::sim
