# A typo (psf_sigma instead of psf_sigma_px) must be an error naming the key.
schema_version: 1
width_px: 160
height_px: 120
frame_rate_hz: 10
psf_sigma_px: 1.0
psf_sigma: 1.0
