// Single-primitive fits (MoveL / MoveC / MoveJ) to a stretch of a resolved path, and their exact errors
// against every dense point they cover.
//
// A resolved path is the output of redundancy resolution: at every dense curve point the desired TCP
// position and tool z (normal) in the robot base frame, and the joint vector that tracks it.  The tool
// rotation at each point is the FK rotation of those joints (the roll about z is the resolver's).
//
// A candidate covers the dense points [begin, end] (both included).  It either starts from a fixed state
// (position, rotation, joints: the previous primitive's end, C0 continuity) or, for the first primitive,
// is unconstrained.  The fits:
//   MoveL  line through the fixed start (or through the centroid) minimising the summed squared
//          perpendicular distances (principal axis of the second moments, from prefix sums: O(1));
//          end = projection of the last covered point; orientation slerp from the start rotation to the
//          resolved rotation at `end`.
//   MoveC  plane through the fixed start with the least second moment (prefix sums), then the algebraic
//          (Kasa) least-squares circle in that plane through the start (2 unknowns; 3 when free);
//          start/end = the radial projections of the first/last covered points; via at mid-arc;
//          orientation slerp by arc fraction.
//   MoveJ  line in joint space through the fixed start joints, least squares in the arc-length fraction
//          (prefix sums); its TCP path is the FK of the joint interpolation.
// Errors (measure()): position = distance from each covered point to the primitive's TCP path (segment,
// arc, or the joint-interpolated path as a polyline sampled at <= kMoveJSampleSpacingMm); normal = angle
// between the interpolated tool z at the point's parameter (projection fraction on the primitive) and
// the desired normal.
//
// PathFitter is a constant model (prefix sums, rotations; built once per path): every method is const
// and thread-safe.
#pragma once

#include <memory>
#include <string>

#include <Eigen/Core>

#include "curvetrack/inverse_kinematics.hpp"
#include "curvetrack/program.hpp"
#include "curvetrack/poe_kinematics.hpp"
#include "curvetrack/robot.hpp"
#include "curvetrack/types.hpp"

namespace curvetrack::fitting {

/// Spacing (mm) of the polyline that stands for a MoveJ's TCP path when measuring errors: its chord sag
/// is below s^2 / (8 R), i.e. < 1e-3 mm for path radii R > 8 mm.
constexpr double kMoveJSampleSpacingMm = 0.25;

/// Half-width (mm) of the arc-length window over which PathFitter::path_orientation_rate differentiates.
constexpr double kPathRateHalfWindowMm = 2.5;

/// Fit-error thresholds of a primitive.
struct FitThresholds {
  double max_position_error_mm = 0.02;
  double max_normal_error_rad = 3.0 * M_PI / 180.0;
  /// How far a slerped primitive's constant orientation rate (rad/mm) may differ from the resolved
  /// path's own rate at either end point (PathFitter::path_orientation_rate); infinity = no limit.
  /// Why: consecutive primitives' rates then jump by at most twice this at their waypoint, and a rate
  /// jump is what the controller slows for (ABB: TCP speed x jump within a turn budget of ~20 deg/s,
  /// robots/abb_irb6640_180_255/controller.yaml `orientation_turn_rate_deg_s`), so a fit within the
  /// position and normal thresholds can still be a program that cannot run at speed.  A MoveJ counts
  /// with its mean rate (were it exempt, the greedy fit would take MoveJ wherever the limit binds);
  /// primitives covering less than 2 x kPathRateHalfWindowMm of path are exempt.
  double max_orientation_rate_deviation_rad_mm = INFINITY;
  /// InvalidInputError naming the bad field (position and normal finite and > 0; the rate deviation
  /// > 0, infinity allowed).
  void validate() const;
};

/// The path to fit: positions (mm) and unit normals (desired tool z) in the base frame, joints (rad)
/// tracking them, one row per dense point (N >= 2).
struct ResolvedPath {
  Points3 positions_mm;
  Points3 normals;
  JointArray joints_rad;
  /// InvalidInputError naming the row: mismatched sizes, fewer than 2 points, NaN/inf, zero normals,
  /// a point repeating the previous one (within 1e-9 mm).
  void validate() const;
  /// Reads a folder holding curve.csv (x,y,z,nx,ny,nz in the base frame, mm) and curve_js.csv
  /// (q1..q6, rad), one row per point, as the RobotStudio recordings and the redundancy-resolution
  /// output store them.  InvalidInputError naming the file and line; the result is validated.
  static ResolvedPath read(const std::string& folder);
};

/// A TCP state on the path: position (mm), rotation (base frame) and joints (rad).
struct PathState {
  Eigen::Vector3d position_mm = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Vector6d joints_rad = Vector6d::Zero();
  Pose pose() const;
};

/// One fitted primitive covering dense points [begin, end].
struct PrimitiveFit {
  MotionType type = MotionType::MoveL;
  Eigen::Index begin = 0, end = 0;
  /// False when the fit is degenerate (too few points, collinear points for a MoveC, ...): see reason.
  bool valid = false;
  std::string reason;
  PathState start;   ///< first point of the primitive (fixed, or fitted for the first primitive)
  PathState finish;  ///< fitted end (joints: fitted for MoveJ; the resolved joints at `end` otherwise)
  PathState via;     ///< MoveC: the circle point at mid-arc (joints: resolved at the middle index)
  // MoveC circle: centre, unit axis (sweep is positive about it), radius, swept angle.
  Eigen::Vector3d centre_mm = Eigen::Vector3d::Zero(), axis = Eigen::Vector3d::UnitZ();
  double radius_mm = 0.0, sweep_rad = 0.0;
  double length_mm = 0.0;  ///< TCP path length (MoveJ: of its sampled polyline)
  // Filled by measure():
  double max_position_error_mm = 0.0, max_normal_error_rad = 0.0;
  double mean_position_error_mm = 0.0, mean_normal_error_rad = 0.0;
  /// Largest difference (rad/mm) between the primitive's orientation rate (orientation_rate) and the
  /// path's own rate at the begin and end points: FitThresholds::max_orientation_rate_deviation_rad_mm.
  double orientation_rate_deviation_rad_mm = 0.0;
  Eigen::Index worst_position_point = -1;  ///< dense index of the largest position error
  bool measured = false;   ///< all covered points measured (false after an early abort)
};

class PathFitter {
 public:
  /// Validates the path; computes arc length, FK rotations of the joints, prefix sums.  The TCP is
  /// `flange_T_tcp` (mm) on `robot`.  An analytic IK (when the robot has one) refines waypoint joints.
  PathFitter(const RobotModel& robot, const Pose& flange_T_tcp, ResolvedPath path);

