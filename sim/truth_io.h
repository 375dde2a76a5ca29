// SPDX-License-Identifier: MIT
// Files of `irtrack simulate` (and of every dataset):
//   truth/trajectory.csv  t_s,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps,lat_deg,lon_deg,alt_m,phase,mass_kg,thrust_n
//   truth/events.yaml     launch, burnout, apogee, terminal, impact: time, geodetic, ECEF state
//   cameras.yaml          per camera: id, position_ecef_m, cam_from_ecef (rows = camera
//                         x, y, z axes in ECEF), fx_px, fy_px, cx_px, cy_px, width_px,
//                         height_px, frame_rate_hz, first_frame_s, num_frames
//   <camera_id>/track.csv frame,t_s,u_px,v_px,in_fov,visible,range_m
//   scenario.yaml         the scenario as parsed (later stages and `evaluate` read it)
// Every file is written atomically (temporary name, then rename).
#pragma once

#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <string>
#include <vector>

#include "sim/flight.h"
#include "sim/satellite_camera.h"
#include "sim/scenario.h"

namespace irtrack::sim {

// trajectory.csv text, sampled every 1/rate_hz from launch to impact (and the impact itself).
std::string TrajectoryCsv(const TruthTrajectory& truth, double rate_hz);
// events.yaml text: the truth's C_D dispersion factor (cd_scale, 1 without
// one), its other Monte Carlo draws when it has any (draws: thrust_scale,
// burn_time_scale, kick_angle_deg, azimuth_deg, launch_lat_deg,
// launch_lon_deg, site_offset_east_m, site_offset_north_m; TruthDraws) and
// the flight events with their time and state.
std::string EventsYaml(const TruthTrajectory& truth);
// `camera_extra`, when not empty, holds one YAML map per camera whose keys
// are appended to that camera's entry after the keys above (the renderer's
// `sensor` block); the keys above are never changed by it.
std::string CamerasYaml(const std::vector<SatelliteCamera>& cameras,
                        const std::vector<YAML::Node>& camera_extra = {});
std::string TrackCsv(const std::vector<TrackPoint>& track);

// Reads cameras.yaml; errors name the file, line and key. Keys other than
// those above (e.g. a renderer's `sensor` block) are left to their readers.
std::vector<SatelliteCamera> ReadCamerasYaml(const std::filesystem::path& path);

// The apparent track of the truth in a camera, one point per frame.
std::vector<TrackPoint> ApparentTrack(const SatelliteCamera& camera, const TruthTrajectory& truth,
                                      const Scenario& scenario);

// Writes truth/, cameras.yaml and <id>/track.csv under `dir` (which exists).
// `camera_extra` as in CamerasYaml.
void WriteSimulation(const std::filesystem::path& dir, const Scenario& scenario,
                     const TruthTrajectory& truth, const std::vector<SatelliteCamera>& cameras,
                     const std::vector<YAML::Node>& camera_extra = {});

// The human summary printed by `irtrack simulate`: range, apogee, burn-out
// state, flight time, and per camera the metres per pixel at the target and
// the share of frames in which the target is visible (a camera that never
// sees the target is said plainly).
std::string SimulationSummary(const Scenario& scenario, const TruthTrajectory& truth,
                              const std::vector<SatelliteCamera>& cameras);

}  // namespace irtrack::sim
