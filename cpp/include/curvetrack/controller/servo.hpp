// Servo tracking model: the logged joints as a function of the controller's reference joints.
//
// Two forms (ControllerProfile::servo_model):
//  * LowPass: per joint a second-order low-pass x'' = w^2 (r - x) - 2 zeta w x' (stepped exactly
//    per sample for an input linear in between), read ahead by its group delay
//    2 zeta / w (the controller's feed-forward compensates the servo lag), then delayed by the net
//    delay: x_j(t) = LPF_j[r_j](t + 2 zeta_j / w_j - delay_j).  Quasi-statically r + (2 zeta^2 - 1) r''/w^2;
//    it also smooths the timing (ramps, speed dips at fine points).
//  * Deflection: x_j(t) = r_j(t - delay_j) + C_j a_j(t - delay_j), a_j = the reference's joint
//    acceleration through the same filter (group delay compensated); optionally with a compliance of
//    its own for the path-acceleration part q'(s) s'' of a_j, and a coupled 6x6 compliance for the
//    slow component of the rest (its s'^2-weighted moving average: plateaus, arcs; the per-joint C_j
//    keep the corner pulses), and a configuration-dependent arm compliance on the whole filtered
//    acceleration (ArmCompliance: J1 by the reach, J2/J3 coupled by the elbow angle, J4-J6 one extra).
//    The deviation from the path is
//    proportional to the joint accelerations (what a linear regression of the recorded path
//    deviation finds: straight lines bow with v^2, ramps and corners push the TCP along the
//    acceleration); the filter keeps short acceleration pulses from giving full deflection, and the
//    reference timing passes unchanged.
// The Deflection model's timing along its own path (ControllerProfile::servo_along_path_lead_share)
// needs the kinematics too: Controller::run measures the along-path coordinates, retime_along_path moves
// the samples.
// The Deflection model's arc term (ControllerProfile::servo_arc_compliance_s2, a Cartesian bow of circle
// interiors) needs the path geometry, which this joint-space model does not see: Controller::run adds it
// to the tracked joints.
#pragma once

#include <optional>
#include <vector>

#include "curvetrack/controller/profile.hpp"
#include "curvetrack/types.hpp"

namespace curvetrack::controller {

struct ServoResponse {
  ServoModel model = ServoModel::LowPass;
  Vector6d compliance_s2 = Vector6d::Zero();         ///< Deflection: C_j (s^2)
  /// Deflection: compliance for the path-acceleration part q'(s) s'' of the joint acceleration (unset:
  /// compliance_s2 for all of it; needs the reference's arc length samples).
  std::optional<Vector6d> tangential_compliance_s2;
  /// Deflection with a tangential compliance: it is divided by 1 + this x (v / 1000 mm/s)^exponent at
  /// the reference TCP speed v (0 = off).
  double tangential_speed_softening = 0.0;
  double tangential_softening_exponent = 2.0;
  /// The softening's speed: the highest reference TCP speed within +- this (s) of the sample (0 = the
  /// sample's own).
  double tangential_softening_window_s = 0.0;
  /// Deflection: a coupled (symmetric) compliance for the curvature part (with a window: its slow
  /// component; compliance_s2 the rest).
  std::optional<Matrix6d> compliance_matrix_s2;
  /// With the matrix: the half-width (s) of the slow component's s'^2-weighted moving average; 0 = the
  /// matrix takes all of the curvature part.
  double coupling_window_s = 0.0;
  /// Deflection: the curvature part's q''(s) averaged over a Gaussian of this standard deviation (s) in
  /// time, weighted by s'^2 (0 = off; needs tangential_compliance_s2, without which it is ignored, and
  /// the reference's arc length samples).
  double curvature_smoothing_s = 0.0;
  /// Deflection: J1's radius of gyration (mm) for its inertia-rate term 2 r r' q1' / R^2 (0 = off; needs
  /// the wrist centre's squared distance r^2 from J1's axis per reference sample).
  double swing_inertia_radius_mm = 0.0;
  /// Deflection: the arm's configuration-dependent compliance on the whole filtered acceleration.
  std::optional<ArmCompliance> arm_compliance;
  Vector6d natural_frequency_rad_s = Vector6d::Zero();  ///< 0 = ideal (LowPass) / unfiltered (Deflection)
  Vector6d damping = Vector6d::Ones();
  Vector6d delay_s = Vector6d::Zero();

  static ServoResponse of(const ControllerProfile& p);
};

/// Reference samples r[k] at t = k * dt (held before 0 and after the end), with the TCP arc length
/// s_mm[k] of each (needed by a tangential compliance; may be empty otherwise) and the squared distance
/// swing_r2_mm2[k] of the wrist centre from J1's axis (needed by the inertia-rate term; may be empty
/// otherwise).  Returns the tracked joints on the same grid: element i is at reference time
/// (i - offset) * dt, element 0 being the last sample still at the start state (a read-ahead output may
/// leave it before the reference does, offset >= 0), and the output runs on until every joint is within
/// `settle_tol_rad` of the final reference (at most 5 s more; the last sample is then set to the final
/// reference).
std::vector<Vector6d> track_reference(const std::vector<Vector6d>& r, const std::vector<double>& s_mm, double dt,
                                      const ServoResponse& servo, double settle_tol_rad, long& offset,
                                      const std::vector<double>& swing_r2_mm2 = {});

/// Moves the samples of a trajectory along its own path: output sample i is `q` where its along-path
/// coordinate `sigma_mm` reaches `target_mm[i]` (linear between samples).  sigma_mm[i] is where sample i
/// lies along the path (any monotone measure, e.g. the reference arc length plus the deflection's
/// along-path part); it is made non-decreasing first, and the output never goes back along the samples,
/// so a target that falls back holds the sample.  Targets before the first sample give the first, past
/// the last the last; the last output sample is q's last.  All three have one entry per sample.
std::vector<Vector6d> retime_along_path(const std::vector<Vector6d>& q, std::vector<double> sigma_mm,
                                        const std::vector<double>& target_mm);

}  // namespace curvetrack::controller
