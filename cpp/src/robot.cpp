#include "curvetrack/robot.hpp"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <sstream>

#include <kdl/chainfksolverpos_recursive.hpp>
#include <yaml-cpp/yaml.h>

#include "curvetrack/error.hpp"
#include "curvetrack/urdf_chain.hpp"

namespace fs = std::filesystem;

namespace curvetrack {
namespace {

constexpr double kDeg = M_PI / 180.0;

std::string joint_label(int j) { return "J" + std::to_string(j + 1); }

// yaml-cpp throws its own exceptions; these helpers turn every problem into a RobotModelError
// that names the file and the key.
template <class T>
T required(const YAML::Node& node, const std::string& key, const std::string& file) {
  const YAML::Node v = node[key];
  if (!v) throw RobotModelError(file + ": missing key '" + key + "'");
  try {
    return v.as<T>();
  } catch (const YAML::Exception& e) {
    throw RobotModelError(file + ": key '" + key + "' has the wrong type (" + e.what() + ")");
  }
}

template <class T>
T optional(const YAML::Node& node, const std::string& key, const T& fallback, const std::string& file) {
  const YAML::Node v = node[key];
  if (!v) return fallback;
  try {
    return v.as<T>();
  } catch (const YAML::Exception& e) {
    throw RobotModelError(file + ": key '" + key + "' has the wrong type (" + e.what() + ")");
  }
}

Vector6d vector6(const YAML::Node& node, const std::string& key, const std::string& file, double scale = 1.0) {
  const auto v = required<std::vector<double>>(node, key, file);
  if (v.size() != 6) throw RobotModelError(file + ": '" + key + "' must have 6 entries, has " + std::to_string(v.size()));
  Vector6d out;
  for (int i = 0; i < 6; ++i) {
    if (!std::isfinite(v[i])) throw RobotModelError(file + ": '" + key + "' entry " + std::to_string(i + 1) + " is not finite");
    out[i] = v[i] * scale;
  }
  return out;
}

Eigen::Vector3d vector3(const YAML::Node& node, const std::string& key, const std::string& file) {
  const auto v = required<std::vector<double>>(node, key, file);
  if (v.size() != 3) throw RobotModelError(file + ": '" + key + "' must have 3 entries");
  return Eigen::Vector3d(v[0], v[1], v[2]);
}

Tool parse_tool(const std::string& name, const YAML::Node& node, const std::string& file) {
  const std::string where = file + ": tool '" + name + "'";
  if (!node.IsMap()) throw RobotModelError(where + " must be a mapping");
  Tool tool;
  tool.name = name;
  const Eigen::Vector3d t = vector3(node, "translation_mm", where);
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  if (node["rotation_wxyz"]) {
    const auto r = required<std::vector<double>>(node, "rotation_wxyz", where);
    if (r.size() != 4) throw RobotModelError(where + ": 'rotation_wxyz' must have 4 entries");
    q = Eigen::Quaterniond(r[0], r[1], r[2], r[3]);
    if (!(q.norm() > 1e-9)) throw RobotModelError(where + ": 'rotation_wxyz' is zero");
    q.normalize();
  } else if (node["rpy_deg"]) {
    const Eigen::Vector3d rpy = vector3(node, "rpy_deg", where) * kDeg;
    q = Eigen::AngleAxisd(rpy[2], Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(rpy[1], Eigen::Vector3d::UnitY()) *
        Eigen::AngleAxisd(rpy[0], Eigen::Vector3d::UnitX());
  }
  tool.flange_T_tcp = Pose::Identity();
  tool.flange_T_tcp.linear() = q.toRotationMatrix();
  tool.flange_T_tcp.translation() = t;
  tool.description = optional<std::string>(node, "description", "", where);
  return tool;
}

ZeroGeometry zero_geometry_of(const KDL::Chain& chain) {
  ZeroGeometry g;
  KDL::Frame f = KDL::Frame::Identity();
  int j = 0;
  for (unsigned s = 0; s < chain.getNrOfSegments(); ++s) {
    const KDL::Segment& seg = chain.getSegment(s);
    if (seg.getJoint().getType() != KDL::Joint::Fixed) {
      const KDL::Vector axis = f.M * seg.getJoint().JointAxis();
      const KDL::Vector origin = f * seg.getJoint().JointOrigin();
      g.axis[j] = Eigen::Vector3d(axis.x(), axis.y(), axis.z()).normalized();
      g.point[j] = Eigen::Vector3d(origin.x(), origin.y(), origin.z());
      ++j;
    }
    f = f * seg.pose(0.0);
  }
  Eigen::Matrix3d R;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R(r, c) = f.M(r, c);
  g.base_T_flange.linear() = R;
  g.base_T_flange.translation() = Eigen::Vector3d(f.p.x(), f.p.y(), f.p.z());
  return g;
}

fs::path find_robot_yaml(const std::string& name_or_path, const std::vector<std::string>& search_paths) {
  const fs::path p(name_or_path);
  std::error_code ec;
  if (fs::is_regular_file(p, ec)) return p;
  if (fs::is_directory(p, ec)) {
    if (fs::is_regular_file(p / "robot.yaml", ec)) return p / "robot.yaml";
    throw RobotModelError("robot folder '" + name_or_path + "' has no robot.yaml");
  }
  if (name_or_path.find('/') == std::string::npos)
    for (const auto& dir : search_paths) {
      const fs::path candidate = fs::path(dir) / name_or_path / "robot.yaml";
      if (fs::is_regular_file(candidate, ec)) return candidate;
    }
  std::ostringstream msg;
  msg << "unknown robot '" << name_or_path << "': not a robot.yaml, not a folder, and not found in the search path [";
  for (std::size_t i = 0; i < search_paths.size(); ++i) msg << (i ? ", " : "") << search_paths[i];
  msg << "]";
  const auto names = RobotModel::available(search_paths);
  if (!names.empty()) {
    msg << "; available robots:";
    for (const auto& n : names) msg << " " << n;
  }
  throw RobotModelError(msg.str());
}

}  // namespace

void check_finite(const Vector6d& q, const char* what) {
  for (int j = 0; j < 6; ++j)
    if (!std::isfinite(q[j]))
      throw InvalidInputError(std::string(what) + ": " + joint_label(j) + " is not finite (" + std::to_string(q[j]) + ")");
}

std::vector<std::string> RobotModel::default_search_paths() {
  std::vector<std::string> paths;
  if (const char* env = std::getenv("CURVETRACK_ROBOT_PATH")) {
    std::stringstream ss(env);
    std::string item;
    while (std::getline(ss, item, ':'))
      if (!item.empty()) paths.push_back(item);
  }
  paths.push_back(CURVETRACK_INSTALL_ROBOTS_DIR);
  paths.push_back(CURVETRACK_SOURCE_ROBOTS_DIR);
  return paths;
}

std::vector<std::string> RobotModel::available(const std::vector<std::string>& search_paths) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& dir : search_paths) {
    if (!fs::is_directory(dir, ec)) continue;
    for (const auto& entry : fs::directory_iterator(dir, ec))
      if (fs::is_regular_file(entry.path() / "robot.yaml", ec)) {
        const std::string n = entry.path().filename().string();
        if (std::find(names.begin(), names.end(), n) == names.end()) names.push_back(n);
      }
  }
  std::sort(names.begin(), names.end());
  return names;
}

