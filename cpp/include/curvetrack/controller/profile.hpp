// Controller profile: the parameters of a vendor controller's motion behaviour (sampling, time law,
// corner blending, joint-limit handling, servo response), read from robots/<robot>/controller.yaml.
// Every value there carries a note of where it comes from (measured on recordings, datasheet, or a
// documented modelling choice).  Times are controller time unless a name says log time.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <string>

#include "curvetrack/robot.hpp"
#include "curvetrack/types.hpp"

namespace curvetrack::controller {

enum class ControllerVendor { Abb, Fanuc };

/// How the logged joints follow the controller's reference (servo.hpp).
enum class ServoModel {
  LowPass,     ///< each joint a delay-compensated second-order low-pass of its reference
  Deflection,  ///< the reference plus a compliance times the (filtered) joint acceleration
};

/// Deflection model, optional: a configuration-dependent compliance of the arm on the whole joint
/// acceleration a (both parts, unsoftened, through the servo filter), added to the per-joint
/// compliances.  J1 deflects with its own acceleration times
///   j1[0] + j1[1] cos q2 + j1[2] sin q2 + j1[3] cos(q2 + q3) + j1[4] sin(q2 + q3)   (s^2),
/// J2 and J3 (rows) with the accelerations of J2 and J3 (columns) times
///   j23 + j23_cos_q3 cos q3 + j23_sin_q3 sin q3   (2 x 2, s^2),
/// J4-J6 with their own accelerations times `wrist` (s^2); q the reference joints at the same time,
/// held within q2_range_rad / q3_range_rad (the configurations the coefficients were fitted on: a
/// trigonometric fit is not extrapolated).
/// The arm's inertia seen by J1 changes with its reach (q2, q3) and J2/J3's inertia matrix with the
/// elbow angle q3, coupling the two; ABB logs: the starts and stops deflect differently from case to
/// case in a way one per-joint compliance cannot follow (docs/emulator_model.md, calibration step 15).
struct ArmCompliance {
  std::array<double, 5> j1{};
  Eigen::Matrix2d j23 = Eigen::Matrix2d::Zero();
  Eigen::Matrix2d j23_cos_q3 = Eigen::Matrix2d::Zero();
  Eigen::Matrix2d j23_sin_q3 = Eigen::Matrix2d::Zero();
  double wrist = 0.0;
  std::array<double, 2> q2_range_rad{-M_PI, M_PI};
  std::array<double, 2> q3_range_rad{-M_PI, M_PI};

  /// J1's coefficient at (q2, q3) (s^2).
  double j1_at(double q2, double q3) const {
    q2 = std::clamp(q2, q2_range_rad[0], q2_range_rad[1]);
    q3 = std::clamp(q3, q3_range_rad[0], q3_range_rad[1]);
    return j1[0] + j1[1] * std::cos(q2) + j1[2] * std::sin(q2) + j1[3] * std::cos(q2 + q3) + j1[4] * std::sin(q2 + q3);
  }
  /// J2/J3's 2 x 2 coefficients at q3 (s^2).
  Eigen::Matrix2d j23_at(double q3) const {
    q3 = std::clamp(q3, q3_range_rad[0], q3_range_rad[1]);
    return j23 + j23_cos_q3 * std::cos(q3) + j23_sin_q3 * std::sin(q3);
  }
  /// The joint deflections (rad) for filtered joint accelerations a (rad/s^2) at (q2, q3).
  Vector6d deflection(const Vector6d& a, double q2, double q3) const {
    Vector6d d;
    d[0] = j1_at(q2, q3) * a[0];
    d.segment<2>(1) = j23_at(q3) * a.segment<2>(1);
    d.tail<3>() = wrist * a.tail<3>();
    return d;
  }
};

struct ControllerProfile {
  ControllerVendor vendor = ControllerVendor::Abb;
  std::string name;     ///< e.g. "abb_irc5"
  std::string source;   ///< file it was read from ("" when built in code)

  // ---- sampling and clock --------------------------------------------------------------------
  /// Period of the controller's position log (s of log time): ABB 0.004, FANUC 0.008.
  double sample_period_s = 0.004;
  /// Controller time per log time: the log clock reads `1 / log_clock_factor` of the controller's
  /// time, so that plateau speeds in log time are log_clock_factor x programmed (ABB VC: 1.008).
  double log_clock_factor = 1.0;