  Eigen::Index size() const { return path_.positions_mm.rows(); }
  const ResolvedPath& path() const { return path_; }
  const RobotModel& robot() const { return robot_; }
  const Pose& flange_T_tcp() const { return kin_.flange_T_tcp(); }
  const PoeKinematics& kinematics() const { return kin_; }
  /// Null when the robot has no analytic IK.
  const InverseKinematics* ik() const { return ik_.get(); }
  /// Cumulative chord length of the dense path (mm).
  const Eigen::VectorXd& arc_length_mm() const { return s_; }
  /// Rotation of the resolved path at point i (FK of joints i).
  const Eigen::Matrix3d& rotation(Eigen::Index i) const { return R_[static_cast<std::size_t>(i)]; }
  /// Resolved state at point i (curve position, FK rotation, resolved joints).
  PathState state_at(Eigen::Index i) const;
  /// Orientation rate of the resolved path at point i (rad/mm, base frame): the rotation between the
  /// points kPathRateHalfWindowMm before and after i (clamped at the ends) over their arc length, so
  /// that point-to-point jitter of the resolved roll does not count as rate.
  const Eigen::Vector3d& path_orientation_rate(Eigen::Index i) const { return W_[static_cast<std::size_t>(i)]; }
  /// Orientation rate (rad/mm, base frame) of a fitted primitive's slerp (a MoveJ: its mean rate).
  static Eigen::Vector3d orientation_rate(const PrimitiveFit& fit);

  /// Fits `type` to points [begin, end] (0 <= begin < end < size()), from `start` or unconstrained
  /// (start == nullptr).  Does not measure.  InvalidInputError on bad indices.
  PrimitiveFit fit(MotionType type, Eigen::Index begin, Eigen::Index end, const PathState* start) const;
  /// A MoveL from the resolved state at `begin` to the resolved state at `end` (no least squares): the
  /// equally spaced baseline's segments.
  PrimitiveFit line_through(Eigen::Index begin, Eigen::Index end) const;

  /// Exact errors of `fit` against its covered points; fills the error fields.  With `abort_above`,
  /// stops at the first point exceeding either threshold and returns false (fit.measured = false).
  /// Optional per-point outputs (size() entries; only [begin, end] written).  Returns true when the
  /// errors are within `abort_above` (always true without it).
  bool measure(PrimitiveFit& fit, const FitThresholds* abort_above = nullptr,
               Eigen::VectorXd* position_error_mm = nullptr, Eigen::VectorXd* normal_error_rad = nullptr) const;

  /// Joints for a fitted TCP pose: the IK solution nearest `seed` (seed itself when the robot has no
  /// analytic IK or the pose is unreachable).
  Vector6d joints_for(const Pose& pose, const Vector6d& seed) const;

  /// TCP pose of a joint vector.
  void fk(const Vector6d& q, Eigen::Vector3d& p, Eigen::Matrix3d& R) const { kin_.fk(q, p, R); }

 private:
  RobotModel robot_;
  PoeKinematics kin_;
  std::shared_ptr<const InverseKinematics> ik_;
  ResolvedPath path_;
  Eigen::VectorXd s_;
  std::vector<Eigen::Matrix3d> R_;
  std::vector<Eigen::Vector3d> W_;  // path_orientation_rate
  Eigen::Vector3d ref_;  // centroid, subtracted before the prefix sums (keeps them well conditioned)
  // Prefix sums over points [0, i): first and second moments of (p - ref), arc length and its square,
  // joints and arc length times joints.
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> P1_;
  Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor> P2_;  // xx xy xz yy yz zz
  Eigen::VectorXd S1_, S2_;
  JointArray Q1_, SQ_;

  PrimitiveFit fit_movel(Eigen::Index b, Eigen::Index e, const PathState* start) const;
  PrimitiveFit fit_movec(Eigen::Index b, Eigen::Index e, const PathState* start) const;
  PrimitiveFit fit_movej(Eigen::Index b, Eigen::Index e, const PathState* start) const;
  Eigen::Matrix3d scatter_about(Eigen::Index b, Eigen::Index e, const Eigen::Vector3d& point) const;
};

/// Angle (rad) between two directions, atan2(|a x b|, a . b) (accurate near 0).
double angle_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b);

}  // namespace curvetrack::fitting
