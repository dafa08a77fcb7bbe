# Controller profile of the ABB IRC5 (RobotStudio virtual controller) driving the IRB 6640-180/2.55.
# Units: mm, s, rad unless a key says otherwise.  Times are controller time (log time x log_clock_factor).
# Fitted on ../shared/rsdata only, by tools/calibrate_abb_profile.py (see docs/emulator_model.md):
# the same few physical parameters for every case, no per-case tuning.
vendor: ABB
name: abb_irc5
sampling:
  log_period_s: 0.004        # the logger samples every 4 ms (rsdata README)
  log_clock_factor: 1.008    # measured: plateau TCP speed / programmed, median over v50..v1000 runs
time_law:
  # A ramp changing the speed by dv lasts T = ramp_time_s + ramp_time_per_speed_s * dv [m/s], sin^2-shaped
  # (measured: the dips at corners and the passes through fine points ramp by their own speed change;
  # a peak between two slow points is the first part of the ramp toward the programmed speed, and the
  # braking mirrors it: 16 -> 672 -> 16 mm/s, 0.13 s each way, between the fine points of movelll at
  # v1000..vmax).  Only the final stop brakes brake_time_factor longer.  Fitted (steps 3-4 of the tool);
  # the brake factor rescanned with the ramps' joint limit (step 11: 1.10 / 1.15 / 1.273 x 1.3 / 1.4 /
  # 1.5; measured first: the smooth legs' stops are 10-40 % shorter than 1.273 gives).
  ramp_time_s: 0.0362
  ramp_time_per_speed_s: 0.09337
  brake_time_factor: 1.10
  ramp_by_speed_change: true
  brake_only_to_stop: true
  ramp_truncation: true
  rest_ramp_extra_s: 0.02915  # ramps from or to rest (start, stop, fine passes) last this much longer (step 3-4)
  # A ramp between moving speeds (a corner dip) lasts at least this many s per m/s of its top speed,
  # however shallow: measured, 30 deg corner dips of 12 % and 27 % at v1000 take ~0.1 s each way, 50 %
  # at v1500 ~0.14 s, at vmax ~0.15 s; scanned on the whole objective (step 10: 0 / 0.07 / 0.08 / 0.09
  # give 16.43 / 15.38 / 15.38 / 16.16).
  dip_ramp_time_per_speed_s: 0.08
  # The top speed the floor counts, capped (mm/s): the floor was measured on dips up to v1500, and at
  # vmax the ramps between moving speeds are mostly ripples along the joint velocity limits, which the
  # logs follow closely (movel_30_car vmax z10: 1860 mm/s recorded on the fast stretches, 1781 with the
  # floor uncapped, 1803 capped).  Scanned on the whole objective (step 18: 0 / 1400 / 1500 / 1600 /
  # 1800 give 10.676 / 10.461 / 10.469 / 10.469 / 10.471); 1500, not 1400: the v1500 runs, on which
  # the floor was measured, keep it whole.
  dip_ramp_speed_cap_mm_s: 1500
  # Ramps keep every joint's path-acceleration part within this x the acceleration limits (the (q2, q3)
  # table, without joint_acceleration_scale; sin^2 peak = pi/2 x the mean).  Measured, final stop 95 ->
  # 5 % of the TCP speed, v500 / v1000 / v1500 / vmax: the 30 deg cases' (J2 loaded beyond its table
  # value) 0.132 / 0.172 / 0.224 / 0.236 s, the smooth legs' 0.128 / 0.152 / 0.188 / 0.224 s.  Emulated
  # with the brake factor 1.10 and this limit: 0.136 / 0.172 / 0.228 / 0.240 and 0.136 / 0.172 / 0.208 /
  # 0.232 s (1.273 without it: 0.144 / 0.184 / 0.220 / 0.236 and 0.152 / 0.196 / 0.232 / 0.244 s).
  # Step 11 (brake factor 1.10 / 1.15 / 1.273 x this 0 / 1.3 / 1.4 / 1.5).
  ramp_joint_acceleration_scale: 1.4
  max_mean_acceleration_mm_s2: 8100.0  # measured on the vmax ramps: peak 12.7 m/s^2 = pi/2 x 8.1
  max_normal_acceleration_mm_s2: 25170  # fitted (step 3); measured first: ~750 mm/s through a 30 deg z10 corner (radius ~28 mm), 20 m/s^2
  fine_pass_speed_fraction: 0.0        # measured: intermediate fine points passed at ~16 mm/s, no dwell
  fine_pass_speed_min_mm_s: 16.0
  joint_velocity_scale: 1.0            # datasheet joint speeds (robot.yaml); vmax plateaus match them
  joint_acceleration_scale: 2.79       # the (q2, q3) table x 2.79, fitted (step 3): corner speeds at vmax need
                                       # more than the table (identified with another motion; see docs)
