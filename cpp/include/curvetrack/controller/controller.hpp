// Controller emulator: the joint trajectory a vendor controller produces for a motion program, sampled
// as the controller logs it (ABB 4 ms, FANUC 8 ms), with the primitive index per sample and, on
// request, the TCP pose and speed.  Deterministic: the same input gives a bit-identical output (no
// threads, no state carried between runs).
//
// Pipeline: Program -> vendor semantics (abb.hpp / fanuc.hpp) -> Path (geometry + corner paths) ->
// TimeLaw (speed planning, reference joints at its nodes by warm-started IK) -> reference per log sample
// (cubic Hermite between nodes) -> servo model (track_reference, tracking
// dynamics) -> log samples.  The parameters live in the robot's controller profile (profile.hpp).
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "curvetrack/controller/path.hpp"
#include "curvetrack/inverse_kinematics.hpp"
#include "curvetrack/poe_kinematics.hpp"
#include "curvetrack/controller/profile.hpp"
#include "curvetrack/kinematics.hpp"
#include "curvetrack/program.hpp"
#include "curvetrack/robot.hpp"

namespace curvetrack::controller {

struct EmulationOptions {
  /// Fill tcp_position / tcp_rotation / tcp_speed_mm_s.
  bool tcp = false;
  /// Apply the servo model (false: the controller's reference itself, a purely kinematic emulator).
  bool dynamics = true;
  /// Start joints (rad); when empty, the program's start_joints().
  std::optional<Vector6d> start_joints;
  /// Standstill: the output ends once the tracked joints are within this of the final reference (rad).
  double settle_position_tol_rad = 1e-6;
  /// Track the path with the arm's analytic IK where it is exact (ortho-parallel arms with a spherical
  /// wrist; a solve costs about 40 % of Newton's); false: Newton everywhere.  The joints agree to
  /// ~1e-7 rad (where Newton stops).
  bool closed_form_ik = true;
};

struct EmulationResult {
  double sample_period_s = 0.0;       ///< log period (s)
  std::vector<double> t;              ///< log time of each sample (s), t[0] = 0 at the start state
  JointArray q;                       ///< logged joints (rad)
  JointArray q_reference;             ///< the controller's reference joints at the same instants
  std::vector<int> primitive;         ///< program primitive index per sample
  Points3 tcp_position;               ///< (tcp) TCP position (mm)
  Rotations9 tcp_rotation;            ///< (tcp) TCP rotation, row-major
  std::vector<double> tcp_speed_mm_s; ///< (tcp) TCP speed in log time (central differences)
  std::vector<EmulationWarning> warnings;
  double path_length_mm = 0.0;        ///< executed (blended) TCP path length
  double reference_duration_s = 0.0;  ///< log time at which the reference reaches the end
  double cycle_time_s = 0.0;          ///< log time of the last sample (standstill)
};

class Controller {
 public:
  /// A controller for `robot` with a TCP `flange_T_tcp` (mm) and a profile.  InvalidInputError on a
  /// bad profile.
  Controller(const RobotModel& robot, const Pose& flange_T_tcp, ControllerProfile profile);
  /// With the robot's own profile (<robot folder>/controller.yaml) and a named tool.
  explicit Controller(const RobotModel& robot, const std::string& tool = "tool0");

  const ControllerProfile& profile() const { return profile_; }
  const RobotModel& robot() const { return robot_; }
  const Pose& flange_T_tcp() const { return flange_T_tcp_; }

  /// Emulates `program` (validated first; its tool frame, when given, must match this controller's
  /// TCP within 1e-6 mm, else InvalidInputError).  Errors (InvalidInputError / UnreachableError) name
  /// the primitive: targets outside the joint limits or unreachable, a path leaving the workspace or
  /// the joint limits, a singularity blocking the path, speeds <= 0.  Non-fatal problems (zero-length
  /// moves skipped, a collinear circle point, a configuration change inside a move, passing near a
  /// singularity) come back as warnings.
  EmulationResult run(const Program& program, const EmulationOptions& options = {}) const;

 private:
  RobotModel robot_;
  Pose flange_T_tcp_;
  ControllerProfile profile_;
  PoeKinematics kin_;
  // The arm's analytic IK when it has the ortho-parallel structure (null otherwise): the path's IK
  // tracking then costs a fraction of Newton's.  Shared: a Controller stays cheap to copy.
  std::shared_ptr<const InverseKinematics> closed_form_;
};

/// The TCP a program runs with: its tool_frame when given, else the robot's named tool.
Pose program_tool(const RobotModel& robot, const Program& program);

}  // namespace curvetrack::controller
