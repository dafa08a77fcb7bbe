// Motion programs: an ordered list of MoveJ / MoveL / MoveC primitives, each with its target(s),
// speed, zone and tool, plus the robot, tool and start joint state.  A program is the input of the
// controller emulator and the output of primitive fitting; it serializes to the versioned JSON schema
// "curvetrack.program" (docs/program_schema.md, functions below) and reads the program.json of the
// ABB_Primitive_Study recordings.
//
// Units: mm, rad; vendor data keeps the vendor's units (see motion_data.hpp).
#pragma once

#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "curvetrack/configuration.hpp"
#include "curvetrack/motion_data.hpp"
#include "curvetrack/types.hpp"

namespace curvetrack {

enum class MotionType { MoveJ, MoveL, MoveC };
std::string to_string(MotionType t);  ///< "MoveJ", "MoveL", "MoveC"
/// Parses "MoveJ" / "MoveL" / "MoveC" (also the RAPID "MoveAbsJ" for MoveJ); InvalidInputError otherwise.
MotionType motion_type_from_string(const std::string& text);

/// A TCP pose as a controller receives it: position (mm) and unit quaternion, in the robot base frame.
/// Held in this form rather than as a matrix so that programs round-trip through JSON bit-exactly.
struct TcpPose {
  Eigen::Vector3d position_mm = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();

  TcpPose() = default;
  TcpPose(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) : position_mm(p), orientation(q) {}
  /// From a rigid transform (the quaternion of its rotation, w >= 0).
  static TcpPose from_pose(const Pose& pose);
  /// From [w, x, y, z] as vendors write it (not normalized here: validate() checks it).
  static TcpPose from_wxyz(const Eigen::Vector3d& p, double w, double x, double y, double z);
  Pose to_pose() const;
  Eigen::Vector4d wxyz() const { return {orientation.w(), orientation.x(), orientation.y(), orientation.z()}; }
  bool operator==(const TcpPose& o) const;
  bool operator!=(const TcpPose& o) const { return !(*this == o); }
};

/// A move's target (or a MoveC's circle point).  Pose targets (MoveL, MoveC) need `pose`; a MoveJ
/// needs `joints_rad` and may carry the pose (e.g. filled in by FK).  The arm configuration of a pose
/// target is given by `joints_rad` (the intended IK branch) and/or the vendor data: ABB confdata or a
/// FANUC configuration string ("N U T, 0, 0, 0").
struct Target {
  std::optional<TcpPose> pose;
  std::optional<Vector6d> joints_rad;
  std::optional<AbbConfdata> confdata;
  std::optional<std::string> fanuc_config;

  static Target from_pose(const Pose& pose, std::optional<Vector6d> joints_rad = std::nullopt,
                          std::optional<AbbConfdata> confdata = std::nullopt);
  static Target from_joints(const Vector6d& joints_rad);
  bool operator==(const Target& o) const;
  bool operator!=(const Target& o) const { return !(*this == o); }
};

/// `target` moved to `pose`: joints by IK nearest `seed` (so the arm configuration stays), and its ABB
/// confdata / FANUC configuration, when it carries one, recomputed from them.  UnreachableError when
/// `pose` has no IK solution.
Target retarget(const Target& target, const Pose& pose, const InverseKinematics& ik, const Vector6d& seed);

struct Primitive {
  MotionType type = MotionType::MoveL;
  Target target;
  std::optional<Target> via;  ///< MoveC circle point; must be empty for MoveJ / MoveL
  Speed speed;                ///< default-constructed Speed is invalid (v_tcp = 0): always set it
  Zone zone;                  ///< default: ABB fine
  /// MoveC only: accept a circle point on the chord (the controller then runs a line).  Off by
  /// default since such a MoveC is almost always a fitting error; the recordings need it on.
  bool allow_collinear_via = false;
  std::string tool;  ///< tool of this move; empty = the program's tool
  std::map<std::string, std::string> metadata;

