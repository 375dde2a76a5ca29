// SPDX-License-Identifier: MIT
// The simulated world of a scenario YAML: vehicle, launch, pitch program,
// flight options, line-of-sight options and the satellites with their
// cameras. Later stages parse their own sections (render, detect, estimate)
// from the same file; apps/ checks that no unknown top-level key remains.
//
// Keys (units in the names; every physical quantity is required):
//   schema_version: 1
//   scenario: {name, seed, epoch_utc}
//   launch: {latitude_deg, longitude_deg, altitude_m, azimuth_deg,
//            azimuth_dispersion_deg (0), site_dispersion_m (0)}
//   vehicle: {launch_mass_kg, propellant_mass_kg, thrust_vac_n,
//             nozzle_exit_area_m2, burn_time_s, reference_area_m2,
//             cd_mach: [...], cd: [...], cl_alpha_per_rad,
//             attitude_time_constant_s, cd_dispersion_log_sigma (0),
//             thrust_dispersion_fraction (0),
//             burn_time_dispersion_fraction (0)}
//   pitch_program: {vertical_rise_s, kick_duration_s, kick_angle_deg,
//                   cutoff_time_s (optional, default: burn-out),
//                   kick_angle_dispersion_deg (0)}
//   flight: {terminal_altitude_m (100 km), sample_step_s (0.02),
//            max_duration_s (3600)}                        (optional)
//   line_of_sight: {light_time (true), aberration (true),
//                   earth_margin_m (100 km)}                (optional)
//   satellites: - {id, latitude_deg, longitude_deg, altitude_m,
//                  camera: {width_px, height_px, fov_deg: [x, y],
//                           frame_rate_hz, first_frame_s,
//                           pointing: {mode: look_at, latitude_deg,
//                                      longitude_deg, altitude_m}
//                                   | {mode: pan_tilt, pan_deg, tilt_deg}
//                                   | {mode: track_center}},
//                  knowledge: {pointing_sigma_urad, position_sigma_m}}
//                                                          (optional, 0)
//
// Monte Carlo dispersions of the truth vehicle (optional; 0 or absent: the
// nominal flight, exactly). Each is a pure function of (scenario.seed, the
// draw's own stream) (DrawTruth), so one scenario and seed always fly the
// same vehicle, and a campaign's seeds fly different ones:
//   vehicle.cd_dispersion_log_sigma        [0, 2]: C_D table x exp(N(0, s^2));
//   vehicle.thrust_dispersion_fraction     f in [0, 0.5]: thrust_vac_n x
//                                          U(1 - f, 1 + f);
//   vehicle.burn_time_dispersion_fraction  f in [0, 0.5]: burn_time_s x
//                                          U(1 - f, 1 + f), the propellant
//                                          mass unchanged (so the mass flow
//                                          and the Isp change); the cut-off
//                                          (burn-out, or a commanded
//                                          cutoff_time_s) scales with it;
//                                          vertical rise + kick must end
//                                          before the shortest cut-off;
//   pitch_program.kick_angle_dispersion_deg  d in [0, 30]: kick_angle_deg +
//                                          U(-d, d), which must stay in
//                                          (0, 90) deg;
//   launch.azimuth_dispersion_deg          d in [0, 180]: azimuth_deg + U(-d, d);
//   launch.site_dispersion_m               r in [0, 500 km]: the pad moved
//                                          by a uniform draw in a disc of
//                                          radius r (east/north on the
//                                          pad's tangent plane, then back to
//                                          latitude/longitude), height
//                                          unchanged.
// Only the truth flies the draws: the parsed Scenario keeps the nominal
// values, and the TruthTrajectory records the draws (draws()).
//
// knowledge: how well the estimator knows the satellite's camera pose. The
// truth (the rendered frames) uses the exact pose; each seed draws a
// constant attitude error (a rotation of pointing_sigma_urad per camera
// axis: two tilts and the roll about the boresight) and a constant position
// error (position_sigma_m per ECEF axis), and the estimator fits with the
// pose plus those errors (KnownCameras), taking the sigmas as consider
// parameters in its covariance (estimate/consider.h).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/config_reader.h"
#include "sim/flight.h"
#include "sim/line_of_sight.h"
#include "sim/satellite_camera.h"