  // ---- time law --------------------------------------------------------------------------------
  /// Duration of a speed ramp 0 -> v (s): ramp_time_s + ramp_time_per_speed_s * v [m/s].  The ramp
  /// has the shape v sin^2(pi t / (2 T)) (ABB VC) and equal duration/distance to a constant-
  /// acceleration ramp of acceleration v / T.
  double ramp_time_s = 0.115;
  double ramp_time_per_speed_s = 0.072;  ///< s per (m/s)
  /// Braking ramps last this factor longer than acceleration ramps.
  double brake_time_factor = 1.27;
  /// true: a ramp changing the speed by dv lasts ramp_time_s + ramp_time_per_speed_s * dv (speed dips
  /// at corners and passes through fine points ramp faster than the start, as in the ABB logs);
  /// false: every ramp uses the mean acceleration v_prog / T(v_prog) of the programmed speed.
  bool ramp_by_speed_change = false;
  /// true: brake_time_factor applies only to ramps that end at a standstill (ABB logs: the dips at
  /// corners and fine passes are symmetric, the final stop is longer).
  bool brake_only_to_stop = false;
  /// true: an acceleration cut short by the next braking (a peak between slow points) follows the
  /// first part of the full ramp toward the programmed speed, and the braking mirrors it (ABB logs:
  /// 16 -> 672 -> 16 mm/s between fine points of a v1000 program, 0.13 s each way); false: every ramp
  /// run is reshaped into a complete sin^2 ramp between its own end speeds.
  bool ramp_truncation = false;
  /// With ramp_by_speed_change: ramps from or to rest (the start, the stop, passes through fine points at
  /// fine_pass_speed_min_mm_s) last this much longer (s).  ABB logs: 0 -> 1000 mm/s and the ramps into and
  /// out of fine points take ~0.2 s, corner dips of a similar change ~0.13 s.
  double rest_ramp_extra_s = 0.0;
  /// With ramp_by_speed_change: a ramp between two moving speeds (a corner dip, a change of programmed
  /// speed) lasts at least this many s per m/s of its top speed, however small its speed change; 0 =
  /// no such floor.  ABB logs: a 30 deg corner dip of 12 % or 27 % at v1000 takes ~0.1 s each way,
  /// as long as one of 50 % at v1500 takes ~0.14 s.
  double dip_ramp_time_per_speed_s = 0.0;
  /// The top speed that floor counts is capped here (mm/s; 0 = no cap): above it the floor holds at
  /// dip_ramp_time_per_speed_s x this.  ABB logs: the floor was measured on corner dips up to v1500;
  /// at vmax the ramps between moving speeds are mostly ripples along the joint velocity limits, which
  /// the recorded speed follows more closely than a floor growing with the top speed lets it (at
  /// movel_30_car vmax z10 the fast stretches run at 1860 mm/s recorded, 1781 with the floor uncapped,
  /// 1803 with it capped at 1500 mm/s).
  double dip_ramp_speed_cap_mm_s = 0.0;
  /// Joint acceleration capability of a ramp (start, stop, corner dip, fine pass) as a multiple of the
  /// robot's acceleration limits (the (q2, q3) table for J1-J3), without joint_acceleration_scale; 0 =
  /// no such limit.  A ramp's mean path acceleration a is at most 2/pi x min over its nodes and joints
  /// of this x alpha_j / |dq_j/ds|, so that the sin^2 peak (pi/2 x the mean) of the path-acceleration
  /// part q' a stays within it; the ramp keeps its sin^2 shape and gets longer.  The curvature part
  /// (corners) keeps the joint_acceleration_scale limits.  ABB logs (final stop, 95 -> 5 % of the TCP
  /// speed, v1000 / v1500 / vmax): the 30 deg cases, whose stop loads J2 beyond its table value, take
  /// 0.172 / 0.224 / 0.236 s, the smooth legs 0.152 / 0.188 / 0.224 s: one brake factor cannot give
  /// both (docs/emulator_model.md).
  double ramp_joint_acceleration_scale = 0.0;
  /// Cap on the mean tangential acceleration of a ramp (mm/s^2); the sin^2 peak is pi/2 times this.
  double max_mean_acceleration_mm_s2 = 8100.0;
  /// Cap on the TCP normal (centripetal) acceleration in corner paths (mm/s^2): gives the corner
  /// speed dips at high speed / small zones.
  double max_normal_acceleration_mm_s2 = 20000.0;
  /// Speed at which an intermediate fine point is passed (mm/s), as a fraction of the programmed
  /// speed and with a floor; there is no dwell.
  double fine_pass_speed_fraction = 0.05;
  double fine_pass_speed_min_mm_s = 16.0;
  /// Joint velocity limits used by the path planner: datasheet x this factor.
  double joint_velocity_scale = 1.0;
  /// Joint acceleration limits (RobotModel table) x this factor.
  double joint_acceleration_scale = 1.0;