  static Primitive move_j(const Vector6d& joints_rad, const Speed& speed, const Zone& zone);
  static Primitive move_l(const Target& target, const Speed& speed, const Zone& zone);
  static Primitive move_c(const Target& via, const Target& target, const Speed& speed, const Zone& zone);
  bool operator==(const Primitive& o) const;
  bool operator!=(const Primitive& o) const { return !(*this == o); }
};

/// Relative tolerance of the collinear-via check: a MoveC's circle point is collinear when its distance
/// from the start-target line is below this fraction of the chord (radius above ~1e5 chords).
constexpr double kCollinearViaRelTol = 1e-6;
/// Points closer than this (mm) count as coincident in the MoveC checks.
constexpr double kCoincidentMm = 1e-6;
/// Quaternion norm tolerance of validate(); the JSON readers normalize norms within kQuaternionNormalizeTol.
constexpr double kQuaternionUnitTol = 1e-9;
constexpr double kQuaternionNormalizeTol = 1e-3;

struct Program {
  std::string robot;           ///< robot model name (RobotModel::load)
  std::string tool = "tool0";  ///< tool name on that robot
  std::optional<TcpPose> tool_frame;  ///< flange_T_tcp when the program carries its own tool data (mm)
  /// Joint state the program starts from; when empty, primitives[0].target.joints_rad is the start.
  std::optional<Vector6d> start_joints_rad;
  std::vector<Primitive> primitives;
  std::map<std::string, std::string> metadata;

  /// InvalidInputError naming the primitive index and field: empty program, no start joint state,
  /// missing target data for the motion type, via on a non-MoveC, NaN/inf anywhere, non-unit
  /// quaternion, bad confdata, speed <= 0, invalid zone, ABB/FANUC mixed in one move, and a MoveC whose
  /// circle point is collinear with its start and target (unless allow_collinear_via) or coincides with
  /// either.  The MoveC start is the previous target's pose; when that is unknown (a MoveJ without pose,
  /// or the first primitive) the collinearity check is skipped.
  void validate() const;

  /// start_joints_rad, else primitives[0].target.joints_rad; InvalidInputError when neither exists.
  Vector6d start_joints() const;
  /// Copies with every primitive from index `first` on given `speed` (resp. `zone`); with_zone sets the
  /// last primitive to `last_zone` when given (recordings and most programs stop fine).
  Program with_speed(const Speed& speed, std::size_t first = 0) const;
  Program with_zone(const Zone& zone, std::size_t first = 0, const std::optional<Zone>& last_zone = std::nullopt) const;
  /// Programmed TCP path length per primitive (mm): line for MoveL (and MoveJ, an estimate), arc through
  /// the circle point for MoveC (chord when collinear).  A move whose start or end pose is unknown
  /// (no FK here: a MoveJ without pose, or the first move from start_joints) counts 0.
  std::vector<double> segment_lengths_mm() const;
  double path_length_mm() const;

  bool operator==(const Program& o) const;
  bool operator!=(const Program& o) const { return !(*this == o); }
};

/// Length (mm) of the arc from `a` through `b` to `c`; the chord |c - a| when the points are collinear.
double arc_length_mm(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c);

// ---- JSON ("curvetrack.program", version 1; docs/program_schema.md) --------------------------

constexpr const char* kProgramSchemaName = "curvetrack.program";
constexpr int kProgramSchemaVersion = 1;

/// Serializes (after validate()) with every double written to round-trip exactly.
std::string program_to_json(const Program& program, int indent = 1);
/// Parses and validates; InvalidInputError naming the JSON path (e.g. primitives[2].target.position_mm).
Program program_from_json(const std::string& text);
void save_program(const Program& program, const std::string& path);
Program load_program(const std::string& path);

/// Reads the program.json of the ABB_Primitive_Study recordings (/work/shared/rsdata/<case>/; `path`
/// is the file or its folder).  Primitives whose speed/zone is "run" get `run_speed` / `run_zone`, the
/// last such primitive gets `last_zone` (empty: run_zone; runs/index.csv last_primitive_zone).  Names
/// are RAPID names plus the study's own "vmax" = speeddata(10000, 9999999, 9999999, 999999) and
/// "z500" = zonedata(FALSE, 500, 300, 300, 30, 300, 30).  MoveC with "collinear": true gets
/// allow_collinear_via.  Robot abb_irb6640_180_255, tool paint_gun with the file's tool frame.
Program load_rsdata_program(const std::string& path, const std::string& run_speed, const std::string& run_zone,
                            const std::string& last_zone = "");
/// The study's speed / zone names used by load_rsdata_program (RAPID names, vmax and z500 as above).
Speed rsdata_speed(const std::string& name);
Zone rsdata_zone(const std::string& name);

}  // namespace curvetrack
