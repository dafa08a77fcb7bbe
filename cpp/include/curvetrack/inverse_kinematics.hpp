// Analytic inverse kinematics for ortho-parallel arms with a spherical wrist (the industrial 6R
// layout: J1 vertical, J2 parallel to J3 and perpendicular to J1, J4-J6 intersecting in one point).
// The parameters are derived from the chain's zero geometry; any axis signs are allowed.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "curvetrack/robot.hpp"
#include "curvetrack/types.hpp"

namespace curvetrack {

/// Which of the (up to) 8 analytic solutions a joint vector belongs to.
struct IkBranch {
  bool front = true;        ///< wrist centre in front of J1 (on the side the arm points at q = 0)
  bool elbow_up = true;     ///< elbow above the shoulder-wrist line
  bool wrist_flip = false;  ///< J5 on the negative side (wrist flipped)
  /// 0..7: 4 * !front + 2 * !elbow_up + wrist_flip.
  int index() const { return (front ? 0 : 4) + (elbow_up ? 0 : 2) + (wrist_flip ? 1 : 0); }
  std::string label() const;  ///< e.g. "front/up/noflip"
  bool operator==(const IkBranch& o) const { return index() == o.index(); }
};

struct IkSolution {
  Vector6d q = Vector6d::Zero();
  IkBranch branch;
};

/// Structure parameters of an ortho-parallel arm with spherical wrist, derived from the URDF (mm).
struct OrthoParallelParameters {
  double shoulder_offset_mm = 0;   ///< a1: J2 axis from J1 axis, along the arm's forward direction
  double lateral_offset_mm = 0;    ///< b: arm plane from J1 axis
  double shoulder_height_mm = 0;   ///< c1: J2 axis height above the base origin
  double upper_arm_mm = 0;         ///< |J2 -> J3|
  double forearm_mm = 0;           ///< |J3 -> wrist centre|
  double wrist_to_flange_mm = 0;   ///< |wrist centre -> flange| along J6
};

class InverseKinematics {
 public:
  /// Throws KinematicStructureError explaining which condition fails when the robot is not an
  /// ortho-parallel arm with a spherical wrist.
  InverseKinematics(const RobotModel& robot, const Pose& flange_T_tcp);
  InverseKinematics(const RobotModel& robot, const std::string& tool = "tool0");

  /// Empty string when analytic IK applies to `robot`, else the reason.
  static std::string structure_problem(const RobotModel& robot);

  const OrthoParallelParameters& parameters() const { return params_; }
  /// The robot and TCP this solver was built for (vendor configurations need the controller's joint map).
  const RobotModel& robot() const { return robot_; }
  const Pose& flange_T_tcp() const { return flange_T_tcp_; }

  /// Every solution for the TCP pose `base_T_tcp` within the joint limits (including coupled limits),
  /// with the +-2pi variants of joints whose range exceeds a turn.  Clears `out` first; returns the
  /// count (0 when unreachable).  Throws InvalidInputError on a non-finite pose.
  int solve(const Pose& base_T_tcp, std::vector<IkSolution>& out) const;
  std::vector<IkSolution> solve(const Pose& base_T_tcp) const;

  /// The solution closest to `seed` (max joint difference); throws UnreachableError if none.
  IkSolution nearest(const Pose& base_T_tcp, const Vector6d& seed) const;
  /// The solution of a branch closest to `seed` (or with the joints nearest 0 if no seed);
  /// throws UnreachableError if that branch has none.
  IkSolution on_branch(const Pose& base_T_tcp, const IkBranch& branch, const Vector6d* seed = nullptr) const;

  /// Path tracking: the exact closed-form solution nearest the joints `q`, written to q, each joint's
  /// turn chosen nearest q's (joint limits are not applied: a tracked path checks them itself).
  /// Returns false, q unchanged, where the closed form is not the continuation of the path: no
  /// solution within `max_step_rad` (max joint difference) of q, a pose at or beyond the edge of
  /// reach, a chain that only approximates the structure, a shoulder, elbow or wrist singularity;
  /// the caller then falls back to Newton.  No argument checks (hot path): non-finite input gives false.
  bool track_near(const Pose& base_T_tcp, Vector6d& q, double max_step_rad = 0.5) const;

  /// Branch of a joint vector (as solve() would label it).
  IkBranch branch_of(const Vector6d& q) const;

 private:
  RobotModel robot_;
  Pose flange_T_tcp_;
  Pose tcp_T_flange_;
  OrthoParallelParameters params_;
  // further derived data (implementation-defined) lives below
  struct Derived;
  std::shared_ptr<const Derived> derived_;
};

}  // namespace curvetrack
