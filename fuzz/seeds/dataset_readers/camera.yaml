# Camera description for `irtrack detect --frames DIR --camera-yaml FILE`:
# frames from elsewhere (not rendered by irtrack). Loaded by
# tests/detect/dataset_io_test.cc.
schema_version: 1
id: lab_camera
width_px: 160
height_px: 120
frame_rate_hz: 10
first_frame_s: 0.0
psf_sigma_px: 1.0
gain_e_per_dn: 4.0
saturation_dn: 15200
