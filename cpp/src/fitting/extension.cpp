#include "curvetrack/fitting/extension.hpp"

#include <cmath>

#include "curvetrack/configuration.hpp"
#include "curvetrack/error.hpp"
#include "curvetrack/inverse_kinematics.hpp"
#include "curvetrack/poe_kinematics.hpp"

namespace curvetrack::fitting {
namespace {

Eigen::Matrix3d slerp(const Eigen::Matrix3d& R0, const Eigen::Matrix3d& R1, double t) {
  const Eigen::AngleAxisd aa(Eigen::Matrix3d(R0.transpose() * R1));
  return R0 * Eigen::AngleAxisd(t * aa.angle(), aa.axis()).toRotationMatrix();
}

Pose make_pose(const Eigen::Vector3d& p, const Eigen::Matrix3d& R) {
  Pose T = Pose::Identity();
  T.linear() = R;
  T.translation() = p;
  return T;
}

struct Extender {
  const RobotModel& robot;
  PoeKinematics kin;
  InverseKinematics ik;

  Pose pose_of(const Target& t, const std::string& where) const {
    if (t.pose) return t.pose->to_pose();
    if (t.joints_rad) return kin.fk(*t.joints_rad);
    throw InvalidInputError("extend_program: " + where + " has neither a pose nor joints");
  }
  Vector6d joints_of(const Target& t, const std::string& where) const {
    if (t.joints_rad) return *t.joints_rad;
    if (t.pose && t.confdata) return solve_with_confdata(ik, t.pose->to_pose(), *t.confdata).q;
    throw InvalidInputError("extend_program: " + where + " needs joints (or a pose with confdata)");
  }
  // A pose target replacing `old`: joints nearest the old ones, vendor configuration recomputed.
  Target retarget(const Target& old, const Pose& pose, const Vector6d& seed, const std::string& where) const {
    try {
      return curvetrack::retarget(old, pose, ik, seed);
    } catch (const UnreachableError& e) {
      throw UnreachableError("extend_program: the extended " + where + " is unreachable: " + e.what());
    }
  }
  Target joint_target(const Target& old, const Vector6d& q, const std::string& where) const {
    if (!robot.within_limits(q))
      throw UnreachableError("extend_program: the extended " + where + " leaves the joint limits");
    Target t = old;
    t.joints_rad = q;
    t.pose = TcpPose::from_pose(kin.fk(q));
    if (old.confdata) t.confdata = abb_confdata(ik, q);
    if (old.fanuc_config) t.fanuc_config = fanuc_config(ik, q).to_string();
    return t;
  }
  double movej_length(const Vector6d& qa, const Vector6d& qb) const {
    double len = 0;
    Eigen::Vector3d prev = kin.fk(qa).translation();
    const int K = 400;
    for (int k = 1; k <= K; ++k) {
      const Eigen::Vector3d p = kin.fk(qa + (static_cast<double>(k) / K) * (qb - qa)).translation();
      len += (p - prev).norm();
      prev = p;
    }
    return len;
  }
  // The joint vector q_from + delta * dq whose joint-interpolated TCP path from q_from is `ext` mm long
  // (the TCP speed along a joint line is not uniform, so delta is found by bracketing and bisection).
  Vector6d along_joint_line(const Vector6d& q_from, const Vector6d& dq, double ext, double seg_len,
                            const std::string& where) const {
    double lo = 0, hi = ext / seg_len;
    for (int it = 0; movej_length(q_from, q_from + hi * dq) < ext; ++it) {
      if (it > 40 || !robot.within_limits(q_from + hi * dq))
        throw UnreachableError("extend_program: the extended " + where + " leaves the joint limits");
      lo = hi;
      hi *= 2;
    }
    for (int it = 0; it < 60 && hi - lo > 1e-12 * hi; ++it) {
      const double mid = 0.5 * (lo + hi);
      (movej_length(q_from, q_from + mid * dq) < ext ? lo : hi) = mid;
    }
    return q_from + 0.5 * (lo + hi) * dq;
  }