RobotModel::RobotModel(std::string name, KDL::Chain chain, JointLimits limits)
    : name_(std::move(name)), chain_(std::move(chain)), limits_(limits) {
  if (chain_.getNrOfJoints() != 6)
    throw RobotModelError("robot '" + name_ + "': the chain has " + std::to_string(chain_.getNrOfJoints()) +
                          " movable joints; curvetrack handles 6-axis arms");
  for (int j = 0; j < 6; ++j) {
    if (!(limits_.lower[j] < limits_.upper[j]))
      throw RobotModelError("robot '" + name_ + "': " + joint_label(j) + " lower limit is not below the upper limit");
    if (!(limits_.velocity[j] > 0))
      throw RobotModelError("robot '" + name_ + "': " + joint_label(j) + " velocity limit must be > 0");
  }
  zero_geometry_ = zero_geometry_of(chain_);
  for (int j = 0; j < 6; ++j) joint_names_.push_back("joint_" + std::to_string(j + 1));
  tools_["tool0"] = Tool{"tool0", Pose::Identity(), "the bare flange"};
  acceleration_ = AccelerationLimits(Vector6d::Constant(1e3));
}

void RobotModel::set_vendor(std::string vendor, std::string model, std::string controller_profile,
                            std::string flange_convention) {
  vendor_ = std::move(vendor);
  model_ = std::move(model);
  controller_profile_ = std::move(controller_profile);
  flange_convention_ = std::move(flange_convention);
}

void RobotModel::set_controller_map(const Matrix6d& m) {
  Eigen::FullPivLU<Matrix6d> lu(m);
  if (!lu.isInvertible()) throw RobotModelError("robot '" + name_ + "': the controller joint map is not invertible");
  controller_from_model_ = m;
  model_from_controller_ = lu.inverse();
}

const Tool& RobotModel::tool(const std::string& name) const {
  const auto it = tools_.find(name);
  if (it == tools_.end()) {
    std::string known;
    for (const auto& kv : tools_) known += " " + kv.first;
    throw InvalidInputError("robot '" + name_ + "' has no tool '" + name + "'; its tools:" + known);
  }
  return it->second;
}

