# Controller profile of the FANUC R-30iB driving the M-710iC/70.  NO RECORDINGS EXIST for this profile:
# every value below is a documented modelling choice (docs/emulator_model.md, "FANUC profile"), not a fit.
# Units: mm, s, rad unless a key says otherwise.
vendor: FANUC
name: fanuc_r30ib
sampling:
  log_period_s: 0.008        # FANUC position logs / ROBOGUIDE traces at the 8 ms ITP
  log_clock_factor: 1.0      # no clock offset known
time_law:
  # FANUC smooths speed changes with two cascaded FIR acceleration filters (ACC100); the ramp time grows
  # with the programmed speed.  Taken as the ABB fitted law made ~30 % slower (heavier 70 kg class arm,
  # FANUC's longer default acceleration times): T(v) = 0.15 s + 0.10 s per m/s.
  ramp_time_s: 0.15
  ramp_time_per_speed_s: 0.10
  brake_time_factor: 1.0               # FIR filters are symmetric
  max_mean_acceleration_mm_s2: 6000.0
  max_normal_acceleration_mm_s2: 15000.0
  fine_pass_speed_fraction: 0.0        # FINE stops: only the last primitive's FINE is a real stop here too
  fine_pass_speed_min_mm_s: 5.0
  joint_velocity_scale: 1.0            # datasheet joint speeds (robot.yaml)
  joint_acceleration_scale: 1.0        # published estimates (robot.yaml)
  # Off: the planning passes already hold every joint to the published estimates (scale 1.0 above, for
  # ramps and corners alike); the ABB's ramp-shaped limit was measured on its logs' stops, not these.
  ramp_joint_acceleration_scale: 0.0
blend:
  # CNTn: corner rounding = n/100 * v * 0.12 s before and after the corner (clipped to half of each
  # segment): it grows with speed and CNT, it is not a radius.  CNTn keeps at least (n/100)^0.5 of the
  # programmed speed in the corner where the geometry alone would slow it further.
  cnt_blend_time_s: 0.12
  cnt_speed_exponent: 0.5
  start_factor: 1.0
  linear_weight: 0.4                   # the ABB corner-path weight: no FANUC data to do better
  zone_segment_fraction: 0.5
  circle_path_frame: false
servo:
  # The ABB fitted deflection model with one compliance for the whole joint acceleration (its step-4
  # fit; same class of arm: joint deflection = C_j x filtered joint acceleration) and a 10 ms delay; no
  # FANUC data, so the ABB's split in curvature and path-acceleration parts is not carried over.
  model: deflection
  compliance_s2: [0.0005445, 0.0003609, 0.0001734, 0.0001057, 7.094e-05, 0.0004037]
  natural_frequency_rad_s: 164.3
  damping: 1.16
  delay_s: 0.01
fitted: none; modelling choices documented in docs/emulator_model.md (no FANUC recordings exist)