  // Extends primitive `k` (start = target of k-1) by `ext` mm at its end (at_end) or its start.  At the
  // start, primitives[k-1].target moves.
  void extend(Program& prog, std::size_t k, double ext, bool at_end) const {
    if (ext == 0) return;
    Primitive& p = prog.primitives[k];
    Target& prev = prog.primitives[k - 1].target;
    const std::string name = "primitive " + std::to_string(k);
    const Pose S = pose_of(prev, "primitive " + std::to_string(k - 1) + " target");
    const Pose E = pose_of(p.target, name + " target");
    const std::optional<Vector6d> old_start = prev.joints_rad;
    if (p.type == MotionType::MoveL) {
      const Eigen::Vector3d d = E.translation() - S.translation();
      const double L = d.norm();
      if (!(L > 1e-9)) throw InvalidInputError("extend_program: " + name + " (MoveL) has zero length");
      const double u = at_end ? 1.0 + ext / L : -ext / L;
      const Pose T = make_pose(S.translation() + u * d, slerp(S.linear(), E.linear(), u));
      if (at_end) p.target = retarget(p.target, T, joints_of(p.target, name + " target"), name + " target");
      else prev = retarget(prev, T, joints_of(prev, name + " start"), name + " start");
    } else if (p.type == MotionType::MoveC) {
      if (!p.via) throw InvalidInputError("extend_program: " + name + " (MoveC) has no circle point");
      const Pose V = pose_of(*p.via, name + " circle point");
      const Eigen::Vector3d A = S.translation(), ab = V.translation() - A, ac = E.translation() - A;
      const Eigen::Vector3d n = ab.cross(ac);
      if (!(n.norm() > 1e-9 * ab.norm() * ac.norm()))
        throw InvalidInputError("extend_program: " + name + " (MoveC) has a collinear circle point");
      const Eigen::Vector3d c = A + (ac.squaredNorm() * n.cross(ab) + ab.squaredNorm() * ac.cross(n)) / (2 * n.squaredNorm());
      const double r = (A - c).norm();
      const Eigen::Vector3d k_axis = n.normalized(), u = (A - c) / r, w = k_axis.cross(u);
      double sweep = std::atan2((E.translation() - c).dot(w), (E.translation() - c).dot(u));
      if (sweep <= 0) sweep += 2 * M_PI;
      const double dphi = ext / r;
      auto point = [&](double phi) { return Eigen::Vector3d(c + r * (std::cos(phi) * u + std::sin(phi) * w)); };
      const double a0 = at_end ? 0.0 : -dphi, a1 = at_end ? sweep + dphi : sweep;
      if (a1 - a0 >= 2 * M_PI - 1e-6)
        throw InvalidInputError("extend_program: extending " + name + " (MoveC, radius " + std::to_string(r) +
                                " mm) by " + std::to_string(ext) + " mm would make it a full circle");
      const double mid = 0.5 * (a0 + a1);
      auto rot = [&](double phi) { return slerp(S.linear(), E.linear(), phi / sweep); };
      const Pose Vn = make_pose(point(mid), rot(mid));
      p.via = retarget(*p.via, Vn, joints_of(*p.via, name + " circle point"), name + " circle point");
      if (at_end) {
        p.target = retarget(p.target, make_pose(point(a1), rot(a1)), joints_of(p.target, name + " target"),
                            name + " target");
      } else {
        prev = retarget(prev, make_pose(point(a0), rot(a0)), joints_of(prev, name + " start"), name + " start");
      }
    } else {
      const Vector6d qs = joints_of(prev, name + " start"), qe = joints_of(p.target, name + " target");
      const double L = movej_length(qs, qe);
      if (!(L > 1e-9)) throw InvalidInputError("extend_program: " + name + " (MoveJ) has a zero-length TCP path");
      const Vector6d q = at_end ? along_joint_line(qe, qe - qs, ext, L, name + " target")
                                : along_joint_line(qs, qs - qe, ext, L, name + " start");
      if (at_end) p.target = joint_target(p.target, q, name + " target");
      else prev = joint_target(prev, q, name + " start");
    }
    // A start state equal to the old start target follows it (another start state, e.g. home, stays).
    if (!at_end && k == 1 && prog.start_joints_rad && old_start && *prog.start_joints_rad == *old_start)
      prog.start_joints_rad = prev.joints_rad;
  }
};

}  // namespace

Program extend_program(const Program& program, const RobotModel& robot, const Pose& flange_T_tcp,
                       const ExtensionOptions& o) {
  if (!(std::isfinite(o.start_mm) && o.start_mm >= 0 && std::isfinite(o.end_mm) && o.end_mm >= 0))
    throw InvalidInputError("extend_program: start_mm and end_mm must be finite and >= 0, got " +
                            std::to_string(o.start_mm) + " and " + std::to_string(o.end_mm));
  if (program.primitives.size() < 2)
    throw InvalidInputError("extend_program: the program needs a start MoveJ and at least one motion primitive");
  if (program.primitives[0].type != MotionType::MoveJ || !program.primitives[0].target.joints_rad)
    throw InvalidInputError("extend_program: primitives[0] must be the MoveJ to the start, with joints");
  Program out = program;
  const Extender ex{robot, PoeKinematics(robot, flange_T_tcp), InverseKinematics(robot, flange_T_tcp)};
  ex.extend(out, out.primitives.size() - 1, o.end_mm, true);
  ex.extend(out, 1, o.start_mm, false);
  out.metadata["extension_start_mm"] = std::to_string(o.start_mm);
  out.metadata["extension_end_mm"] = std::to_string(o.end_mm);
  out.validate();
  return out;
}

}  // namespace curvetrack::fitting
