# A test input of tests/cli (irtrack simulate): data/scenarios/paper.yaml with
# one defect: satellites[0].camera.frame_rate_hz given twice (a duplicate
# must not silently keep the first).
# The reference scenario: Table II of the paper (seed/000_d2b14cb1e75f6d53)
# for the satellites and cameras; the paper gives no vehicle or launch site,
# so these are an illustrative single-stage vehicle (not a real system) and a
# launch site that both satellites see for the whole flight.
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
  # Nobody knows a real target's C_D to better than a few tens of percent:
  # each seed's truth flies this table times exp(N(0, 0.3^2)), the same
  # spread as the estimator's prior on ln(beta) (estimate: below), so a
  # Monte Carlo samples the drag error the impact ellipse claims to cover.
  cd_dispersion_log_sigma: 0.3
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
    # How well the estimator knows this camera's pose, 1 sigma per axis (a
    # constant error each seed draws; 0: exact, as the paper assumes).
    # Trade: --vary 'satellites[*].knowledge.pointing_sigma_urad=0,1,3,10'.
    knowledge: {pointing_sigma_urad: 0.0, position_sigma_m: 0.0}
    camera:
      width_px: 1280
      height_px: 960
      fov_deg: [2.0, 1.6]
      frame_rate_hz: 10.0
      first_frame_s: 0.0
      frame_rate_hz: 20.0   # defect: a second frame_rate_hz
      # Both cameras stare at the middle of the flight (its mean position),
      # so launch, apogee and impact all stay in the 2 x 1.6 deg field.
      pointing: {mode: look_at, latitude_deg: 39.0, longitude_deg: 6.0, altitude_m: 190000.0}
  - id: sat2
    latitude_deg: 0.0
    longitude_deg: 0.0
    altitude_m: 36000000.0
    # How well the estimator knows this camera's pose, 1 sigma per axis (a
    # constant error each seed draws; 0: exact, as the paper assumes).
    # Trade: --vary 'satellites[*].knowledge.pointing_sigma_urad=0,1,3,10'.
    knowledge: {pointing_sigma_urad: 0.0, position_sigma_m: 0.0}
    camera:
      width_px: 1280
      height_px: 960
      fov_deg: [2.0, 1.6]
      frame_rate_hz: 10.0
      first_frame_s: 0.043     # the cameras are not synchronised
      # Both cameras stare at the middle of the flight (its mean position),
      # so launch, apogee and impact all stay in the 2 x 1.6 deg field.
      pointing: {mode: look_at, latitude_deg: 39.0, longitude_deg: 6.0, altitude_m: 190000.0}

# The renderer (irtrack render). Illustrative, representative numbers for a
# staring MWIR camera at GEO; see docs/datasets.md for how they were chosen.
# ASSUMPTION (the paper's): the GEO camera sees the body after burn-out.
# body_intensity_w_per_sr: 200 stands for a ~13 m^2 body (spent stage and
# payload) at ~400 K from boost heating, emissivity 0.8; it gives the body a
# peak-pixel SNR of ~15-30 in midcourse at ~37,500 km. Whether a real GEO
# sensor sees a cold body against the Earth is not settled by the paper:
# data/scenarios/paper_dark_body.yaml is the same scenario with a dark body.
render:
  target:
    plume_intensity_w_per_sr: 1.0e5   # in-band plume during boost: saturates the sensor
    plume_tail_off_s: 0.5             # e-folding time of the plume after cut-off
    plume_length_m: 2000.0            # e-folding length of the plume along -velocity (~2 px)
    plume_width_m: 500.0              # FWHM across the plume
    body_intensity_w_per_sr: 200.0    # hard body, every phase (ASSUMPTION above)
    reentry_heating_m2_per_sr: 1.0e-4 # I_heat = k rho v^3 / 2 after cut-off: ~1e3 W/sr at 50 km
  optics:
    aperture_diameter_m: 0.5
    transmission: 0.7
    band_center_wavelength_m: 4.3e-6  # CO2 band: the surface is hidden, the background low
    psf_sigma_px: 0.7
  detector:
    quantum_efficiency: 0.7
    integration_time_s: 0.05          # half the 0.1 s frame period
    dark_current_e_per_s: 2000.0
    read_noise_e: 30.0
    gain_e_per_dn: 40.0
    full_well_e: 6.0e5                # saturates at 15,500 DN, below the 14-bit ADC limit
    adc_bits: 14
    bias_dn: 500.0
    offset_rms_dn: 0.5                # fixed-pattern offset (after a factory non-uniformity correction)
    prnu_rms: 0.002                   # fixed-pattern gain, relative
    hot_pixels: 20
    hot_pixel_dark_current_e_per_s: 2.0e5
    dead_pixels: 10
  background:
    earth_radiance_w_per_m2_sr: 2.0e-4  # in-band, upper-atmosphere CO2 emission
    clutter_rms_fraction: 0.03
    clutter_scale_px: 48.0
    clutter_drift_px_per_s: [0.05, 0.02]
  # In-band absorption of the target's radiance on its way up (issue 25,
  # render/atmosphere_transmission.h): T = exp(-tau0 exp(-h / H) AirMass),
  # AirMass = 1.34 along both views (48 deg elevation at the launch site).
  # CO2 is well mixed, so its density falls with the pressure scale height
  # (~7-8 km); at 4.3 um the band's transmission lives in the wings of
  # pressure-broadened lines, whose absorption per molecule also falls with
  # pressure, so the band-averaged optical depth falls about twice as fast:
  # H = 4 km. tau0 = 50 (band average; the line centres are far more
  # opaque) puts the burn-through (T = 0.5) at 18.3 km, 50 s after launch;
  # the plume, ~1e3 times brighter than the faintest detectable source,
  # rises above the noise (peak SNR 5) at 9.5 km, 37 s, with T ~ 2e-3.
  # (With H = 7.5 km, tau0 = 50-200 would put the burn-through at 34-45 km
  # and the first detection at ~18-28 km.) The reentry heating is absorbed
  # the same way: brightest at ~20 km (T ~ 0.6), lost below ~8.5 km.
  # Without this section nothing is absorbed (the plume shows from the pad).
  atmosphere:
    zenith_optical_depth: 50.0        # in-band, vertical, from sea level to space
    absorber_scale_height_m: 4000.0   # e-folding height of the in-band optical depth

# The estimator. The paper's ballistic-phase method, with the terminal-phase
# drag an observer would assume: a ballistic coefficient m / (C_D S) of the
# re-entry body (here 4000 kg / (0.25 x 1.33 m^2) = 12,000 kg/m^2; the truth's
# C_D varies with Mach from 0.22 to 0.45, which this constant does not know).
estimate:
  # The plume fades with a 0.5 s e-folding time after cut-off and biases the
  # centroids (~0.3 px) for ~4 s: start 6 s after the detected drop.
  burnout_margin_s: 6.0
  window: ballistic
  drag_model: ballistic_coefficient
  ballistic_coefficient_kgpm2: 12000.0
  # The C_D of a real target is not known: estimate ln(beta) with a 30 %
  # prior, so the impact ellipse carries the drag uncertainty (NEES stays
  # honest where a fixed beta would not be).
  ballistic_coefficient_log_sigma: 0.3
  gravity_degree: 8
  robust_loss_sigma: 3.0
  paper_polynomial_degree: 3
