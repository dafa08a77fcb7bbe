#include "curvetrack/controller/controller.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <Eigen/LU>

#include "curvetrack/controller/abb.hpp"
#include "curvetrack/controller/fanuc.hpp"
#include "curvetrack/controller/servo.hpp"
#include "curvetrack/controller/time_law.hpp"
#include "curvetrack/error.hpp"

namespace curvetrack::controller {

namespace {
constexpr double kArcFadeMm = 10.0;  // the arc term fades in / out over this much of a circle's interior
constexpr long kAlongPathStride = 4;  // reference samples between two along-path gradients

// Where each tracked sample lies along the path, and where the log shows it: the reference's arc length
// s at the sample's time (output i is at reference time i - offset - delay) plus the deflection's
// along-path part ds = t . J_p (q - r) / |t|^2, t = J_p dq/ds the path's tangent (J_p: the Jacobian's
// position rows at the reference); sigma = s + ds, target = s + lead_share ds where ds > 0 (a lead),
// s + ds where not (a lag shows whole).  The gradient g = J_p^T t / |t|^2 changes slowly along the
// path: it is computed on every kAlongPathStride-th reference sample and interpolated in between (a
// sample's ds then costs a dot product).
void along_path_coordinates(const PoeKinematics& kin, const std::vector<Vector6d>& qr, const std::vector<double>& sr,
                            const std::vector<Vector6d>& qs, long offset, double delay_samples, double lead_share,
                            std::vector<double>& sigma, std::vector<double>& target) {
  const long nr = static_cast<long>(qr.size());
  // dq/ds by central differences where the reference moves; at rest the nearest moving sample's.
  std::vector<Vector6d> dq_ds(nr, Vector6d::Zero());
  std::vector<char> moving(nr, 0);
  for (long k = 0; k < nr; ++k) {
    const long a = std::max(0L, k - 1), b = std::min(nr - 1, k + 1);
    const double ds = sr[b] - sr[a];
    if (ds > 1e-9) {
      dq_ds[k] = (qr[b] - qr[a]) / ds;
      moving[k] = 1;
    }
  }
  for (long k = 1; k < nr; ++k)
    if (!moving[k] && moving[k - 1]) {
      dq_ds[k] = dq_ds[k - 1];
      moving[k] = 2;
    }
  for (long k = nr - 2; k >= 0; --k)
    if (!moving[k] && moving[k + 1]) {
      dq_ds[k] = dq_ds[k + 1];
      moving[k] = 2;
    }
  const long ng = (nr - 1) / kAlongPathStride + 2;
  std::vector<Vector6d> grad(ng, Vector6d::Zero());
  for (long m = 0; m < ng; ++m) {
    const long k = std::min(m * kAlongPathStride, nr - 1);
    Pose T;
    Jacobian6d J;
    kin.fk_jacobian(qr[k], T, J);
    const Eigen::Vector3d t = J.topRows<3>() * dq_ds[k];
    const double t2 = t.squaredNorm();
    // A pure reorientation has no along-path direction: nothing to move along.
    if (t2 > 1e-12) grad[m] = J.topRows<3>().transpose() * t / t2;
  }
  const long ns = static_cast<long>(qs.size());
  sigma.resize(ns);
  target.resize(ns);
  for (long i = 0; i < ns; ++i) {
    const double tr = std::clamp(static_cast<double>(i - offset) - delay_samples, 0.0, static_cast<double>(nr - 1));
    const long k0 = std::min(static_cast<long>(tr), nr - 1), k1 = std::min(k0 + 1, nr - 1);
    const double f = tr - k0;
    const double s = (1.0 - f) * sr[k0] + f * sr[k1];
    const Vector6d r = (1.0 - f) * qr[k0] + f * qr[k1];
    const double tg = tr / kAlongPathStride;
    const long m0 = std::min(static_cast<long>(tg), ng - 1), m1 = std::min(m0 + 1, ng - 1);
    const double fg = tg - m0;
    // Between two gradients the second sits at the stride, or at the last sample for the final one.
    const double span = static_cast<double>(std::min((m0 + 1) * kAlongPathStride, nr - 1) - m0 * kAlongPathStride);
    const double w = span > 0 ? std::clamp(fg * kAlongPathStride / span, 0.0, 1.0) : 0.0;
    const double ds = ((1.0 - w) * grad[m0] + w * grad[m1]).dot(qs[i] - r);
    sigma[i] = s + ds;
    target[i] = s + (ds > 0 ? lead_share : 1.0) * ds;
  }
}
}  // namespace

Pose program_tool(const RobotModel& robot, const Program& program) {
  if (program.tool_frame) return program.tool_frame->to_pose();
  return robot.tool(program.tool).flange_T_tcp;
}

Controller::Controller(const RobotModel& robot, const Pose& flange_T_tcp, ControllerProfile profile)
    : robot_(robot), flange_T_tcp_(flange_T_tcp), profile_(std::move(profile)), kin_(robot, flange_T_tcp) {
  profile_.check();
  if (InverseKinematics::structure_problem(robot).empty())
    closed_form_ = std::make_shared<const InverseKinematics>(robot, flange_T_tcp);
}

Controller::Controller(const RobotModel& robot, const std::string& tool)
    : Controller(robot, robot.tool(tool).flange_T_tcp, ControllerProfile::for_robot(robot)) {}

EmulationResult Controller::run(const Program& program, const EmulationOptions& opt) const {
  program.validate();
  if (program.tool_frame) {
    const Pose T = program.tool_frame->to_pose();
    if ((T.translation() - flange_T_tcp_.translation()).norm() > 1e-6 ||
        (T.linear() - flange_T_tcp_.linear()).norm() > 1e-9)
      throw InvalidInputError("controller: the program's tool frame differs from the controller's TCP");
  }
  const Vector6d start = opt.start_joints ? *opt.start_joints : program.start_joints();
  check_finite(start, "controller: start joints");
  robot_.check_limits(start, "controller: start joints");
  if (!(opt.settle_position_tol_rad > 0)) throw InvalidInputError("controller: settle_position_tol_rad must be > 0");

  EmulationResult res;
  // 1. Vendor semantics and targets.
  std::vector<PlannedMove> moves;
  for (std::size_t k = 0; k < program.primitives.size(); ++k) {
    const Primitive& pr = program.primitives[k];
    const std::string where = "primitive " + std::to_string(k);
    if (!pr.tool.empty() && pr.tool != program.tool)
      throw InvalidInputError(where + ": a tool change inside a program (tool '" + pr.tool + "') is not supported");
    PlannedMove m;
    m.primitive = static_cast<int>(k);
    // Speed and zone are checked and translated once per distinct pair (programs repeat them).
    if (k > 0 && pr.speed == program.primitives[k - 1].speed && pr.zone == program.primitives[k - 1].zone) {
      m.semantics = moves.back().semantics;
    } else {
      m.semantics = profile_.vendor == ControllerVendor::Abb ? abb_semantics(pr.speed, pr.zone, profile_, where)
                                                            : fanuc_semantics(pr.speed, pr.zone, profile_, where);
    }
    if (pr.target.joints_rad) {
      m.target_joints = *pr.target.joints_rad;
      m.has_target_joints = true;
      robot_.check_limits(m.target_joints, where + ": target joints");
    }
    if (pr.type == MotionType::MoveJ) {
      m.kind = PlannedMove::Kind::Joint;
      if (!m.has_target_joints) throw InvalidInputError(where + ": a MoveJ needs joint targets");
      m.target = kin_.fk(m.target_joints);
    } else {
      m.kind = pr.type == MotionType::MoveL ? PlannedMove::Kind::Line : PlannedMove::Kind::Circle;
      if (!pr.target.pose) throw InvalidInputError(where + ": a " + to_string(pr.type) + " needs a pose target");
      m.target = pr.target.pose->to_pose();
      if (pr.type == MotionType::MoveC) {
        if (!pr.via || !pr.via->pose) throw InvalidInputError(where + ": a MoveC needs a circle point pose");
        m.via = pr.via->pose->position_mm;
      }
      if (m.has_target_joints) {
        const Pose T = kin_.fk(m.target_joints);
        if ((T.translation() - m.target.translation()).norm() > 0.5)
          res.warnings.push_back({m.primitive, "target_joints",
                                  where + ": the target's joints do not reach its pose (" +
                                      std::to_string((T.translation() - m.target.translation()).norm()) + " mm)"});
      }
    }
    moves.push_back(m);
  }

  // 2. Geometry and time law.
  const Path path(kin_, profile_, start, moves, res.warnings, opt.closed_form_ik ? closed_form_.get() : nullptr);
  const TimeLaw law(path, robot_, profile_, start, res.warnings);
  res.path_length_mm = path.length();
  res.sample_period_s = profile_.sample_period_s;
  const double dt_log = profile_.sample_period_s;
  const double dt_ctrl = dt_log * profile_.log_clock_factor;
  res.reference_duration_s = law.duration() / profile_.log_clock_factor;

  // 3. Reference on the log grid (controller time k * dt_ctrl), then the servo tracking model.
  const long n_ref = static_cast<long>(std::ceil(law.duration() / dt_ctrl - 1e-12));
  std::vector<Vector6d> qr;
  std::vector<double> sr;
  std::vector<int> prims;
  qr.reserve(n_ref + 1);
  sr.reserve(n_ref + 1);
  prims.reserve(n_ref + 1);
  Vector6d qref = start;
  // The arc term of the servo model: the TCP deflection toward the centre on circle interiors (mm) per
  // reference sample, kept sparse (most programs have no circles).  It is here, not in servo.cpp,
  // because it needs the path's circles and the kinematics.
  const bool arc_term = opt.dynamics && profile_.servo_model == ServoModel::Deflection &&
                        (profile_.servo_arc_compliance_s2 > 0 || profile_.servo_arc_binormal_compliance_s2 != 0);
  std::vector<std::pair<long, Eigen::Vector3d>> arc_shift;
  for (long k = 0; k <= n_ref; ++k) {
    double s, v;
    law.evaluate(k * dt_ctrl, s, v);
    if (arc_term) {
      const PathSpan& sp = path.spans()[path.span_at(s)];
      const PathPiece& pc = path.pieces()[sp.piece];
      if (sp.kind == PathSpan::Kind::Interior && pc.kind == PlannedMove::Kind::Circle && pc.radius > 0) {
        const Eigen::Vector3d p = pc.position(sp.sigma0 + (s - sp.s0) - pc.sigma0);
        // Faded in and out over 10 mm (smoothstep) so that the corner paths join without a step.
        const double f = std::clamp(std::min(s - sp.s0, sp.s1 - s) / kArcFadeMm, 0.0, 1.0);
        const double v_log = v * profile_.log_clock_factor;  // mm/s of the log's clock
        // K v^2 / R, or with another exponent the same at 1000 mm/s: K (1000 mm/s)^2 (v / 1000 mm/s)^g / R.
        const double g = profile_.servo_arc_speed_exponent;
        const double v_pow = g == 2.0 ? v_log * v_log : 1e6 * std::pow(v_log / 1000.0, g);
        const double fade = f * f * (3.0 - 2.0 * f);
        const double mag = profile_.servo_arc_compliance_s2 * v_pow / pc.radius * fade;
        const Eigen::Vector3d inward = (pc.center - p) / pc.radius;
        Eigen::Vector3d shift = inward * mag;
        // Out of the plane: K_b v^2 / R along n x t (a v^2 law, measured from v300 to v1500).
        if (profile_.servo_arc_binormal_compliance_s2 != 0)
          shift += inward.cross(pc.tangent(sp.sigma0 + (s - sp.s0) - pc.sigma0).normalized()) *
                   (profile_.servo_arc_binormal_compliance_s2 * v_log * v_log / pc.radius * fade);
        if (fade > 0) arc_shift.push_back({k, shift});
      }
    }
    int prm = 0;
    qref = k == 0 ? start : law.reference(s, &prm);
    if (k == 0) law.reference(0.0, &prm);
    if (!qref.allFinite()) throw Error("controller: the reference joints became non-finite (internal error)");
    qr.push_back(qref);
    sr.push_back(s);
    prims.push_back(prm);
  }
  std::vector<Vector6d> qs = qr;
  if (opt.dynamics) {
    long offset = 0;
    // The inertia-rate term needs the wrist centre's squared distance from J1's axis per sample.
    std::vector<double> swing_r2;
    if (profile_.servo_model == ServoModel::Deflection && profile_.servo_swing_inertia_radius_mm > 0) {
      // The wrist centre sits on link 3; J1 keeps its distance from J1's own axis.
      const ZeroGeometry& g = robot_.zero_geometry();
      const Eigen::Vector3d wc0 = g.wrist_centre();
      swing_r2.reserve(qr.size());
      for (Vector6d q : qr) {
        q[0] = 0.0;
        swing_r2.push_back((kin_.link_point(q, 3, wc0) - g.point[0]).cross(g.axis[0]).squaredNorm());
      }
    }
    qs = track_reference(qr, sr, dt_ctrl, ServoResponse::of(profile_), opt.settle_position_tol_rad, offset, swing_r2);
    // Re-index the reference and primitive to the output grid (sample i = reference time i - offset).
    std::vector<Vector6d> qr2(qs.size());
    std::vector<int> pr2(qs.size());
    const long nr = static_cast<long>(qr.size());
    for (long i = 0; i < static_cast<long>(qs.size()); ++i) {
      const long k = std::clamp(i - offset, 0L, nr - 1);
      qr2[i] = qr[k];
      pr2[i] = prims[k];
    }
    // Arc term: the TCP shift mapped to the joints through the Jacobian at the tracked joints.
    for (const auto& [k, dx] : arc_shift) {
      const long i = k + offset;
      if (i < 0 || i >= static_cast<long>(qs.size())) continue;
      Pose T;
      Jacobian6d J;
      kin_.fk_jacobian(qs[i], T, J);
      Vector6d e = Vector6d::Zero();
      e.head<3>() = dx;
      const Vector6d dq = J.partialPivLu().solve(e);
      if (dq.allFinite()) qs[i] += dq;
    }
    // The logged timing along the deflected path: only a share of the deflection's along-path lead shows.
    if (profile_.servo_model == ServoModel::Deflection && profile_.servo_along_path_lead_share < 1.0) {
      std::vector<double> sigma, target;
      along_path_coordinates(kin_, qr, sr, qs, offset, profile_.servo_delay_s[1] / dt_ctrl,
                             profile_.servo_along_path_lead_share, sigma, target);
      qs = retime_along_path(qs, std::move(sigma), target);
    }
    qr.swap(qr2);
    prims.swap(pr2);
    res.reference_duration_s += offset * dt_log;
  }
  const long n = static_cast<long>(qs.size());
  res.t.resize(n);
  res.q.resize(n, 6);
  res.q_reference.resize(n, 6);
  res.primitive = prims;
  for (long k = 0; k < n; ++k) {
    res.t[k] = k * dt_log;
    if (!qs[k].allFinite()) throw Error("controller: the emulated joints became non-finite (internal error)");
    res.q.row(k) = qs[k].transpose();
    res.q_reference.row(k) = qr[k].transpose();
  }
  res.cycle_time_s = (n - 1) * dt_log;
  if (opt.tcp) {
    res.tcp_position.resize(n, 3);
    res.tcp_rotation.resize(n, 9);
    for (long k = 0; k < n; ++k) {
      const Pose T = kin_.fk(qs[k]);
      res.tcp_position.row(k) = T.translation().transpose();
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) res.tcp_rotation(k, 3 * r + c) = T.linear()(r, c);
    }
    res.tcp_speed_mm_s.assign(n, 0.0);
    for (long k = 0; k < n; ++k) {
      const long a = std::max(0L, k - 1), b = std::min(n - 1, k + 1);
      if (b > a) res.tcp_speed_mm_s[k] = (res.tcp_position.row(b) - res.tcp_position.row(a)).norm() / ((b - a) * dt_log);
    }
  }
  return res;
}

}  // namespace curvetrack::controller
