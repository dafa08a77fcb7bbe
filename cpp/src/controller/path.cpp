#include "curvetrack/controller/path.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <Eigen/Eigenvalues>

#include "curvetrack/error.hpp"

namespace curvetrack::controller {

namespace {

constexpr int kCartesianBlendNodes = 17;  // p' is cubic in u on lines: Simpson is exact
constexpr int kJointBlendNodes = 65;
constexpr double kWalkStepMm = 25.0;
// Newton's last step at the time law's nodes: 1e-4 rad leaves ~1.5e-5 mm and ~1e-8 rad, the size of
// the Hermite interpolation error between the nodes (a few mm apart) and far below the logs' 1e-4 mm.
constexpr double kNodeFinalStepRad = 1e-4;

std::string prim(int k) { return "primitive " + std::to_string(k); }

// Blend weight w(u) and its integral W1(u) (velocity-direction mixing of the corner path).
inline double weight(double a, double u) { return a * u + (1.0 - a) * u * u * (3.0 - 2.0 * u); }
inline double weight_integral(double a, double u) {
  return 0.5 * a * u * u + (1.0 - a) * (u * u * u - 0.5 * u * u * u * u);
}
inline double smoothstep(double u) { return u * u * (3.0 - 2.0 * u); }
inline double smoothstep_d(double u) { return 6.0 * u * (1.0 - u); }

Eigen::Vector3d log_rotation(const Eigen::Quaterniond& q) {
  const Eigen::AngleAxisd aa(q.normalized());
  double angle = aa.angle();
  Eigen::Vector3d axis = aa.axis();
  if (angle > M_PI) {
    angle = 2.0 * M_PI - angle;
    axis = -axis;
  }
  return axis * angle;
}

Eigen::Quaterniond exp_rotation(const Eigen::Vector3d& r) {
  const double a = r.norm();
  if (a < 1e-15) return Eigen::Quaterniond::Identity();
  return Eigen::Quaterniond(Eigen::AngleAxisd(a, r / a));
}

Eigen::Quaterniond slerp(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b, double f) {
  // a * exp(f log(a^-1 b)), along the shorter way.
  return a * exp_rotation(f * log_rotation(a.conjugate() * b));
}

Pose make_pose(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  Pose T = Pose::Identity();
  T.linear() = q.normalized().toRotationMatrix();
  T.translation() = p;
  return T;
}

}  // namespace

// ---- PathPiece ---------------------------------------------------------------------------------

Eigen::Vector3d PathPiece::position(double sigma) const {
  if (kind == PlannedMove::Kind::Circle) {
    const double phi = sigma / radius;
    return center + radius * (std::cos(phi) * ex + std::sin(phi) * ey);
  }
  if (kind == PlannedMove::Kind::Line) {
    if (length <= 0) return p0;
    return p0 + (p1 - p0) * (sigma / length);
  }
  return p0 + (p1 - p0) * (length > 0 ? sigma / length : 0.0);  // joint move: chord (unused for geometry)
}

Eigen::Vector3d PathPiece::tangent(double sigma) const {
  if (kind == PlannedMove::Kind::Circle) {
    const double phi = sigma / radius;
    return -std::sin(phi) * ex + std::cos(phi) * ey;
  }
  return dir;
}

Eigen::Quaterniond PathPiece::orientation(double sigma) const {
  const double f = length > 0 ? std::clamp(sigma / length, 0.0, 1.0) : 1.0;
  if (kind == PlannedMove::Kind::Circle && path_frame) {
    // PathFrame: R(f) = Rot(n, f phi) * slerp(R0, Rot(n, -phi) R1, f).
    const Eigen::Vector3d n = ex.cross(ey);
    const Eigen::Quaterniond turn(Eigen::AngleAxisd(f * angle, n));
    return turn * slerp(r0, path_frame_rel, f);
  }
  return r0 * exp_rotation(f * r01);
}

Vector6d PathPiece::joints(double sigma) const {
  const int n = static_cast<int>(joint_s.size());
  double lambda;
  if (n < 2 || length <= 0) {
    lambda = 0.0;
  } else if (sigma <= 0) {
    lambda = sigma / joint_s[1] / (n - 1);
  } else if (sigma >= length) {
    lambda = 1.0 + (sigma - length) / (length - joint_s[n - 2]) / (n - 1);
  } else {
    const auto it = std::upper_bound(joint_s.begin(), joint_s.end(), sigma);
    const int k = std::clamp(static_cast<int>(it - joint_s.begin()) - 1, 0, n - 2);
    const double f = (sigma - joint_s[k]) / std::max(joint_s[k + 1] - joint_s[k], 1e-300);
    lambda = (k + f) / (n - 1);
  }
  return q0 + (q1 - q0) * lambda;
}

// ---- Path --------------------------------------------------------------------------------------

double Path::solve_near(const Pose& target, Vector6d& q, int max_iterations, double final_step_rad) const {
  if (closed_form_ && closed_form_->track_near(target, q)) return 0.0;
  return kin_.solve_near(target, q, max_iterations, final_step_rad);
}

Path::Path(const PoeKinematics& kin, const ControllerProfile& profile, const Vector6d& start,
           const std::vector<PlannedMove>& moves, std::vector<EmulationWarning>& warnings,
           const InverseKinematics* closed_form)
    : kin_(kin), closed_form_(closed_form), profile_(profile), moves_(moves) {
  if (moves.empty()) throw InvalidInputError("controller: the program has no motion primitives");
  Pose prev_pose = kin.fk(start);
  Vector6d prev_q = start;
  std::vector<Vector6d> piece_q_start, piece_q_end;
  std::vector<int> piece_move;  // index into moves_
  double since_check_mm = 1e300;  // path length since the last singularity check
  Vector6d walk_rate = Vector6d::Zero();  // dq/ds of the last IK walk step (rad/mm)
  bool walk_rate_valid = false;

  // 1. Pieces.
  for (std::size_t mi = 0; mi < moves.size(); ++mi) {
    const PlannedMove& mv = moves[mi];
    PathPiece pc;
    pc.kind = mv.kind;
    pc.primitive = mv.primitive;
    pc.path_frame = profile.circle_path_frame;
    const Eigen::Quaterniond r_prev(prev_pose.linear());
    Eigen::Quaterniond r_tgt(mv.target.linear());
    if (r_prev.dot(r_tgt) < 0) r_tgt.coeffs() *= -1.0;
    pc.p0 = prev_pose.translation();
    pc.p1 = mv.target.translation();
    pc.r0 = r_prev;
    pc.r1 = r_tgt;
    pc.r01 = log_rotation(r_prev.conjugate() * r_tgt);
    if (mv.kind == PlannedMove::Kind::Joint) {
      pc.q0 = prev_q;
      pc.q1 = mv.target_joints;
      const double dq = (pc.q1 - pc.q0).cwiseAbs().maxCoeff();
      if (dq < 1e-9) {
        warnings.push_back({mv.primitive, "zero_length", prim(mv.primitive) + ": joint move to the current joints; skipped"});
        continue;
      }
      const int n = std::max(9, static_cast<int>(std::ceil(dq / 0.005)) + 1);
      pc.joint_s.assign(n, 0.0);
      Eigen::Vector3d last = kin.fk(pc.q0).translation();
      for (int k = 1; k < n; ++k) {
        const Eigen::Vector3d p = kin.fk(pc.q0 + (pc.q1 - pc.q0) * (double(k) / (n - 1))).translation();
        pc.joint_s[k] = pc.joint_s[k - 1] + (p - last).norm();
        last = p;
      }
      pc.length = pc.joint_s.back();
      if (pc.length < 1e-6) {
        // A pure wrist move hardly moves the TCP: measure it by the joint motion instead (1 rad ~ 1000 mm,
        // so that the joint speed caps govern its duration).
        for (int k = 0; k < n; ++k) pc.joint_s[k] = 1000.0 * dq * double(k) / (n - 1);
        pc.length = pc.joint_s.back();
      }
      pc.p1 = kin.fk(pc.q1).translation();
      piece_q_start.push_back(pc.q0);
      piece_q_end.push_back(pc.q1);
      walk_rate_valid = false;
      prev_q = pc.q1;
      prev_pose = kin.fk(pc.q1);
      pieces_.push_back(pc);
      piece_move.push_back(static_cast<int>(mi));
      continue;
    }
    if (mv.kind == PlannedMove::Kind::Circle) {
      const Eigen::Vector3d a = pc.p0, b = mv.via, c = pc.p1;
      const Eigen::Vector3d ab = b - a, ac = c - a;
      const Eigen::Vector3d n = ab.cross(ac);
      const double chord = ac.norm();
      if (chord < 1e-6 || ab.norm() < 1e-6 || (c - b).norm() < 1e-6)
        throw InvalidInputError(prim(mv.primitive) + ": MoveC whose circle point coincides with its start or target");
      if (n.norm() < 1e-6 * chord * std::max(chord, ab.norm())) {
        warnings.push_back({mv.primitive, "collinear_via",
                            prim(mv.primitive) + ": MoveC circle point on the chord; executed as a straight line"});
        pc.kind = PlannedMove::Kind::Line;
      } else {
        // Circumcentre of a, b, c.
        const Eigen::Vector3d nn = n.normalized();
        const Eigen::Vector3d cc =
            a + (ab.squaredNorm() * ac.cross(n) + ac.squaredNorm() * n.cross(ab)) / (2.0 * n.squaredNorm());
        pc.center = cc;
        pc.radius = (a - cc).norm();
        pc.ex = (a - cc) / pc.radius;
        pc.ey = nn.cross(pc.ex);
        const Eigen::Vector3d rc = c - cc;
        double phi = std::atan2(rc.dot(pc.ey), rc.dot(pc.ex));
        if (phi <= 0) phi += 2.0 * M_PI;
        pc.angle = phi;
        pc.length = pc.radius * phi;
        pc.path_frame_rel = Eigen::Quaterniond(Eigen::AngleAxisd(-phi, nn)) * r_tgt;
        if (r_prev.dot(pc.path_frame_rel) < 0) pc.path_frame_rel.coeffs() *= -1.0;
      }
    }
    if (pc.kind == PlannedMove::Kind::Line) pc.length = (pc.p1 - pc.p0).norm();
    if (pc.length > 0) pc.dir = (pc.p1 - pc.p0) / (pc.p1 - pc.p0).norm();
    if (pc.length < 1e-6) {
      const double ang = 2.0 * std::acos(std::min(1.0, std::abs(r_prev.dot(r_tgt))));
      if (ang > 1e-6)
        throw InvalidInputError(prim(mv.primitive) + ": a linear move that only reorients the tool (" +
                                std::to_string(ang * 180.0 / M_PI) +
                                " deg, zero path length) is not supported; use a joint move");
      warnings.push_back({mv.primitive, "zero_length", prim(mv.primitive) + ": zero-length move; skipped"});
      continue;
    }
    // Walk the IK along the piece to get its end joints (and check the configuration).
    pieces_.push_back(pc);
    PathPiece& p = pieces_.back();
    const int steps = std::max(1, static_cast<int>(std::ceil(p.length / kWalkStepMm)));
    Vector6d q = prev_q;
    piece_q_start.push_back(q);
    double worst_sv = 1e300;
    for (int k = 1; k <= steps; ++k) {
      const double sg = p.length * double(k) / steps;
      // Predict from the joint rate of the previous step (same direction of travel, usually): Newton
      // then needs one or two iterations instead of five to seven.
      const Vector6d q_before = q;
      if (walk_rate_valid && (walk_rate * (p.length / steps)).cwiseAbs().maxCoeff() < 0.05)
        q += walk_rate * (p.length / steps);
      const double err = solve_near(make_pose(p.position(sg), p.orientation(sg)), q, 12, kNodeFinalStepRad);
      walk_rate = (q - q_before) / (p.length / steps);
      walk_rate_valid = true;
      if (!(err < 1e-3) || !q.allFinite())
        throw UnreachableError(prim(mv.primitive) + ": the path leaves the reachable space (IK fails at " +
                               std::to_string(sg) + " mm of " + std::to_string(p.length) + " mm)");
      since_check_mm += p.length / steps;
      if (since_check_mm >= 100.0) {  // every 100 mm of path: enough for a warning
        since_check_mm = 0.0;
        Pose T;
        Jacobian6d J;
        kin.fk_jacobian(q, T, J);
        J.topRows<3>() /= 1000.0;
        // Smallest singular value from the eigenvalues of J^T J: a fraction of an SVD's cost, and exact
        // enough at the 1e-2 warning level (lambda_min / lambda_max ~ 1e-5, far above rounding).
        const Eigen::SelfAdjointEigenSolver<Jacobian6d> eig(J.transpose() * J, Eigen::EigenvaluesOnly);
        const double sv = std::sqrt(std::max(0.0, eig.eigenvalues()[0]));
        worst_sv = std::min(worst_sv, sv);
      }
    }
    if (worst_sv < 1e-2)
      warnings.push_back({mv.primitive, "near_singular",
                          prim(mv.primitive) + ": the path passes close to a singularity (scaled Jacobian singular value " +
                              std::to_string(worst_sv) + "); joint speed limits slow it down"});
    if (mv.has_target_joints) {
      int j = 0;
      const double d = (q - mv.target_joints).cwiseAbs().maxCoeff(&j);
      if (d > 1e-3) {
        std::ostringstream os;
        os << prim(mv.primitive) << ": the joints reached along the path differ from the target's joints by " << d
           << " rad at joint " << j + 1 << " (a configuration change inside the move); the controller would stop here";
        warnings.push_back({mv.primitive, "configuration", os.str()});
      }
    }
    piece_q_end.push_back(q);
    prev_q = q;
    prev_pose = make_pose(p.p1, p.r1);
    piece_move.push_back(static_cast<int>(mi));
  }
  if (pieces_.empty()) throw InvalidInputError("controller: every primitive of the program has zero length");

  // Global nominal parameter.
  double sig = 0.0;
  for (PathPiece& p : pieces_) {
    p.sigma0 = sig;
    sig += p.length;
  }

  // 2. Corners.
  const int np = static_cast<int>(pieces_.size());
  std::vector<double> d_in(np, 0.0), d_out(np, 0.0);  // blend extent at the end / start of each piece
  std::vector<bool> blended(np, false);
  std::vector<std::pair<double, double>> junction_caps;  // (global sigma, speed cap)
  const double a_w = profile.blend_linear_weight;
  const double frac = profile.zone_segment_fraction;
  for (int i = 0; i + 1 < np; ++i) {
    const PlannedMove& mv = moves_[piece_move[i]];
    const MoveSemantics& sem = mv.semantics;
    const double sigma_w = pieces_[i].sigma0 + pieces_[i].length;
    if (sem.stop) {
      const double vpass = std::max(profile.fine_pass_speed_min_mm_s, profile.fine_pass_speed_fraction * sem.tcp_speed_mm_s);
      junction_caps.push_back({sigma_w, vpass});
      continue;
    }
    const double L0 = pieces_[i].length - d_out[i], L1 = pieces_[i + 1].length;
    const double z = std::min({sem.zone_mm, frac * pieces_[i].length, frac * L1});
    if (z < 1e-6) {
      // An unblended corner (e.g. FANUC CNT0 or a zero zone): passed slowly unless it is straight.
      const Eigen::Vector3d t0 = pieces_[i].cartesian() ? pieces_[i].tangent(pieces_[i].length) : Eigen::Vector3d::Zero();
      const Eigen::Vector3d t1 = pieces_[i + 1].cartesian() ? pieces_[i + 1].tangent(0.0) : Eigen::Vector3d::Zero();
      if (t0.dot(t1) < std::cos(1e-3)) {
        const double vcap = std::max({profile.fine_pass_speed_min_mm_s, sem.corner_speed_floor * sem.tcp_speed_mm_s});
        junction_caps.push_back({sigma_w, vcap});
      }
      continue;
    }
    d_in[i] = std::min(profile.blend_start_factor * z, 0.999 * L0);
    d_out[i + 1] = std::min(profile.blend_start_factor * z, 0.999 * L1 * std::min(1.0, 2.0 * frac));
    blended[i] = true;
    if (pieces_[i].cartesian() && pieces_[i + 1].cartesian()) {
      // Orientation zone, independent of the position zone.
      const PathPiece& a = pieces_[i];
      const PathPiece& b = pieces_[i + 1];
      const Eigen::Quaterniond rw = a.orientation(a.length);
      const double da = std::min(1.0, 0.1 * a.length), db = std::min(1.0, 0.1 * b.length);
      Eigen::Vector3d g_in = -log_rotation(rw.conjugate() * a.orientation(a.length - da)) / da;
      Eigen::Vector3d g_out = log_rotation(rw.conjugate() * b.orientation(db)) / db;
      double zo = std::min({sem.zone_ori_mm, frac * a.length, frac * b.length});
      if (std::isfinite(sem.zone_ori_rad)) {
        if (g_in.norm() > 1e-12) zo = std::min(zo, sem.zone_ori_rad / g_in.norm());
        if (g_out.norm() > 1e-12) zo = std::min(zo, sem.zone_ori_rad / g_out.norm());
      }
      if (zo > 1e-6 && (g_in - g_out).norm() > 1e-12) {
        OrientationBlend ob;
        ob.sigma_w = sigma_w;
        // Clipped so that neighbouring orientation windows never overlap.
        ob.half_width = std::min({profile.blend_start_factor * zo, 0.5 * a.length, 0.5 * b.length});
        ob.r_w = rw;
        ob.g_in = g_in;
        ob.g_out = g_out;
        ori_blends_.push_back(ob);
      }
    }
  }

  // 3. Spans.
  double s = 0.0;
  for (int i = 0; i < np; ++i) {
    const PathPiece& p = pieces_[i];
    const double a = d_out[i], b = p.length - d_in[i];
    if (b > a) {
      PathSpan sp;
      sp.kind = PathSpan::Kind::Interior;
      sp.piece = i;
      sp.sigma0 = p.sigma0 + a;
      sp.sigma1 = p.sigma0 + b;
      sp.s0 = s;
      if (p.cartesian()) {
        s += b - a;
      } else {
        // Arc length of the joint move between a and b equals b - a by construction of joint_s.
        s += b - a;
      }
      sp.s1 = s;
      spans_.push_back(sp);
    }
    for (const auto& jc : junction_caps)
      if (std::abs(jc.first - (p.sigma0 + p.length)) < 1e-9 && i + 1 < np) point_caps_.push_back({s, jc.second});
    if (i + 1 < np && blended[i]) {
      const PathPiece& q = pieces_[i + 1];
      const double din = d_in[i], dout = d_out[i + 1];
      PathSpan sp;
      sp.piece = i;
      sp.sigma0 = p.sigma0 + p.length - din;
      sp.sigma1 = q.sigma0 + dout;
      sp.s0 = s;
      if (p.cartesian() && q.cartesian()) {
        sp.kind = PathSpan::Kind::CartesianBlend;
        const int n = kCartesianBlendNodes;
        auto vel = [&](double u) -> Eigen::Vector3d {
          const double w = weight(a_w, u);
          return 2.0 * din * (1.0 - w) * p.tangent(p.length - din + 2.0 * din * u) +
                 2.0 * dout * w * q.tangent(-dout + 2.0 * dout * u);
        };
        sp.node_p.resize(n);
        sp.node_dp.resize(n);
        Eigen::Vector3d pos = p.position(p.length - din);
        const double h = 1.0 / (n - 1);
        // Velocity at the nodes and at the midpoints between them (Simpson's rule on each interval).
        std::vector<Eigen::Vector3d> v_mid(n);
        for (int k = 0; k < n; ++k) {
          sp.node_dp[k] = vel(k * h);
          if (k > 0) {
            v_mid[k] = vel((k - 0.5) * h);
            pos += h / 6.0 * (sp.node_dp[k - 1] + 4.0 * v_mid[k] + sp.node_dp[k]);
          }
          sp.node_p[k] = pos;
        }
        const Eigen::Vector3d err = q.position(dout) - sp.node_p[n - 1];
        for (int k = 0; k < n; ++k) {
          const double u = k * h;
          sp.node_p[k] += err * smoothstep(u);
          sp.node_dp[k] += err * smoothstep_d(u);
        }
        sp.node_s.assign(n, 0.0);
        for (int k = 1; k < n; ++k) {
          const double um = (k - 0.5) * h;
          const double vm = (v_mid[k] + err * smoothstep_d(um)).norm();
          sp.node_s[k] = sp.node_s[k - 1] + h / 6.0 * (sp.node_dp[k - 1].norm() + 4.0 * vm + sp.node_dp[k].norm());
        }
      } else {
        sp.kind = PathSpan::Kind::JointBlend;
        const int n = kJointBlendNodes;
        const double h = 1.0 / (n - 1);
        // Joint positions of the two moves, extended into the corner.
        auto joint_track = [&](const PathPiece& pc, const Vector6d& q_seed, double sg_from, double sg_to) {
          std::vector<Vector6d> out(n);
          Vector6d qq = q_seed;
          if (pc.cartesian()) {
            // Walk from the seed's parameter to sg_from, then along the nodes.
            for (int k = 0; k < n; ++k) {
              const double sg = sg_from + (sg_to - sg_from) * k * h;
              const double err = solve_near(make_pose(pc.position(sg), pc.orientation(sg)), qq, 12);
              if (!(err < 1e-3))
                throw UnreachableError(prim(pc.primitive) + ": corner path leaves the reachable space");
              out[k] = qq;
            }
          } else {
            for (int k = 0; k < n; ++k) out[k] = pc.joints(sg_from + (sg_to - sg_from) * k * h);
          }
          return out;
        };
        Vector6d seed_in = piece_q_end[i];
        if (p.cartesian()) {
          // Walk back from the end joints to the blend start.
          const int st = std::max(1, static_cast<int>(std::ceil(din / kWalkStepMm)));
          for (int k = 1; k <= st; ++k) {
            const double sg = p.length - din * double(k) / st;
            solve_near(make_pose(p.position(sg), p.orientation(sg)), seed_in, 12);
          }
        }
        Vector6d seed_out = piece_q_start[i + 1];
        if (q.cartesian()) {
          const int st = std::max(1, static_cast<int>(std::ceil(dout / kWalkStepMm)));
          for (int k = 1; k <= st; ++k) {
            const double sg = -dout * double(k) / st;
            solve_near(make_pose(q.position(sg), q.orientation(sg)), seed_out, 12);
          }
        }
        const auto qin = joint_track(p, seed_in, p.length - din, p.length + din);
        const auto qout = joint_track(q, seed_out, -dout, dout);
        std::vector<Vector6d> dqin(n), dqout(n);
        for (int k = 0; k < n; ++k) {
          const int k0 = std::max(0, k - 1), k1 = std::min(n - 1, k + 1);
          dqin[k] = (qin[k1] - qin[k0]) / ((k1 - k0) * h);
          dqout[k] = (qout[k1] - qout[k0]) / ((k1 - k0) * h);
        }
        sp.node_q.resize(n);
        sp.node_dq.resize(n);
        Vector6d acc = qin[0];
        for (int k = 0; k < n; ++k) {
          const double w = weight(a_w, k * h);
          sp.node_dq[k] = (1.0 - w) * dqin[k] + w * dqout[k];
          if (k > 0) acc += 0.5 * h * (sp.node_dq[k - 1] + sp.node_dq[k]);
          sp.node_q[k] = acc;
        }
        const Vector6d err = qout[n - 1] - sp.node_q[n - 1];
        for (int k = 0; k < n; ++k) {
          sp.node_q[k] += err * smoothstep(k * h);
          sp.node_dq[k] += err * smoothstep_d(k * h);
        }
        sp.node_s.assign(n, 0.0);
        Eigen::Vector3d last = kin.fk(sp.node_q[0]).translation();
        for (int k = 1; k < n; ++k) {
          const Eigen::Vector3d pk = kin.fk(sp.node_q[k]).translation();
          sp.node_s[k] = sp.node_s[k - 1] + std::max((pk - last).norm(), 1e-9);
          last = pk;
        }
      }
      s += sp.node_s.back();
      sp.s1 = s;
      if (profile.corner_min_time_s > 0)
        corner_caps_.push_back({0.5 * (sp.s0 + sp.s1), (sp.s1 - sp.s0) / profile.corner_min_time_s});
      if (profile.orientation_turn_rate_deg_s > 0 && sp.kind == PathSpan::Kind::CartesianBlend) {
        // The junction's orientation window, if its rotation rate jumps there (windows sorted by sigma_w).
        const double sigma_w = p.sigma0 + p.length;
        const auto ob = std::lower_bound(ori_blends_.begin(), ori_blends_.end(), sigma_w - 1e-9,
                                         [](const OrientationBlend& b, double v) { return b.sigma_w < v; });
        if (ob != ori_blends_.end() && std::abs(ob->sigma_w - sigma_w) < 1e-9) {
          const double dk = (ob->g_out - ob->g_in).norm();  // rad/mm
          const double rate = (profile.orientation_turn_rate_deg_s + profile.orientation_turn_rate_per_mm_deg_s * ob->half_width) *
                              M_PI / 180.0;  // rad/s
          if (dk > 1e-12) corner_caps_.push_back({0.5 * (sp.s0 + sp.s1), rate / dk});
        }
      }
      if (profile.corner_turn_speed_mm_s > 0 && sp.kind == PathSpan::Kind::CartesianBlend) {
        // The kink at the waypoint, not the corner path's end tangents: two arcs meeting tangentially
        // (the recorded movec_smooth at 2.5 m/s) are not slowed, however much they curve in the zone.
        const double turn = (q.tangent(0.0) - p.tangent(p.length)).norm();  // 2 sin(theta / 2)
        if (turn > 1e-9) {
          const double budget = profile.corner_turn_speed_mm_s *
                                std::pow((sp.s1 - sp.s0) / 10.0, profile.corner_turn_exponent);
          corner_caps_.push_back({0.5 * (sp.s0 + sp.s1), budget / std::pow(turn, profile.corner_turn_angle_exponent)});
        }
      }
      spans_.push_back(sp);
    }
  }
  length_ = s;
  point_caps_.push_back({s, 0.0});
  std::sort(point_caps_.begin(), point_caps_.end());
}

int Path::span_at(double s) const {
  const int n = static_cast<int>(spans_.size());
  int c = std::clamp(cursor_, 0, n - 1);
  while (c + 1 < n && s >= spans_[c].s1) ++c;
  while (c > 0 && s < spans_[c].s0) --c;
  cursor_ = c;
  return c;
}

int Path::piece_at_sigma(double sigma, int hint) const {
  const int n = static_cast<int>(pieces_.size());
  int i = std::clamp(hint, 0, n - 1);
  while (i + 1 < n && sigma >= pieces_[i].sigma0 + pieces_[i].length) ++i;
  while (i > 0 && sigma < pieces_[i].sigma0) --i;
  return i;
}

Eigen::Quaterniond Path::orientation_at_sigma(double sigma, int piece) const {
  const double a = profile_.blend_linear_weight;
  // Windows are sorted by sigma_w and never overlap: check the two around sigma.
  const auto it = std::lower_bound(ori_blends_.begin(), ori_blends_.end(), sigma,
                                   [](const OrientationBlend& b, double v) { return b.sigma_w < v; });
  for (auto jt = (it == ori_blends_.begin() ? it : it - 1); jt != ori_blends_.end() && jt <= it; ++jt) {
    const OrientationBlend& ob = *jt;
    if (std::abs(sigma - ob.sigma_w) < ob.half_width) {
      const double h = ob.half_width;
      const double u = (sigma - (ob.sigma_w - h)) / (2.0 * h);
      const double W = weight_integral(a, u);
      const Eigen::Vector3d r = h * ((2.0 * u - 1.0 - 2.0 * W) * ob.g_in + 2.0 * W * ob.g_out);
      return ob.r_w * exp_rotation(r);
    }
  }
  const int i = piece_at_sigma(sigma, piece);
  return pieces_[i].orientation(sigma - pieces_[i].sigma0);
}

PathSample Path::evaluate(double s, Vector6d& q) const {
  s = std::clamp(s, 0.0, length_);
  const PathSpan& sp = spans_[span_at(s)];
  const PathPiece& pc = pieces_[sp.piece];
  PathSample out;
  out.primitive = pc.primitive;
  if (sp.kind == PathSpan::Kind::Interior) {
    const double sigma = sp.sigma0 + (s - sp.s0);
    if (pc.cartesian()) {
      const Pose T = make_pose(pc.position(sigma - pc.sigma0), orientation_at_sigma(sigma, sp.piece));
      const double err = solve_near(T, q, 8, kNodeFinalStepRad);
      if (!(err < 1e-3))
        throw UnreachableError(prim(pc.primitive) + ": IK fails along the path at s = " + std::to_string(s) + " mm");
      out.position = T.translation();
      out.rotation = T.linear();
    } else {
      q = pc.joints(sigma - pc.sigma0);
      const Pose T = kin_.fk(q);
      out.position = T.translation();
      out.rotation = T.linear();
    }
    out.q = q;
    return out;
  }
  // Blend: locate u by the node arc lengths, Hermite-interpolate.
  const double ls = s - sp.s0;
  const int n = static_cast<int>(sp.node_s.size());
  const auto it = std::upper_bound(sp.node_s.begin(), sp.node_s.end(), ls);
  const int k = std::clamp(static_cast<int>(it - sp.node_s.begin()) - 1, 0, n - 2);
  const double h = 1.0 / (n - 1);
  const double f = std::clamp((ls - sp.node_s[k]) / std::max(sp.node_s[k + 1] - sp.node_s[k], 1e-300), 0.0, 1.0);
  const double u = (k + f) * h;
  const double h00 = 2 * f * f * f - 3 * f * f + 1, h10 = f * f * f - 2 * f * f + f, h01 = -2 * f * f * f + 3 * f * f,
               h11 = f * f * f - f * f;
  if (u >= 0.5) out.primitive = pieces_[sp.piece + 1].primitive;
  if (sp.kind == PathSpan::Kind::CartesianBlend) {
    const Eigen::Vector3d p = h00 * sp.node_p[k] + h10 * h * sp.node_dp[k] + h01 * sp.node_p[k + 1] + h11 * h * sp.node_dp[k + 1];
    const double sigma = sp.sigma0 + u * (sp.sigma1 - sp.sigma0);
    const Pose T = make_pose(p, orientation_at_sigma(sigma, sp.piece));
    const double err = solve_near(T, q, 8, kNodeFinalStepRad);
    if (!(err < 1e-3))
      throw UnreachableError(prim(pc.primitive) + ": IK fails in the corner path at s = " + std::to_string(s) + " mm");
    out.position = T.translation();
    out.rotation = T.linear();
  } else {
    q = h00 * sp.node_q[k] + h10 * h * sp.node_dq[k] + h01 * sp.node_q[k + 1] + h11 * h * sp.node_dq[k + 1];
    const Pose T = kin_.fk(q);
    out.position = T.translation();
    out.rotation = T.linear();
  }
  out.q = q;
  return out;
}

}  // namespace curvetrack::controller
