// Robot models: kinematic chain, joint limits, acceleration limits, tools and vendor conventions,
// loaded from a folder holding robot.urdf and robot.yaml (see robots/ and its README).
// A RobotModel is constant once loaded; solvers keep their own mutable workspaces.
#pragma once

#include <map>
#include <string>
#include <vector>

#include <kdl/chain.hpp>

#include "curvetrack/acceleration_limits.hpp"
#include "curvetrack/types.hpp"

namespace curvetrack {

/// Joint position (rad) and velocity (rad/s) limits.
struct JointLimits {
  Vector6d lower = Vector6d::Constant(-M_PI);
  Vector6d upper = Vector6d::Constant(M_PI);
  Vector6d velocity = Vector6d::Ones();
};

/// A joint bound that depends on another joint (e.g. FANUC's J2/J3 interaction):
/// when q[if_joint] < if_below (or > if_above), q[joint]'s `upper`/`lower` bound becomes
/// limit + slope * (q[if_joint] - reference).  Angles in rad, joints 0-based.
struct CoupledLimit {
  int joint = 0;
  bool upper = true;
  int if_joint = 0;
  bool below = true;  ///< condition is q[if_joint] < threshold (else >)
  double threshold_rad = 0.0;
  double limit_rad = 0.0;
  double slope = 0.0;
  double reference_rad = 0.0;

  bool active(const Vector6d& q) const {
    return below ? q[if_joint] < threshold_rad : q[if_joint] > threshold_rad;
  }
  double bound(const Vector6d& q) const { return limit_rad + slope * (q[if_joint] - reference_rad); }
};

/// A tool: its TCP frame in the flange frame (translation mm).
struct Tool {
  std::string name;
  Pose flange_T_tcp = Pose::Identity();
  std::string description;
};

/// Joint axes and points of the chain at q = 0, in the base frame (mm): the product-of-exponentials
/// view of the chain, from which analytic solvers derive their parameters.
struct ZeroGeometry {
  std::array<Eigen::Vector3d, 6> axis;   ///< unit joint axes
  std::array<Eigen::Vector3d, 6> point;  ///< a point on each axis (the joint origin)
  Pose base_T_flange = Pose::Identity(); ///< flange frame at q = 0

  /// The wrist centre at q = 0 (mm): where the axes of J4 and J5 meet, else the midpoint of their
  /// closest approach (line_distance).
  Eigen::Vector3d wrist_centre() const;
};

/// Closest approach of the lines a + s ha and b + t hb (unit directions): returns their distance (mm)
/// and, with `midpoint`, the midpoint of the two closest points (parallel lines: a point halfway).
double line_distance(const Eigen::Vector3d& a, const Eigen::Vector3d& ha, const Eigen::Vector3d& b,
                     const Eigen::Vector3d& hb, Eigen::Vector3d* midpoint = nullptr);

class RobotModel {
 public:
  /// Loads a robot by name (a folder under one of `search_paths`) or by path (a folder holding
  /// robot.yaml, or the robot.yaml file itself).  Throws RobotModelError naming the file and key.
  static RobotModel load(const std::string& name_or_path,
                         const std::vector<std::string>& search_paths = default_search_paths());
  /// Folders searched for robots by name: $CURVETRACK_ROBOT_PATH (':'-separated), the installed
  /// share/curvetrack/robots, and the source tree's robots/.
  static std::vector<std::string> default_search_paths();
  /// Names of the robots found in `search_paths`.
  static std::vector<std::string> available(const std::vector<std::string>& search_paths = default_search_paths());

  const std::string& name() const { return name_; }
  const std::string& vendor() const { return vendor_; }
  const std::string& model() const { return model_; }
  const std::string& controller_profile() const { return controller_profile_; }
  const std::string& flange_convention() const { return flange_convention_; }
  const std::string& folder() const { return folder_; }
  /// base -> flange chain, lengths in mm.
  const KDL::Chain& chain() const { return chain_; }
  const std::vector<std::string>& joint_names() const { return joint_names_; }
  const JointLimits& limits() const { return limits_; }
  const std::vector<CoupledLimit>& coupled_limits() const { return coupled_limits_; }
  const AccelerationLimits& acceleration_limits() const { return acceleration_; }
  const ZeroGeometry& zero_geometry() const { return zero_geometry_; }

  const std::map<std::string, Tool>& tools() const { return tools_; }
  /// The named tool; "tool0" (the bare flange) always exists.  Throws InvalidInputError.
  const Tool& tool(const std::string& name) const;
  void add_tool(const Tool& tool);

  /// Effective lower/upper bounds at q, including coupled limits (rad).
  void bounds_at(const Vector6d& q, Vector6d& lower, Vector6d& upper) const;
  /// True when q is within all limits (with `tolerance_rad` slack).
  bool within_limits(const Vector6d& q, double tolerance_rad = 1e-12) const;
  /// Throws InvalidInputError naming the first joint out of its limits (or the coupled limit).
  void check_limits(const Vector6d& q, const std::string& context = "") const;
  /// Smallest distance to a joint bound (rad, negative when outside), and the joint it belongs to.
  double distance_to_limits(const Vector6d& q, int* joint = nullptr) const;

  /// Controller joint angles (vendor convention) from model joints, and back.
  Vector6d to_controller_joints(const Vector6d& q) const { return controller_from_model_ * q; }
  Vector6d from_controller_joints(const Vector6d& c) const { return model_from_controller_ * c; }
  const Matrix6d& controller_from_model() const { return controller_from_model_; }

  /// Builds a model from parts (e.g. programmatically); used by load().
  RobotModel(std::string name, KDL::Chain chain, JointLimits limits);
  void set_vendor(std::string vendor, std::string model, std::string controller_profile,
                  std::string flange_convention);
  void set_acceleration_limits(AccelerationLimits acc) { acceleration_ = std::move(acc); }
  void set_coupled_limits(std::vector<CoupledLimit> c) { coupled_limits_ = std::move(c); }
  void set_controller_map(const Matrix6d& controller_from_model);
  void set_joint_names(std::vector<std::string> names) { joint_names_ = std::move(names); }

 private:
  std::string name_, vendor_, model_, controller_profile_, flange_convention_, folder_;
  KDL::Chain chain_;
  std::vector<std::string> joint_names_;
  JointLimits limits_;
  std::vector<CoupledLimit> coupled_limits_;
  AccelerationLimits acceleration_;
  ZeroGeometry zero_geometry_;
  std::map<std::string, Tool> tools_;
  Matrix6d controller_from_model_ = Matrix6d::Identity();
  Matrix6d model_from_controller_ = Matrix6d::Identity();
};

/// Validates a joint vector: finite entries; throws InvalidInputError naming `what` and the entry.
void check_finite(const Vector6d& q, const char* what);

}  // namespace curvetrack