void RobotModel::add_tool(const Tool& tool) {
  if (tool.name.empty()) throw InvalidInputError("a tool needs a name");
  if (!tool.flange_T_tcp.matrix().allFinite()) throw InvalidInputError("tool '" + tool.name + "' has a non-finite frame");
  tools_[tool.name] = tool;
}

void RobotModel::bounds_at(const Vector6d& q, Vector6d& lower, Vector6d& upper) const {
  lower = limits_.lower;
  upper = limits_.upper;
  for (const auto& c : coupled_limits_)
    if (c.active(q)) {
      if (c.upper) upper[c.joint] = std::min(upper[c.joint], c.bound(q));
      else lower[c.joint] = std::max(lower[c.joint], c.bound(q));
    }
}

bool RobotModel::within_limits(const Vector6d& q, double tol) const {
  Vector6d lo, hi;
  bounds_at(q, lo, hi);
  for (int j = 0; j < 6; ++j)
    if (!(q[j] >= lo[j] - tol && q[j] <= hi[j] + tol)) return false;
  return true;
}

void RobotModel::check_limits(const Vector6d& q, const std::string& context) const {
  check_finite(q, context.empty() ? "joint vector" : context.c_str());
  Vector6d lo, hi;
  bounds_at(q, lo, hi);
  for (int j = 0; j < 6; ++j)
    if (q[j] < lo[j] - 1e-12 || q[j] > hi[j] + 1e-12) {
      std::ostringstream msg;
      msg << (context.empty() ? "" : context + ": ") << joint_label(j) << " = " << q[j] / kDeg
          << " deg is outside its limits [" << lo[j] / kDeg << ", " << hi[j] / kDeg << "] deg of robot '" << name_ << "'";
      if (lo[j] != limits_.lower[j] || hi[j] != limits_.upper[j]) msg << " (coupled limit active)";
      throw InvalidInputError(msg.str());
    }
}

double RobotModel::distance_to_limits(const Vector6d& q, int* joint) const {
  Vector6d lo, hi;
  bounds_at(q, lo, hi);
  double best = std::numeric_limits<double>::infinity();
  for (int j = 0; j < 6; ++j) {
    const double d = std::min(q[j] - lo[j], hi[j] - q[j]);
    if (d < best) {
      best = d;
      if (joint) *joint = j;
    }
  }
  return best;
}

