// SPDX-License-Identifier: MIT
#include "sim/scenario.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <set>

#include "core/error.h"
#include "core/mix64.h"
#include "core/units.h"
#include "core/utc_time.h"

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
  v.thrust_dispersion_fraction = r.NumberOr("thrust_dispersion_fraction", 0.0, 0.0, 0.5);
  v.burn_time_dispersion_fraction = r.NumberOr("burn_time_dispersion_fraction", 0.0, 0.0, 0.5);
  v.cl_alpha_per_rad = r.Number("cl_alpha_per_rad", 0.0, 100.0);
  v.attitude_time_constant_s = r.Number("attitude_time_constant_s", 1e-3, 100.0);
  r.RejectUnknownKeys();
  return v;
}

PitchProgram ReadPitchProgram(const ConfigReader& r, const VehicleConfig& vehicle) {
  const double burn_time_s = vehicle.burn_time_s;
  PitchProgram p;
  p.vertical_rise_s = r.Number("vertical_rise_s", 0.0, burn_time_s);
  p.kick_duration_s = r.Number("kick_duration_s", 1e-3, burn_time_s);
  const double kick_deg = r.Number("kick_angle_deg", 0.0, 90.0);
  p.kick_angle_rad = DegToRad(kick_deg);
  const double kick_dispersion_deg = r.NumberOr("kick_angle_dispersion_deg", 0.0, 0.0, 30.0);
  if (kick_dispersion_deg > 0.0 &&
      !(kick_deg - kick_dispersion_deg > 0.0 && kick_deg + kick_dispersion_deg < 90.0)) {
    r.Fail("kick_angle_dispersion_deg",
           "= " + FormatNumber(kick_dispersion_deg) + " would draw kick angles in [" +
               FormatNumber(kick_deg - kick_dispersion_deg) + ", " +
               FormatNumber(kick_deg + kick_dispersion_deg) +
               "] deg: kick_angle_deg +- it must stay inside (0, 90) deg");
  }
  p.kick_angle_dispersion_rad = DegToRad(kick_dispersion_deg);
  p.cutoff_time_s = r.NumberOr("cutoff_time_s", burn_time_s, 0.1, burn_time_s);
  if (p.vertical_rise_s + p.kick_duration_s > p.cutoff_time_s) {
    r.Fail("kick_duration_s", "vertical rise + kick must end before cut-off (" +
                                  FormatNumber(p.cutoff_time_s) + " s)");
  }
  // The cut-off scales with the dispersed burn time (DrawTruth): the
  // vertical rise and kick, which do not, must end before the shortest.
  const double shortest_cutoff_s = p.cutoff_time_s * (1.0 - vehicle.burn_time_dispersion_fraction);
  if (p.vertical_rise_s + p.kick_duration_s > shortest_cutoff_s) {
    r.Fail("kick_duration_s",
           "vertical rise + kick must end before the shortest dispersed cut-off (" +
               FormatNumber(shortest_cutoff_s) + " s = cut-off x (1 - vehicle.burn_time_dispersion_fraction))");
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

// A uniform draw in (0, 1) that is a pure function of (seed, stream): the
// first of the two uniforms of NormalFromSeed (core/mix64.h), the same
// SplitMix64 hash of the seed and a stream id.
double UniformFromSeed(std::uint64_t seed, std::uint64_t stream) {
  const std::uint64_t a = Mix64(Mix64(seed) ^ stream);
  return (static_cast<double>(a >> 11) + 0.5) * 0x1.0p-53;
}

// Uniform in (-1, 1), symmetric about 0.
double SymmetricUniformFromSeed(std::uint64_t seed, std::uint64_t stream) {
  return 2.0 * UniformFromSeed(seed, stream) - 1.0;
}

// The scenario's vehicle, pitch program and launch site with `draws` applied.
VehicleConfig DrawnVehicle(const Scenario& scenario, const TruthDraws& draws) {
  VehicleConfig vehicle = scenario.vehicle;
  for (double& cd : vehicle.cd) cd *= draws.cd_scale;
  vehicle.thrust_vac_n *= draws.thrust_scale;
  // Same propellant over a longer or shorter burn: the mass flow
  // (VehicleConfig::MassFlow) scales by 1 / burn_time_scale, and with the
  // thrust the vacuum Isp by thrust_scale x burn_time_scale.
  vehicle.burn_time_s *= draws.burn_time_scale;
  return vehicle;
}

PitchProgram DrawnPitchProgram(const Scenario& scenario, const TruthDraws& draws) {
  PitchProgram program = scenario.pitch_program;
  program.kick_angle_rad = draws.kick_angle_rad;
  // The cut-off (the parser's default is the burn-out) scales with the
  // burn time: a default cut-off stays at the dispersed burn-out, a
  // commanded one at the same fraction of it (and never after it).
  program.cutoff_time_s = std::min(program.cutoff_time_s * draws.burn_time_scale,
                                   scenario.vehicle.burn_time_s * draws.burn_time_scale);
  return program;
}

LaunchSite DrawnLaunchSite(const Scenario& scenario, const TruthDraws& draws) {
  LaunchSite site = scenario.launch;
  site.geodetic = draws.launch_site;
  site.azimuth_rad = draws.azimuth_rad;
  return site;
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
    // FITS DATE-OBS and the CCSDS files' epochs are counted from it.
    if (const std::string why = UtcParseError(s.epoch_utc); !why.empty()) r.Fail("epoch_utc", why);
    r.RejectUnknownKeys();
  }
  {
    const ConfigReader r = root.Map("launch");
    s.launch.geodetic = ReadGeodetic(r, -500.0, 10000.0);
    s.launch.azimuth_rad = DegToRad(r.Number("azimuth_deg", -360.0, 360.0));
    s.launch.azimuth_dispersion_rad = DegToRad(r.NumberOr("azimuth_dispersion_deg", 0.0, 0.0, 180.0));
    s.launch.site_dispersion_m = r.NumberOr("site_dispersion_m", 0.0, 0.0, 500e3);
    r.RejectUnknownKeys();
  }
  s.vehicle = ReadVehicle(root.Map("vehicle"));
  s.pitch_program = ReadPitchProgram(root.Map("pitch_program"), s.vehicle);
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

TruthDraws DrawTruth(const Scenario& scenario) {
  // Each draw has its own stream of the seed (eight ASCII characters, like
  // the C_D draw's "CD_disp1"), independent of the C_D, pose and renderer
  // draws and of each other: adding one dispersion to a scenario does not
  // change what the others draw.
  constexpr std::uint64_t kThrustStream = 0x5448525553545F31ull;       // "THRUST_1"
  constexpr std::uint64_t kBurnTimeStream = 0x4255524E54494D31ull;     // "BURNTIM1"
  constexpr std::uint64_t kKickAngleStream = 0x4B49434B414E4731ull;    // "KICKANG1"
  constexpr std::uint64_t kAzimuthStream = 0x415A494D55544831ull;      // "AZIMUTH1"
  constexpr std::uint64_t kSiteRadiusStream = 0x534954455F524431ull;   // "SITE_RD1"
  constexpr std::uint64_t kSiteBearingStream = 0x534954455F415A31ull;  // "SITE_AZ1"
  const std::uint64_t seed = scenario.seed;
  TruthDraws d;
  d.cd_scale = DispersedCdScale(scenario);
  // A dispersion of 0 draws nothing, so the nominal values stay exact.
  if (const double f = scenario.vehicle.thrust_dispersion_fraction; f > 0.0) {
    d.thrust_scale = 1.0 + f * SymmetricUniformFromSeed(seed, kThrustStream);
  }
  if (const double f = scenario.vehicle.burn_time_dispersion_fraction; f > 0.0) {
    d.burn_time_scale = 1.0 + f * SymmetricUniformFromSeed(seed, kBurnTimeStream);
  }
  d.kick_angle_rad = scenario.pitch_program.kick_angle_rad;
  if (const double a = scenario.pitch_program.kick_angle_dispersion_rad; a > 0.0) {
    d.kick_angle_offset_rad = a * SymmetricUniformFromSeed(seed, kKickAngleStream);
    d.kick_angle_rad += d.kick_angle_offset_rad;
  }
  d.azimuth_rad = scenario.launch.azimuth_rad;
  if (const double a = scenario.launch.azimuth_dispersion_rad; a > 0.0) {
    d.azimuth_offset_rad = a * SymmetricUniformFromSeed(seed, kAzimuthStream);
    d.azimuth_rad += d.azimuth_offset_rad;
  }
  d.launch_site = scenario.launch.geodetic;
  if (const double r = scenario.launch.site_dispersion_m; r > 0.0) {
    // Uniform in the disc: radius r sqrt(u), bearing 2 pi u'.
    const double rho = r * std::sqrt(UniformFromSeed(seed, kSiteRadiusStream));
    const double bearing = 2.0 * kPi * UniformFromSeed(seed, kSiteBearingStream);
    d.site_offset_en_m = Eigen::Vector2d(rho * std::sin(bearing), rho * std::cos(bearing));
    const Geodetic& pad = scenario.launch.geodetic;
    const Eigen::Matrix3d enu_from_ecef = EnuFromEcef(pad.latitude_rad, pad.longitude_rad);
    const Eigen::Vector3d moved_ecef =
        EcefFromGeodetic(pad) + enu_from_ecef.transpose() *
                                    Eigen::Vector3d(d.site_offset_en_m.x(), d.site_offset_en_m.y(), 0.0);
    d.launch_site = GeodeticFromEcef(moved_ecef);
    d.launch_site.height_m = pad.height_m;  // the tangent plane rises above the ellipsoid
  }
  return d;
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
  return DrawnVehicle(scenario, DrawTruth(scenario));
}

PitchProgram TruthPitchProgram(const Scenario& scenario) {
  return DrawnPitchProgram(scenario, DrawTruth(scenario));
}

LaunchSite TruthLaunchSite(const Scenario& scenario) {
  return DrawnLaunchSite(scenario, DrawTruth(scenario));
}

TruthTrajectory SimulateScenario(const Scenario& scenario) {
  const TruthDraws draws = DrawTruth(scenario);
  TruthTrajectory truth =
      SimulateFlight(DrawnVehicle(scenario, draws), DrawnPitchProgram(scenario, draws),
                     DrawnLaunchSite(scenario, draws), scenario.flight);
  truth.set_draws(draws);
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
