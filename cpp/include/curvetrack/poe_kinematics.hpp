// Product-of-exponentials forward kinematics, Jacobian and warm-started Newton IK of a 6R arm from its
// zero geometry, for the hot loops (the tool-roll stepping, primitive fitting, the emulator's planning
// nodes).  Derived once from the robot's zero geometry (joint axes and points at q = 0, all revolute),
// it is a constant object: every method is const and thread-safe, no workspace, no allocation.  It
// gives the same pose and geometric Jacobian as curvetrack::Kinematics (KDL) at a fraction of the cost
// (KDL's solvers allocate and dispatch per call).
#pragma once

#include <array>

#include "curvetrack/robot.hpp"
#include "curvetrack/types.hpp"

namespace curvetrack {

class PoeKinematics {
 public:
  /// Kinematics of the TCP `flange_T_tcp` (mm) on `robot`.  Throws KinematicStructureError when a
  /// joint is not revolute (the zero geometry then does not describe the chain), InvalidInputError
  /// for a non-finite tool frame.
  PoeKinematics(const RobotModel& robot, const Pose& flange_T_tcp);

  /// TCP pose in the base frame (mm).  No argument checks (hot path): q must be finite.
  Pose fk(const Vector6d& q) const;
  /// TCP position and rotation only (cheaper than building an Isometry).
  void fk(const Vector6d& q, Eigen::Vector3d& position, Eigen::Matrix3d& rotation) const;
  /// Pose and geometric Jacobian at the TCP in the base frame, rows [v (mm/rad); w (rad/rad)].
  void fk_jacobian(const Vector6d& q, Eigen::Vector3d& position, Eigen::Matrix3d& rotation, Jacobian6d& J) const;
  void fk_jacobian(const Vector6d& q, Pose& pose, Jacobian6d& J) const;

  /// Newton iterations on `q` (warm start) towards `target`; at most `max_iterations` steps, stops
  /// early below 1e-7 mm / 1e-10 rad or after a step below `final_step_rad` (Newton converges
  /// quadratically: after a step of m rad the residual is ~1.5e3 m^2 mm, 1e-7 mm for the default).
  /// Returns the final position error (mm) + orientation error (rad) * 1000, estimated from the last
  /// step when it stops on the step size.  Steps are clamped to 0.5 rad per joint so that a bad seed
  /// cannot explode.
  double solve_near(const Pose& target, Vector6d& q, int max_iterations = 8, double final_step_rad = 1e-5) const;

  /// Where a point fixed to the link after joint `joints` (0..6) is at q (base frame, mm), given where
  /// it is at q = 0: joints 1..`joints` move it.  No argument checks (hot path).
  Eigen::Vector3d link_point(const Vector6d& q, int joints, const Eigen::Vector3d& p_at_zero) const;

  /// 6-vector pose error [p_target - p; rotation vector of R_target R^T] (mm, rad), base frame.
  static Vector6d pose_error(const Pose& target, const Pose& current);

  const Pose& flange_T_tcp() const { return flange_T_tcp_; }

 private:
  void chain_product(const Vector6d& q, Eigen::Vector3d& p, Eigen::Matrix3d& R, std::array<Eigen::Vector3d, 6>* w,
                     std::array<Eigen::Vector3d, 6>* o) const;

  std::array<Eigen::Vector3d, 6> axis_;   // unit joint axes at q = 0 (base frame)
  std::array<Eigen::Vector3d, 6> point_;  // a point on each axis at q = 0 (mm)
  Eigen::Matrix3d home_R_;                // base_T_tcp at q = 0
  Eigen::Vector3d home_p_;
  Pose flange_T_tcp_;
};

}  // namespace curvetrack