namespace irtrack::sim {

struct PointingConfig {
  enum class Mode { kLookAt, kPanTilt, kTrackCenter };
  Mode mode = Mode::kLookAt;
  Geodetic look_at;       // kLookAt
  double pan_rad = 0.0;   // kPanTilt
  double tilt_rad = 0.0;  // kPanTilt
};

struct CameraConfig {
  int width_px = 0;
  int height_px = 0;
  double fov_x_rad = 0.0;
  double fov_y_rad = 0.0;
  double frame_rate_hz = 0.0;
  double first_frame_s = 0.0;  // [s] mid-exposure time of frame 0 (the camera's phase)
  PointingConfig pointing;
};

// 1-sigma knowledge errors of a satellite's camera pose (per axis).
struct PoseKnowledge {
  double pointing_sigma_rad = 0.0;  // [rad] about each camera axis
  double position_sigma_m = 0.0;    // [m] along each ECEF axis
  bool IsExact() const { return pointing_sigma_rad == 0.0 && position_sigma_m == 0.0; }
};

struct SatelliteConfig {
  std::string id;
  Geodetic position;
  CameraConfig camera;
  PoseKnowledge knowledge;
};

struct Scenario {
  std::string file;           // where it was read from
  std::string resolved_yaml;  // the whole file as parsed (written to datasets as scenario.yaml)
  std::string name;
  std::uint64_t seed = 0;
  std::string epoch_utc;
  LaunchSite launch;
  VehicleConfig vehicle;
  PitchProgram pitch_program;
  FlightOptions flight;
  LosOptions line_of_sight;
  double earth_margin_m = 100e3;  // [m] atmosphere shell of the occlusion test
  std::vector<SatelliteConfig> satellites;
};

// Reads the sim sections of a scenario file (and schema_version). Throws
// ConfigError naming file:line: key on any bad value; does not check
// top-level keys it does not own.
Scenario ParseScenario(const ConfigReader& root);

// The cameras of a scenario for a given truth (track_center pointing and the
// number of frames, from first_frame_s to impact, depend on it).
std::vector<SatelliteCamera> BuildCameras(const Scenario& scenario, const TruthTrajectory& truth);

// The factor on the truth's C_D table this scenario's seed draws
// (vehicle.cd_dispersion_log_sigma; 1 without a dispersion).
double DispersedCdScale(const Scenario& scenario);

// Everything this scenario's seed draws for the truth (the dispersions
// above, each from its own stream of the seed; the nominal values where a
// dispersion is 0) and the kick angle, azimuth and pad that result.
TruthDraws DrawTruth(const Scenario& scenario);

// What the truth flies, with DrawTruth(scenario): the vehicle (C_D table,
// thrust and burn time scaled), the pitch program (kick angle offset,
// cut-off scaled with the burn time and at most the burn time) and the
// launch site (pad and azimuth). Without dispersions, the scenario's own.
VehicleConfig TruthVehicle(const Scenario& scenario);
PitchProgram TruthPitchProgram(const Scenario& scenario);
LaunchSite TruthLaunchSite(const Scenario& scenario);

// Flies TruthVehicle, TruthPitchProgram and TruthLaunchSite; the result
// carries DrawTruth(scenario) (TruthTrajectory::draws()).
TruthTrajectory SimulateScenario(const Scenario& scenario);

// The pose errors a seed draws for satellite `index` (zero where its
// sigmas are): a rotation vector in camera axes [rad] and an ECEF offset
// [m], each a pure function of (seed, index, axis).
struct PoseError {
  Eigen::Vector3d rotation_rad = Eigen::Vector3d::Zero();
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
};
PoseError DrawPoseError(const Scenario& scenario, size_t index);

// `camera` as an estimator that knows its pose with `error` sees it:
// cam_from_ecef rotated by exp([error.rotation]x) in the camera frame, the
// position offset by error.position_m.
SatelliteCamera WithPoseError(const SatelliteCamera& camera, const PoseError& error);

// The cameras (as BuildCameras gives them, in the scenario's satellite
// order) with each seed's pose errors: what the estimator is told.
std::vector<SatelliteCamera> KnownCameras(const Scenario& scenario,
                                          const std::vector<SatelliteCamera>& cameras);

// Apparent image position of the truth in one camera at frame k.
struct TrackPoint {
  long long frame = 0;
  double t_s = 0.0;
  Eigen::Vector2d pixel = Eigen::Vector2d::Constant(-1.0);  // apparent (u, v) [px]
  bool in_front = false;  // projection defined (target in front of the camera)
  bool in_fov = false;
  bool visible = false;   // in the FOV and the line of sight clears the Earth
  double range_m = 0.0;
  double emit_time_s = 0.0;
};
TrackPoint ApparentTrackPoint(const SatelliteCamera& camera, const TruthTrajectory& truth,
                              long long frame, const LosOptions& options, double earth_margin_m);

}  // namespace irtrack::sim