  // ---- corner paths (ABB zones) ------------------------------------------------------------------
  /// The blend starts blend_start_factor x zone before the waypoint and ends as far after it.
  double blend_start_factor = 1.02;
  /// Velocity-direction weight w(s) = a s + (1 - a)(3 s^2 - 2 s^3), s in [0, 1] across the blend.
  double blend_linear_weight = 0.4;
  /// Largest fraction of an adjacent segment a zone may take (ABB: half).
  double zone_segment_fraction = 0.5;
  /// Shortest time a corner path may take (s; 0 = no such limit): the speed in the middle of a corner
  /// is at most its length / this.  ABB logs: z1 corners between collinear MoveL cap the speed near
  /// 800 mm/s at v1000..vmax (2.04 mm of corner path), z10 corners never do.
  double corner_min_time_s = 0.0;
  /// Turn speed budget of a Cartesian corner path (mm/s; 0 = no such limit): in the middle of the corner,
  /// v (2 sin(theta / 2))^corner_turn_angle_exponent <= corner_turn_speed_mm_s * (L / 10 mm)^corner_turn_exponent
  /// for a kink of theta between the two moves' tangents at the waypoint and a corner path of length L
  /// (exponent 1: the velocity change across the corner).  ABB logs: 30 deg corners dip to about 750 /
  /// 910 / 1190 / 1490 / 1800 mm/s for z10 / z20 / z50 / z100 / z200 at v1000..vmax alike, v ~ z^0.3,
  /// flatter than any curvature (v ~ z^0.5) or corner-time (v ~ z) limit; 15 deg corners 1.4 x faster
  /// than 30 deg ones at z10 and z20, not 2 x: v ~ (2 sin(theta / 2))^-0.5.
  double corner_turn_speed_mm_s = 0.0;
  double corner_turn_exponent = 0.3;
  double corner_turn_angle_exponent = 1.0;
  /// Orientation turn budget of a junction whose rotation rate (rad/mm of path) jumps by dk (deg/s;
  /// 0 = no such limit): in the middle of its corner path the angular-velocity change v dk is at most
  /// orientation_turn_rate_deg_s + orientation_turn_rate_per_mm_deg_s * w, w the half-width of the
  /// junction's orientation window (mm).  ABB logs: a 30 deg turn of the rotation axis at 0.045 deg/mm
  /// (movel_30_ori) and the blade's first MoveC junction (0.048 deg/mm) pass at v dk of about 19-24 /
  /// 32-35 / 43-52 deg/s for z1 / z10 / z20 at v1000..vmax alike, linear in the window (not a power).
  double orientation_turn_rate_deg_s = 0.0;
  double orientation_turn_rate_per_mm_deg_s = 0.0;
  /// MoveC orientation: false = ObjectFrame (slerp start -> end by arc fraction, RobotStudio runs),
  /// true = PathFrame (relative to the circle's path frame, RAPID default on the real robot).
  bool circle_path_frame = false;

  // ---- FANUC termination (CNT) -------------------------------------------------------------------
  /// Corner rounding of CNTn: the blend extends cnt/100 * v * cnt_blend_time_s (mm) before and after
  /// the waypoint (grows with speed and CNT, clipped like ABB zones).
  double cnt_blend_time_s = 0.12;
  /// CNTn corner speed floor: the speed at the corner is at least (cnt/100)^cnt_speed_exponent of the
  /// programmed speed where the path would otherwise stop (CNT0 stops briefly, without FINE's settling).
  double cnt_speed_exponent = 0.5;