blend:
  start_factor: 1.02                   # measured: the corner path starts 1.02 x zone before the waypoint
  linear_weight: 0.4                   # measured: w(s) = 0.4 s + 0.6 (3 s^2 - 2 s^3)
  zone_segment_fraction: 0.5           # RAPID: zone at most half of the adjacent segment
  corner_min_time_s: 0.0026            # measured: z1 corners (2.04 mm of corner path) between collinear
                                       # MoveL cap the speed at 670-860 mm/s (v1000..vmax): 2.04 / 0.0026 = 785
  corner_turn_speed_mm_s: 417.0        # measured: 30 deg corners dip to ~750 / 910 / 1190 / 1490 / 1800 mm/s at
  corner_turn_exponent: 0.3            # z10 / z20 / z50 / z100 / z200 at v1000..vmax alike (v ~ zone^0.3), 15 deg
  corner_turn_angle_exponent: 0.5      # ones (movelll) 1.4 x faster at z10 / z20: v (2 sin(theta/2))^0.5 <= 417
                                       # (L / 10 mm)^0.3, theta the kink at the waypoint (417 = 300 / sqrt(2 sin 15 deg):
                                       # the 30 deg corners of step 8's scan, 260 / 300 / 340: 15.81 / 15.38 / 15.63)
  orientation_turn_rate_deg_s: 20.0    # measured: where the rotation rate jumps by dk (deg/mm), v dk <= 20 + 0.88 w
  orientation_turn_rate_per_mm_deg_s: 0.88  # deg/s, w the orientation window's half-width (mm): movel_30_ori and
                                       # the blade's first junction pass at v dk ~ 19-24 / 32-35 / 43-52 deg/s
                                       # for z1 / z10 / z20 at v1000..vmax alike (docs/emulator_model.md)
  circle_path_frame: false             # RobotStudio runs: ObjectFrame (PathFrame on the real robot)
