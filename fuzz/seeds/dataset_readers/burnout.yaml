schema_version: 1
camera_id: sat1
found: true
method: track_end  # subframe_flux: the step timed inside the frames from their fluxes; log_flux_step: step fit of log10 flux; track_end: end of the target's track (a bound); none: no estimate
t_s: 63.950000000000003
sigma_s: 0.0288675134594817
last_bright_frame: 639
first_dim_frame: -1
track_ids: [1]
