# A test input of tests/cli (irtrack simulate): data/scenarios/paper.yaml
# (simulation sections only) with one defect:
# satellites[1].camera.fov_deg has a negative width.
schema_version: 1

scenario:
  name: paper_table2
  seed: 20260101
  epoch_utc: "2030-01-01T00:00:00Z"

launch:
  latitude_deg: 36.0
  longitude_deg: 2.0
  altitude_m: 0.0
  azimuth_deg: 45.0          # heading north-east

vehicle:
  launch_mass_kg: 18000.0
  propellant_mass_kg: 14000.0
  thrust_vac_n: 446000.0     # Isp_vac ~ 260 s at 175 kg/s
  nozzle_exit_area_m2: 0.5
  burn_time_s: 80.0
  reference_area_m2: 1.33    # 1.3 m diameter
  cd_mach: [0.0, 0.8, 1.0, 1.2, 2.0, 3.0, 5.0, 10.0]
  cd:      [0.25, 0.27, 0.45, 0.45, 0.35, 0.30, 0.25, 0.22]
  cl_alpha_per_rad: 2.5
  attitude_time_constant_s: 0.5

pitch_program:
  vertical_rise_s: 8.0
  kick_duration_s: 12.0
  kick_angle_deg: 40.0

flight:
  terminal_altitude_m: 100000.0

line_of_sight:
  light_time: true
  aberration: true
  earth_margin_m: 100000.0

satellites:
  - id: sat1
    latitude_deg: 0.0
    longitude_deg: 4.0
    altitude_m: 36000000.0
    camera:
      width_px: 1280
      height_px: 960
      fov_deg: [2.0, 1.6]
      frame_rate_hz: 10.0
      first_frame_s: 0.0
      # Both cameras stare at the middle of the flight (its mean position),
      # so launch, apogee and impact all stay in the 2 x 1.6 deg field.
      pointing: {mode: look_at, latitude_deg: 39.0, longitude_deg: 6.0, altitude_m: 190000.0}
  - id: sat2
    latitude_deg: 0.0
    longitude_deg: 0.0
    altitude_m: 36000000.0
    camera:
      width_px: 1280
      height_px: 960
      fov_deg: [-2.0, 1.6]
      frame_rate_hz: 10.0
      first_frame_s: 0.043     # the cameras are not synchronised
      # Both cameras stare at the middle of the flight (its mean position),
      # so launch, apogee and impact all stay in the 2 x 1.6 deg field.
      pointing: {mode: look_at, latitude_deg: 39.0, longitude_deg: 6.0, altitude_m: 190000.0}