  // ---- servo tracking (logged joints vs the controller's reference) ------------------------------
  /// Per joint a second-order low-pass x'' = w^2 (r - x) - 2 zeta w x' (natural frequency w, rad/s;
  /// 0 = ideal tracking) whose group delay 2 zeta / w is compensated (the controller's feed-forward),
  /// followed by a net delay (s): x_j(t) = LPF_j[r_j](t + 2 zeta_j / w_j - delay_j).  It smooths the
  /// reference: corners are cut a little more and straight lines bow in proportion to the joint
  /// accelerations (r''/w^2 in the quasi-static limit), with per-joint differences moving the TCP off
  /// the path; stops settle without overshoot for zeta >= 1.
  ServoModel servo_model = ServoModel::LowPass;
  /// Deflection model: x_j(t) = r_j(t - delay_j) + C_j * a_j(t - delay_j), a_j the joint acceleration of
  /// the reference seen through the same second-order filter (natural frequency, damping; its group
  /// delay compensated).  C_j (s^2) = servo_compliance_s2: joint deflection per joint acceleration
  /// (per its curvature part when servo_tangential_compliance_s2 is set).
  /// The filter only shapes the deflection; the reference timing (ramps, dips) passes unchanged.
  Vector6d servo_compliance_s2 = Vector6d::Zero();
  /// Deflection model, optional: a separate compliance for the part of the joint acceleration that
  /// speeds the path up or down, q'(s) s'' (q' = dq/ds along the TCP arc length s); servo_compliance_s2
  /// then applies to the rest, q''(s) s'^2 (the joint path's curvature at speed).  Unset: one
  /// compliance for both.  ABB logs: straight-line plateaus and ramps deflect J1 differently.
  std::optional<Vector6d> servo_tangential_compliance_s2;
  /// Deflection model with a tangential compliance: the path-acceleration part deflects less at speed,
  /// with servo_tangential_compliance_s2 / (1 + this x (v / 1000 mm/s)^servo_tangential_softening_exponent),
  /// v the reference TCP speed (mm/s of the controller's clock); 0 = off.  ABB logs: the stops and
  /// starts of v1000-vmax deflect less per unit of path acceleration than those of v300-v500 (the best
  /// common scale of the six tangential compliances, run by run: 1.0 at v300, 0.95 at v500, 0.9 at
  /// v1000 and v1500, 0.8 at vmax), where the curvature part keeps one scale at every speed.
  double servo_tangential_speed_softening = 0.0;
  /// The softening's power of the speed (> 0).
  double servo_tangential_softening_exponent = 2.0;
  /// Deflection model with a softening: its speed v is the highest reference TCP speed within +- this
  /// (s) of the sample (0 = the sample's own).  ABB logs: the stops from high speed deflect less per unit
  /// of path acceleration than the slow ones from the first samples of their braking on, and so do the
  /// ends of the starts.
  double servo_tangential_softening_window_s = 0.0;
  /// Deflection model, optional: a symmetric 6x6 compliance (s^2) coupling the joints, for the curvature
  /// part of the acceleration (all of it without a tangential compliance), or with a coupling window
  /// for its slow component.  ABB logs: constant-speed arcs bow 1.6-1.9x more than the per-joint model
  /// predicts; on constant-speed stretches a coupled compliance leaves an RMS of 0.04 of the 0.15 mm
  /// the kinematic path leaves.  Not set in the shipped profiles (docs/emulator_model.md, Known gaps).
  std::optional<Matrix6d> servo_compliance_matrix_s2;
  /// With the matrix: the matrix deflects with the curvature part's slow component (s'^2 times the
  /// s'^2-weighted moving average of q''(s) over +- this, s), servo_compliance_s2 with the rest (corner
  /// pulses); 0 = the matrix takes all of it.
  double servo_coupling_window_s = 0.0;
  /// Deflection model: the curvature part q''(s) s'^2 takes q''(s) averaged over a Gaussian window in
  /// time of this standard deviation (s), weighted by s'^2 (0 = off; zero at rest like the part itself;
  /// needs servo_tangential_compliance_s2 and the reference's arc length samples).  Plateaus and arcs
  /// keep their load; a corner's pulse spreads over both sides of the corner.  ABB logs: at 30-degree corners the recorded path leaves the
  /// line 10-15 mm before the corner path starts and rejoins the next one later than a causal filter
  /// of the acceleration gives (a wider, more symmetric response), and fast corners bow less.
  double servo_curvature_smoothing_s = 0.0;
  /// Deflection model: circle interiors (MoveC) additionally bow toward the centre by this times
  /// v^2 / R (mm; v the reference TCP speed, R the radius), faded in and out over the first and last
  /// 10 mm of the interior.  ABB logs: the arcs bow more than the joint-space model predicts, and
  /// neither corners nor lines show it (a term on every curved stretch overshoots the corners).
  double servo_arc_compliance_s2 = 0.0;
  /// Deflection model: the arc term grows as the speed to this power, equal to the v^2 law at
  /// 1000 mm/s: the bow is servo_arc_compliance_s2 x (1000 mm/s)^2 x (v / 1000 mm/s)^this / R.  ABB
  /// logs: the arcs' bow beyond the per-joint model grows about linearly with the speed (movec_30_car
  /// 0.044 / 0.098 / 0.196 / 0.288 mm at v300 / v500 / v1000 / v1500, movec_smooth 0.030 / 0.066 / 0.150
  /// / 0.247 mm), where the lines' plateaus keep to v^2.
  double servo_arc_speed_exponent = 2.0;
  /// Deflection model: circle interiors (MoveC) also leave their plane, along n x t (n the unit vector
  /// toward the centre, t the direction of motion), by this times v^2 / R (mm; v the reference TCP
  /// speed, R the radius; negative: the other side), faded in and out with the arc term.  ABB logs: on
  /// the horizontal arcs of movec_30_car and movec_smooth the recorded path sits 1.4-1.6x further out of
  /// the plane than the joint-space model gives, from v300 to v1500 alike (a v^2 law), while the in-plane
  /// bow matches; the tilted arcs of the blade gain from this direction, not from the world vertical.
  double servo_arc_binormal_compliance_s2 = 0.0;
  /// Deflection model: J1's inertia rate (mm; 0 = off).  J1's inertia grows with the square of the
  /// wrist centre's distance r from its axis, so its torque d/dt(I1 q1') has the part I1' q1' besides
  /// I1 q1'': J1's curvature-part acceleration gets 2 r r' q1' / R^2, R = this radius of gyration.  ABB
  /// logs: the second legs of the 30-degree corner cases (the arm reaching out while J1 turns) bow half
  /// as much sideways as J1's acceleration alone predicts.
  double servo_swing_inertia_radius_mm = 0.0;
  /// Deflection model, optional: the arm's configuration-dependent compliance (ArmCompliance).
  std::optional<ArmCompliance> servo_arm_compliance;
  /// Deflection model: the share of the deflection's along-path lead (the TCP ahead of the reference, as
  /// in accelerations) that shows in the logged timing; a lag (behind it, as in braking) shows whole.
  /// 1 = the joints as deflected; 0 = an accelerating TCP passes the deflected path at the reference's
  /// timing.  The path keeps its shape either way: only when each of its points is passed changes.
  /// ABB logs: the recorded speed over arc length lies between the two in the accelerations, while the
  /// stops' timing (cycle times) wants the whole lag.
  double servo_along_path_lead_share = 1.0;
  Vector6d servo_natural_frequency_rad_s = Vector6d::Zero();
  Vector6d servo_damping = Vector6d::Ones();
  Vector6d servo_delay_s = Vector6d::Zero();

  std::string fitted_note;  ///< how the parameters were obtained (from the yaml)

  /// Reads a controller.yaml; RobotModelError naming the file and key.
  static ControllerProfile load(const std::string& path);
  /// The profile of a robot: <robot folder>/controller.yaml, or the vendor default when absent.
  static ControllerProfile for_robot(const RobotModel& robot);
  /// Built-in defaults of a vendor (the values above with the vendor's sampling).
  static ControllerProfile defaults(ControllerVendor vendor);
  /// InvalidInputError naming the first bad value.
  void check() const;
};

}  // namespace curvetrack::controller
