schema_version: 1
cameras:
  - id: sat1
    position_ecef_m: [42274905.988185719, 2956149.4009654452, 0]
    cam_from_ecef:
      - [-0.061058623217332915, 0.99751114285007625, 0.035261372927587645]
      - [-0.11166421086909138, 0.02827897663081335, -0.99334354756634768]
      - [-0.99186841291664629, -0.064589622778342279, 0.10965961922040686]
    fx_px: 36665.57544368603
    fy_px: 34375.2336573707
    cx_px: 639.5
    cy_px: 479.5
    width_px: 1280
    height_px: 960
    frame_rate_hz: 10
    first_frame_s: 0
    num_frames: 6227
    sensor:
      psf_sigma_px: 0.69999999999999996
      gain_e_per_dn: 40
      read_noise_e: 30
      bias_dn: 500
      adc_bits: 14
      full_well_e: 600000
      integration_time_s: 0.050000000000000003
      saturation_dn: 15500
      adc_max_dn: 16383
      dark_current_e_per_s: 2000
      quantum_efficiency: 0.69999999999999996
      offset_rms_dn: 0.5
      prnu_rms: 0.002
      hot_pixels: 20
      dead_pixels: 10
      sky_background_e: 16523.936945232184
      dark_e: 100
      background_e: 16623.936945232184
      clutter_rms_fraction: 0.029999999999999999
      clutter_scale_px: 48
      aperture_diameter_m: 0.5
      transmission: 0.69999999999999996
      band_center_wavelength_m: 4.3000000000000003e-06
      photon_energy_j: 4.6196415282533218e-20
      electrons_per_irradiance_e_m2_per_w: 1.0413283631183037e+17
  - id: sat2
    position_ecef_m: [42378137, 0, 0]
