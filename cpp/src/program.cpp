#include "curvetrack/program.hpp"

#include <cmath>
#include <sstream>

#include "curvetrack/error.hpp"

namespace curvetrack {
namespace {

std::string where_of(std::size_t i, const Primitive& p) {
  return "primitive " + std::to_string(i) + " (" + to_string(p.type) + ")";
}

std::string num(double x) {
  std::ostringstream os;
  os.precision(10);
  os << x;
  return os.str();
}

template <class V>
void check_finite(const V& v, const std::string& where, const char* field) {
  for (Eigen::Index k = 0; k < v.size(); ++k)
    if (!std::isfinite(v[k]))
      throw InvalidInputError(where + ": " + field + "[" + std::to_string(k) + "] is NaN or inf");
}

// The field names are put together only for a message: validate() runs on every emulation.
void check_pose(const TcpPose& pose, const std::string& where, const std::string& field) {
  if (!pose.position_mm.allFinite()) check_finite(pose.position_mm, where, (field + ".position_mm").c_str());
  const Eigen::Vector4d q = pose.wxyz();
  if (!q.allFinite()) check_finite(q, where, (field + ".orientation_wxyz").c_str());
  const double n = q.norm();
  if (n == 0.0) throw InvalidInputError(where + ": " + field + ".orientation_wxyz is the zero quaternion");
  if (std::abs(n - 1.0) > kQuaternionUnitTol)
    throw InvalidInputError(where + ": " + field + ".orientation_wxyz is not a unit quaternion (norm " + num(n) +
                            "); normalize it");
}

void check_target(const Target& t, const std::string& where, const std::string& field) {
  if (t.pose) check_pose(*t.pose, where, field);
  if (t.joints_rad && !t.joints_rad->allFinite()) check_finite(*t.joints_rad, where, (field + ".joints_rad").c_str());
  if (t.confdata && (t.confdata->cfx < 0 || t.confdata->cfx > 7))
    throw InvalidInputError(where + ": " + field + ".confdata cfx = " + std::to_string(t.confdata->cfx) +
                            " is out of range 0..7");
  if (t.fanuc_config) {
    try {
      (void)FanucConfig::parse(*t.fanuc_config);
    } catch (const InvalidInputError& e) {
      throw InvalidInputError(where + ": " + field + ".fanuc_config: " + e.what());
    }
  }
}

/// Distance of b from the line through a and c, and the chord |c - a|.
void via_geometry(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c, double& dist,
                  double& chord) {
  const Eigen::Vector3d ac = c - a;
  chord = ac.norm();
  dist = chord > 0 ? ac.cross(b - a).norm() / chord : (b - a).norm();
}

}  // namespace

std::string to_string(MotionType t) {
  switch (t) {
    case MotionType::MoveJ: return "MoveJ";
    case MotionType::MoveL: return "MoveL";
    case MotionType::MoveC: return "MoveC";
  }
  return "?";
}

MotionType motion_type_from_string(const std::string& text) {
  if (text == "MoveJ" || text == "MoveAbsJ") return MotionType::MoveJ;
  if (text == "MoveL") return MotionType::MoveL;
  if (text == "MoveC") return MotionType::MoveC;
  throw InvalidInputError("unknown motion type '" + text + "' (known: MoveJ, MoveL, MoveC; MoveAbsJ reads as MoveJ)");
}

// ---- TcpPose / Target / Primitive ---------------------------------------------------------------

TcpPose TcpPose::from_pose(const Pose& pose) {
  Eigen::Quaterniond q(pose.rotation());
  q.normalize();
  // One representative of +-q, so that equal rotations serialize alike.
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  return TcpPose(pose.translation(), q);
}

TcpPose TcpPose::from_wxyz(const Eigen::Vector3d& p, double w, double x, double y, double z) {
  return TcpPose(p, Eigen::Quaterniond(w, x, y, z));
}

Pose TcpPose::to_pose() const {
  Pose T = Pose::Identity();
  T.linear() = orientation.normalized().toRotationMatrix();
  T.translation() = position_mm;
  return T;
}

bool TcpPose::operator==(const TcpPose& o) const {
  return position_mm == o.position_mm && orientation.coeffs() == o.orientation.coeffs();
}

Target Target::from_pose(const Pose& pose, std::optional<Vector6d> joints_rad, std::optional<AbbConfdata> confdata) {
  Target t;
  t.pose = TcpPose::from_pose(pose);
  t.joints_rad = joints_rad;
  t.confdata = confdata;
  return t;
}

Target Target::from_joints(const Vector6d& joints_rad) {
  Target t;
  t.joints_rad = joints_rad;
  return t;
}

bool Target::operator==(const Target& o) const {
  return pose == o.pose && joints_rad == o.joints_rad && confdata == o.confdata && fanuc_config == o.fanuc_config;
}

Primitive Primitive::move_j(const Vector6d& joints_rad, const Speed& speed, const Zone& zone) {
  Primitive p;
  p.type = MotionType::MoveJ;
  p.target = Target::from_joints(joints_rad);
  p.speed = speed;
  p.zone = zone;
  return p;
}

Primitive Primitive::move_l(const Target& target, const Speed& speed, const Zone& zone) {
  Primitive p;
  p.type = MotionType::MoveL;
  p.target = target;
  p.speed = speed;
  p.zone = zone;
  return p;
}

Primitive Primitive::move_c(const Target& via, const Target& target, const Speed& speed, const Zone& zone) {
  Primitive p;
  p.type = MotionType::MoveC;
  p.via = via;
  p.target = target;
  p.speed = speed;
  p.zone = zone;
  return p;
}

Target retarget(const Target& target, const Pose& pose, const InverseKinematics& ik, const Vector6d& seed) {
  const IkSolution sol = ik.nearest(pose, seed);
  Target t = target;
  t.pose = TcpPose::from_pose(pose);
  t.joints_rad = sol.q;
  if (target.confdata) t.confdata = abb_confdata(ik, sol.q);
  if (target.fanuc_config) t.fanuc_config = fanuc_config(ik, sol.q).to_string();
  return t;
}

bool Primitive::operator==(const Primitive& o) const {
  return type == o.type && target == o.target && via == o.via && speed == o.speed && zone == o.zone &&
         allow_collinear_via == o.allow_collinear_via && tool == o.tool && metadata == o.metadata;
}

// ---- Program ------------------------------------------------------------------------------------

void Program::validate() const {
  if (primitives.empty()) throw InvalidInputError("program has no primitives");
  if (tool_frame) check_pose(*tool_frame, "program", "tool_frame");
  if (start_joints_rad) check_finite(*start_joints_rad, "program", "start_joints_rad");
  if (!start_joints_rad && !primitives.front().target.joints_rad)
    throw InvalidInputError(
        "primitive 0 (" + to_string(primitives.front().type) +
        "): the program has no start joint state: set start_joints_rad or the first primitive's target.joints_rad");

  for (std::size_t i = 0; i < primitives.size(); ++i) {
    const Primitive& p = primitives[i];
    const std::string w = where_of(i, p);
    check_target(p.target, w, "target");
    if (p.via) check_target(*p.via, w, "via");
    switch (p.type) {
      case MotionType::MoveJ:
        if (!p.target.joints_rad) throw InvalidInputError(w + ": a MoveJ needs target.joints_rad");
        if (p.via) throw InvalidInputError(w + ": only a MoveC has a via point");
        break;
      case MotionType::MoveL:
        if (!p.target.pose) throw InvalidInputError(w + ": a MoveL needs a target pose (position_mm, orientation_wxyz)");
        if (p.via) throw InvalidInputError(w + ": only a MoveC has a via point");
        break;
      case MotionType::MoveC:
        if (!p.target.pose) throw InvalidInputError(w + ": a MoveC needs a target pose (position_mm, orientation_wxyz)");
        if (!p.via) throw InvalidInputError(w + ": a MoveC needs a via (circle point)");
        if (!p.via->pose) throw InvalidInputError(w + ": the MoveC via needs a pose (position_mm, orientation_wxyz)");
        break;
    }
    // Programs repeat one speed and zone over many moves: check each distinct one once.
    if (i == 0 || !(p.speed == primitives[i - 1].speed)) p.speed.check(w + ": speed");
    if (i == 0 || !(p.zone == primitives[i - 1].zone)) p.zone.check(w + ": zone");
    if (p.speed.vendor != p.zone.vendor)
      throw InvalidInputError(w + ": speed '" + p.speed.to_string() + "' is " + to_string(p.speed.vendor) +
                              " but zone '" + p.zone.to_string() + "' is " + to_string(p.zone.vendor));

    if (p.type == MotionType::MoveC) {
      const Eigen::Vector3d& b = p.via->pose->position_mm;
      const Eigen::Vector3d& c = p.target.pose->position_mm;
      if ((c - b).norm() < kCoincidentMm) throw InvalidInputError(w + ": via coincides with the target");
      const std::optional<TcpPose>& start = i > 0 ? primitives[i - 1].target.pose : std::optional<TcpPose>();
      if (start) {
        const Eigen::Vector3d& a = start->position_mm;
        double dist = 0, chord = 0;
        via_geometry(a, b, c, dist, chord);
        if (chord < kCoincidentMm)
          throw InvalidInputError(w + ": the target coincides with the start (previous target); a full circle "
                                      "needs two MoveC");
        if ((b - a).norm() < kCoincidentMm) throw InvalidInputError(w + ": via coincides with the start (previous target)");
        if (dist <= kCollinearViaRelTol * chord && !p.allow_collinear_via)
          throw InvalidInputError(w + ": via is collinear with the start and target (" + num(dist) +
                                  " mm from the chord of " + num(chord) +
                                  " mm): use a MoveL, or set allow_collinear_via to run it as a line");
      }
    }
  }
}

Vector6d Program::start_joints() const {
  if (start_joints_rad) return *start_joints_rad;
  if (!primitives.empty() && primitives.front().target.joints_rad) return *primitives.front().target.joints_rad;
  throw InvalidInputError("program has no start joint state (start_joints_rad or primitive 0 target.joints_rad)");
}

Program Program::with_speed(const Speed& speed, std::size_t first) const {
  speed.check("with_speed");
  Program out = *this;
  for (std::size_t i = first; i < out.primitives.size(); ++i) out.primitives[i].speed = speed;
  return out;
}

Program Program::with_zone(const Zone& zone, std::size_t first, const std::optional<Zone>& last_zone) const {
  zone.check("with_zone");
  if (last_zone) last_zone->check("with_zone last_zone");
  Program out = *this;
  for (std::size_t i = first; i < out.primitives.size(); ++i) out.primitives[i].zone = zone;
  if (last_zone && !out.primitives.empty() && out.primitives.size() > first) out.primitives.back().zone = *last_zone;
  return out;
}

double arc_length_mm(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d u = b - a, v = c - a;
  const Eigen::Vector3d n = u.cross(v);
  const double n2 = n.squaredNorm();
  const double chord = v.norm();
  if (chord == 0.0 || std::sqrt(n2) <= kCollinearViaRelTol * chord * chord) return chord;
  // Circumcentre of a, b, c (relative to a).
  const Eigen::Vector3d centre = (u.squaredNorm() * v.cross(n) + v.squaredNorm() * n.cross(u)) / (2.0 * n2);
  const double r = centre.norm();
  const Eigen::Vector3d ra = -centre, rc = v - centre;
  const Eigen::Vector3d axis = n / std::sqrt(n2);  // a -> b -> c runs counter-clockwise about this axis
  double phi = std::atan2(axis.dot(ra.cross(rc)), ra.dot(rc));
  if (phi < 0) phi += 2.0 * M_PI;
  return r * phi;
}

std::vector<double> Program::segment_lengths_mm() const {
  std::vector<double> out(primitives.size(), 0.0);
  for (std::size_t i = 1; i < primitives.size(); ++i) {
    const Primitive& p = primitives[i];
    const auto& start = primitives[i - 1].target.pose;
    if (!start || !p.target.pose) continue;
    const Eigen::Vector3d& a = start->position_mm;
    const Eigen::Vector3d& c = p.target.pose->position_mm;
    if (p.type == MotionType::MoveC && p.via && p.via->pose)
      out[i] = arc_length_mm(a, p.via->pose->position_mm, c);
    else
      out[i] = (c - a).norm();
  }
  return out;
}

double Program::path_length_mm() const {
  double s = 0;
  for (double l : segment_lengths_mm()) s += l;
  return s;
}

bool Program::operator==(const Program& o) const {
  return robot == o.robot && tool == o.tool && tool_frame == o.tool_frame && start_joints_rad == o.start_joints_rad &&
         primitives == o.primitives && metadata == o.metadata;
}

}  // namespace curvetrack
