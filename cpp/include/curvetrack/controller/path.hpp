// The controller's geometric path: the program's primitives (lines, circles, joint moves) joined by
// corner paths, parameterized by TCP arc length s (mm).  Built once per run; evaluation at increasing s
// uses a cursor and warm-started IK, so a whole run costs O(samples).
#pragma once

#include <string>
#include <vector>

#include "curvetrack/inverse_kinematics.hpp"
#include "curvetrack/poe_kinematics.hpp"
#include "curvetrack/controller/profile.hpp"
#include "curvetrack/controller/semantics.hpp"
#include "curvetrack/types.hpp"

namespace curvetrack::controller {

/// A structured warning of a run: which primitive, a short code, and a message.
struct EmulationWarning {
  int primitive = -1;
  std::string code;     ///< "zero_length", "collinear_via", "configuration", "near_singular", ...
  std::string message;
};

/// One programmed motion as the planner sees it (vendor semantics already applied).
struct PlannedMove {
  enum class Kind { Joint, Line, Circle };
  Kind kind = Kind::Line;
  int primitive = 0;          ///< index in the program
  Pose target;                ///< TCP target (mm)
  Vector6d target_joints = Vector6d::Zero();
  bool has_target_joints = false;
  Eigen::Vector3d via = Eigen::Vector3d::Zero();  ///< circle point (Circle)
  MoveSemantics semantics;
};

/// Geometry of one Cartesian or joint primitive, on its own nominal parameter sigma in [0, length].
struct PathPiece {
  PlannedMove::Kind kind = PlannedMove::Kind::Line;
  int primitive = 0;
  double length = 0.0;  ///< nominal TCP path length (mm); for joint moves, the FK arc length
  double sigma0 = 0.0;  ///< start in the global nominal parameter
  // Cartesian
  Eigen::Vector3d p0 = Eigen::Vector3d::Zero(), p1 = Eigen::Vector3d::Zero();
  Eigen::Vector3d dir = Eigen::Vector3d::UnitX();  ///< unit direction p0 -> p1
  Eigen::Vector3d center = Eigen::Vector3d::Zero(), ex = Eigen::Vector3d::UnitX(), ey = Eigen::Vector3d::UnitY();
  double radius = 0.0, angle = 0.0;
  Eigen::Quaterniond r0 = Eigen::Quaterniond::Identity(), r1 = Eigen::Quaterniond::Identity();
  Eigen::Vector3d r01 = Eigen::Vector3d::Zero();  ///< rotation vector of r0^-1 r1 (slerp = r0 exp(f r01))
  bool path_frame = false;
  Eigen::Quaterniond path_frame_rel = Eigen::Quaterniond::Identity();  // Rot(n, -phi) * R1, PathFrame
  // Joint
  Vector6d q0 = Vector6d::Zero(), q1 = Vector6d::Zero();
  std::vector<double> joint_s;  ///< cumulative FK arc length at lambda = k / (n - 1)

  bool cartesian() const { return kind != PlannedMove::Kind::Joint; }
  /// Position at local parameter sigma (may lie outside [0, length]: lines and circles extend).
  Eigen::Vector3d position(double sigma) const;
  Eigen::Vector3d tangent(double sigma) const;
  /// Orientation at local sigma (clamped fraction outside [0, length]).
  Eigen::Quaterniond orientation(double sigma) const;
  /// Joint position of a joint move at local sigma (lambda from the FK arc-length table, extrapolated linearly).
  Vector6d joints(double sigma) const;
};

/// A stretch of the executed path: a piece's interior or a corner path, with its arc-length range.
struct PathSpan {
  enum class Kind { Interior, CartesianBlend, JointBlend };
  Kind kind = Kind::Interior;
  int piece = 0;                  ///< Interior: the piece; blends: the incoming piece
  double s0 = 0.0, s1 = 0.0;      ///< range in actual arc length (mm)
  double sigma0 = 0.0, sigma1 = 0.0;  ///< range in the global nominal parameter
  // Blends: nodes at u = k / (n - 1) with arc length, position (Cartesian) or joints (joint blend),
  // and derivatives d/du for Hermite interpolation.
  std::vector<double> node_s;
  std::vector<Eigen::Vector3d> node_p, node_dp;
  std::vector<Vector6d> node_q, node_dq;
};

/// Orientation blend window around a waypoint, in the global nominal parameter.
struct OrientationBlend {
  double sigma_w = 0.0, half_width = 0.0;
  Eigen::Quaterniond r_w = Eigen::Quaterniond::Identity();
  Eigen::Vector3d g_in = Eigen::Vector3d::Zero(), g_out = Eigen::Vector3d::Zero();  // rad/mm, body frame of r_w
};

/// The reference at one arc length: joints (and primitive index).
struct PathSample {
  Vector6d q = Vector6d::Zero();
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< TCP (mm)
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  int primitive = 0;
};

class Path {
 public:
  /// Builds the executed geometry.  `start` are the joints at the start; the moves' targets were
  /// validated by the caller.  Warnings are appended to `warnings`.  Throws InvalidInputError /
  /// UnreachableError naming the primitive.  `closed_form` (optional, for the same robot and TCP as
  /// `kin`): the arm's analytic IK, which then tracks the path wherever it is exact (about 40 % of a
  /// Newton solve's cost; the joints Newton converges to, within its ~1e-7 rad); Newton on `kin`
  /// elsewhere.  Both objects must outlive the path.
  Path(const PoeKinematics& kin, const ControllerProfile& profile, const Vector6d& start,
       const std::vector<PlannedMove>& moves, std::vector<EmulationWarning>& warnings,
       const InverseKinematics* closed_form = nullptr);

  double length() const { return length_; }
  const std::vector<PathPiece>& pieces() const { return pieces_; }
  const std::vector<PathSpan>& spans() const { return spans_; }
  const std::vector<PlannedMove>& moves() const { return moves_; }
  const PoeKinematics& kinematics() const { return kin_; }

  /// Reference at arc length s; `q` is the warm start (the previous sample's joints) and is updated.
  /// Calls must come with non-decreasing s for the cursor to be O(1) (any order works).
  PathSample evaluate(double s, Vector6d& q) const;
  /// Span index containing s.
  int span_at(double s) const;
  /// Arc lengths where the path must stop (interior fine points excluded) and where it passes a fine
  /// point or an unblended corner: (s, speed cap mm/s).
  const std::vector<std::pair<double, double>>& point_caps() const { return point_caps_; }
  /// Speed caps in the middle of corner paths (s, mm/s; ControllerProfile::corner_min_time_s): the path
  /// is smooth there, unlike at point caps.
  const std::vector<std::pair<double, double>>& corner_caps() const { return corner_caps_; }

 private:
  const PoeKinematics& kin_;
  const InverseKinematics* closed_form_;
  ControllerProfile profile_;
  std::vector<PlannedMove> moves_;
  std::vector<PathPiece> pieces_;
  std::vector<PathSpan> spans_;
  std::vector<OrientationBlend> ori_blends_;
  std::vector<std::pair<double, double>> point_caps_;
  std::vector<std::pair<double, double>> corner_caps_;
  double length_ = 0.0;
  mutable int cursor_ = 0;

  Eigen::Quaterniond orientation_at_sigma(double sigma, int piece) const;
  // IK warm-started at q (updated): the closed form where it applies, else Newton (PoeKinematics::
  // solve_near's arguments and error estimate, mm + 1000 rad).
  double solve_near(const Pose& target, Vector6d& q, int max_iterations, double final_step_rad = 1e-5) const;
  int piece_at_sigma(double sigma, int hint) const;
};

}  // namespace curvetrack::controller