servo:
  # Deflection model: logged joints = reference + C_j x (joint acceleration of the reference through a
  # second-order filter, its group delay compensated), then a net delay.  The acceleration is split in
  # its path-acceleration part q'(s) s'' (tangential_compliance_s2) and the rest, q''(s) s'^2, the joint
  # path's curvature at speed (compliance_s2).  First C_j: least squares of the recorded path deviation
  # (perpendicular to the kinematic emulation) on J_j r''_j over 75 k samples at v500..v1500 (step 2)
  # x a common scale (step 3) x a scale per joint (step 4); then both split from it by Nelder-Mead
  # (step 5: mean path mismatch and the v300/v500 max-error prediction, 199 runs at v300..vmax); the
  # filter (natural frequency, damping) from step 3; the delay does not change the metrics.
  model: deflection
  compliance_s2: [0.0003882, 0.0003283, 0.0002005, 0.0001224, 0.0001588, 0.0005681]
  # x 0.98 of step 5's fit since the shorter stops (step 12: 0.97 / 0.98 / 0.99 / 1.0, the max-error
  # prediction held to its 0.1 mm target).
  tangential_compliance_s2: [0.0005112, 0.0003529, 0.0001648, 7.369e-05, 7.342e-05, 0.0003737]
  tangential_speed_softening: 0.05     # C_t / (1 + this (v / 1 m/s)^3): path-acceleration part, step 14
  tangential_softening_exponent: 3.0   # chosen on held-out fits (docs/emulator_model.md); 2 fits better in-sample
  tangential_softening_window_s: 0.05  # v = the highest reference TCP speed within +- this (step 14, session 16)
  natural_frequency_rad_s: [164.3, 164.3, 164.3, 164.3, 164.3, 164.3]
  damping: 1.16
  delay_s: 0.022
  # Circle interiors bow toward the centre by a further arc_compliance_s2 x v^2 / R (MoveC only: the
  # recorded arcs bow 1.6-1.9x more than the joint-space model; corners and lines do not): a scan of
  # 0 / 8e-5 / 1e-4 / 1.2e-4 s^2 on the median path mismatch of all runs (step 7).
  arc_compliance_s2: 1.0e-4
  # ... grown as v^1.25 instead of v^2 (the same at 1000 mm/s): the arcs' bow beyond the per-joint
  # model grows about linearly with the speed (movec_30_car 0.044 / 0.098 / 0.196 / 0.288 mm at v300 /
  # v500 / v1000 / v1500), the lines' plateaus keep to v^2.  Step 13: 1.0 / 1.25 / 1.5 / 1.75 / 2.0.
  arc_speed_exponent: 1.25
  # Circle interiors also leave their plane along n x t (n toward the centre, t the direction of
  # motion) by arc_binormal_compliance_s2 x v^2 / R: on the horizontal arcs the recorded path sits
  # 1.4-1.6x further out of the plane than the joint-space model gives, v300 to v1500 alike.  A scan
  # on the median and mean path mismatch (step 17: 0 / 2.5e-5 / 3e-5 / 3.5e-5 / 4e-5 s^2).
  arc_binormal_compliance_s2: 3.0e-5
  # The curvature part's q''(s) averaged over a Gaussian of this standard deviation in time, weighted
  # by the squared speed (a wider, more symmetric response to corners; plateaus and arcs unchanged).
  # Step 17: 0 / 4 / 8 / 12 / 16 ms.
  curvature_smoothing_s: 0.008
  # J1's inertia grows with the square of the wrist centre's distance r from its axis: its torque
  # d/dt(I1 q1') has the part I1' q1', added to J1's curvature-part acceleration as 2 r r' q1' / R^2.
  # R = 1618 mm (median r over the runs) / sqrt(0.6), 0.6 from a scan of the term's weight applied to
  # the emulated joints (0.5 / 0.6 / 0.75 / 1.0) and confirmed in the emulator (R 1800 / 2090 / 2400 mm);
  # the second legs of the 30-degree corner cases bow sideways half as much as J1's acceleration alone
  # predicts.
  swing_inertia_radius_mm: 2090.0
  # The share of the deflection's along-path lead (the TCP ahead of the reference, in accelerations)
  # that shows in the logged timing; a lag (braking) shows whole, and the path's shape is the same
  # either way.  A scan on the speed profile over arc length (step 16).
  along_path_lead_share: 0.6
  # The arm's configuration-dependent compliance on the whole joint acceleration (s^2; calibration
  # step 15): J1 x [1, cos q2, sin q2, cos(q2+q3), sin(q2+q3)] . j1, J2/J3 (rows) from J2/J3's
  # accelerations x j23 + j23_cos_q3 cos q3 + j23_sin_q3 sin q3, J4-J6 x wrist; q2 and q3 held within
  # the recorded configurations' ranges.
  arm_compliance_s2:
    j1: [8.188e-07, -1.872e-05, 2.525e-05, 1.374e-05, -9.25e-06]
    j23: [[4.161e-05, 3.07e-05], [-2.619e-06, -5.176e-06]]
    j23_cos_q3: [[2.98e-05, 3.242e-05], [6.843e-06, -1.66e-05]]
    j23_sin_q3: [[-3.743e-05, -3.398e-05], [-5.103e-05, 1.193e-05]]
    wrist: 2.781e-05
    q2_range_rad: [0.26, 0.94]
    q3_range_rad: [-0.26, 0.76]
fitted: >-
  tools/calibrate_abb_profile.py on ../shared/rsdata (9 cases, 239 RobotStudio runs), 2026-12-13:
  log clock from plateau speeds; servo compliances by least squares of the recorded path deviation on
  J_j r''_j; ramp_time_s, ramp_time_per_speed_s, brake_time_factor, a common compliance scale, the
  acceleration filter, max_normal_acceleration_mm_s2 and joint_acceleration_scale by Nelder-Mead on
  median path mismatch, cycle-time error and (v300, v500) max-error prediction (runs fine, z1..z500 at
  v300..vmax, 199 runs); the compliance split in curvature and path-acceleration parts by Nelder-Mead
  on its servo terms (--servo-split-only, same runs); the arc term by a scan on the median path
  mismatch (--arc-only, 2026-12-21); J1's inertia-rate radius by a scan on the same medians
  (2026-12-22); the dip floor by a scan of the whole objective (--dip-only, 2026-12-22); the brake
  factor with the ramps' joint limit by a grid on the whole objective (--stop-only, 2026-12-22) and
  then a common scale of the path-acceleration compliances by a scan with the max-error prediction
  held to its target (--tangential-scale-only, 2026-12-22); the path-acceleration compliances' speed
  softening by a scan of the same objective (--tangential-softening-only, session 14, exponent 3 by the
  held-out check); the arm's configuration-dependent compliance by iterated weighted least squares of
  the path deviation with one max-error row per v300/v500 run (--arm-compliance-only, session 15); the
  along-path lead share by a scan on the median speed-profile difference (--lead-share-only, session 16);
  the orientation turn budget measured on movel_30_ori and the blade's first junction, and the corner
  turn budget's angle exponent on movelll_30_car's 15 deg corners (session 17).  Geometry constants (start_factor, linear_weight,
  corner_min_time_s, the corner turn budget, acceleration caps) measured on the logs (rsdata README and docs/emulator_model.md).