RobotModel RobotModel::load(const std::string& name_or_path, const std::vector<std::string>& search_paths) {
  const fs::path yaml_path = find_robot_yaml(name_or_path, search_paths);
  const std::string file = yaml_path.string();
  YAML::Node root;
  try {
    root = YAML::LoadFile(file);
  } catch (const YAML::Exception& e) {
    throw RobotModelError(file + ": malformed YAML (" + std::string(e.what()) + ")");
  }
  if (!root.IsMap()) throw RobotModelError(file + ": expected a mapping at the top level");
  const fs::path folder = yaml_path.parent_path();
  const std::string name = optional<std::string>(root, "name", folder.filename().string(), file);
  const fs::path urdf_path = folder / required<std::string>(root, "urdf", file);
  const std::string base = optional<std::string>(root, "base_link", "base_link", file);
  const std::string tip = optional<std::string>(root, "flange_link", "tool0", file);
  UrdfChain uc = chain_from_urdf_file(urdf_path.string(), base, tip);

  JointLimits limits;
  if (uc.joints.size() != 6)
    throw RobotModelError(urdf_path.string() + ": the chain " + base + " -> " + tip + " has " +
                          std::to_string(uc.joints.size()) + " movable joints; curvetrack handles 6-axis arms");
  for (int j = 0; j < 6; ++j) {
    if (!uc.joints[j].has_limits)
      throw RobotModelError(urdf_path.string() + ": joint '" + uc.joints[j].name + "' has no <limit> (lower, upper, velocity)");
    limits.lower[j] = uc.joints[j].lower_rad;
    limits.upper[j] = uc.joints[j].upper_rad;
    limits.velocity[j] = uc.joints[j].velocity_rad_s;
    if (!(limits.velocity[j] > 0))
      throw RobotModelError(urdf_path.string() + ": joint '" + uc.joints[j].name + "' has no positive velocity limit");
  }
  RobotModel robot(name, std::move(uc.chain), limits);
  robot.folder_ = folder.string();
  std::vector<std::string> names;
  for (const auto& j : uc.joints) names.push_back(j.name);
  robot.set_joint_names(names);
  robot.set_vendor(optional<std::string>(root, "vendor", "", file), optional<std::string>(root, "model", "", file),
                   optional<std::string>(root, "controller_profile", "", file),
                   optional<std::string>(root, "flange_convention", "", file));

  // Acceleration limits: constants (rad/s^2 or deg/s^2), optionally a (q2, q3) table for J1-J3.
  const YAML::Node acc = root["acceleration_limits"];
  if (!acc) throw RobotModelError(file + ": missing key 'acceleration_limits'");
  Vector6d constants;
  if (acc["constant_rad_s2"]) constants = vector6(acc, "constant_rad_s2", file);
  else if (acc["constant_deg_s2"]) constants = vector6(acc, "constant_deg_s2", file, kDeg);
  else throw RobotModelError(file + ": acceleration_limits needs 'constant_rad_s2' or 'constant_deg_s2'");
  try {
    if (acc["table"]) {
      const auto joints = optional<std::vector<int>>(acc, "table_joints", {1, 2, 3}, file);
      if (joints != std::vector<int>{1, 2, 3})
        throw RobotModelError(file + ": acceleration_limits.table_joints must be [1, 2, 3]");
      const fs::path table = folder / required<std::string>(acc, "table", file);
      robot.set_acceleration_limits(AccelerationLimits(constants, AccelerationTable::read_csv(table.string())));
    } else {
      robot.set_acceleration_limits(AccelerationLimits(constants));
    }
  } catch (const InvalidInputError& e) {
    throw RobotModelError(file + ": " + e.what());
  }

  if (const YAML::Node coupled = root["coupled_limits"]) {
    std::vector<CoupledLimit> list;
    for (std::size_t i = 0; i < coupled.size(); ++i) {
      const YAML::Node c = coupled[i];
      const std::string where = file + ": coupled_limits[" + std::to_string(i) + "]";
      CoupledLimit cl;
      cl.joint = required<int>(c, "joint", where) - 1;
      cl.if_joint = required<int>(c, "if_joint", where) - 1;
      const std::string side = required<std::string>(c, "side", where);
      if (side != "upper" && side != "lower") throw RobotModelError(where + ": side must be 'upper' or 'lower'");
      cl.upper = side == "upper";
      if (c["if_below"]) { cl.below = true; cl.threshold_rad = required<double>(c, "if_below", where) * kDeg; }
      else if (c["if_above"]) { cl.below = false; cl.threshold_rad = required<double>(c, "if_above", where) * kDeg; }
      else throw RobotModelError(where + ": needs 'if_below' or 'if_above'");
      cl.limit_rad = required<double>(c, "limit", where) * kDeg;
      cl.slope = optional<double>(c, "slope", 0.0, where);
      cl.reference_rad = optional<double>(c, "reference", 0.0, where) * kDeg;
      if (cl.joint < 0 || cl.joint > 5 || cl.if_joint < 0 || cl.if_joint > 5)
        throw RobotModelError(where + ": joints are numbered 1..6");
      list.push_back(cl);
    }
    robot.set_coupled_limits(list);
  }

  if (const YAML::Node map = root["controller_joint_map"]) {
    Matrix6d m = Matrix6d::Identity();
    for (std::size_t i = 0; i < map.size(); ++i) {
      const auto e = map[i].as<std::vector<double>>();
      if (e.size() != 3) throw RobotModelError(file + ": controller_joint_map entries are [joint, other, factor]");
      const int a = static_cast<int>(e[0]) - 1, b = static_cast<int>(e[1]) - 1;
      if (a < 0 || a > 5 || b < 0 || b > 5) throw RobotModelError(file + ": controller_joint_map joints are numbered 1..6");
      m(a, b) += e[2];
    }
    robot.set_controller_map(m);
  }

  if (const YAML::Node tools = root["tools"]) {
    if (!tools.IsMap()) throw RobotModelError(file + ": 'tools' must be a mapping of name -> tool");
    for (const auto& kv : tools) robot.add_tool(parse_tool(kv.first.as<std::string>(), kv.second, file));
  }
  return robot;
}

double line_distance(const Eigen::Vector3d& a, const Eigen::Vector3d& ha, const Eigen::Vector3d& b,
                     const Eigen::Vector3d& hb, Eigen::Vector3d* midpoint) {
  const Eigen::Vector3d n = ha.cross(hb);
  const double n2 = n.squaredNorm();
  const Eigen::Vector3d ab = b - a;
  if (n2 < 1e-20) {
    // Parallel lines: any point of a is as good as another; report the perpendicular distance.
    const Eigen::Vector3d perp = ab - ab.dot(ha) * ha;
    if (midpoint) *midpoint = a + 0.5 * perp;
    return perp.norm();
  }
  const double s = ab.cross(hb).dot(n) / n2;
  const double t = ab.cross(ha).dot(n) / n2;
  const Eigen::Vector3d pa = a + s * ha;
  const Eigen::Vector3d pb = b + t * hb;
  if (midpoint) *midpoint = 0.5 * (pa + pb);
  return (pa - pb).norm();
}

Eigen::Vector3d ZeroGeometry::wrist_centre() const {
  Eigen::Vector3d c;
  line_distance(point[3], axis[3], point[4], axis[4], &c);
  return c;
}

}  // namespace curvetrack
