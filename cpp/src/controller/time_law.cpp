#include "curvetrack/controller/time_law.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "curvetrack/error.hpp"

namespace curvetrack::controller {

namespace {
constexpr double kNodeSpacingMm = 4.0;
constexpr double kMinBlendNodes = 4;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kMinSpeedMmS = 1e-2;  // below this the path is treated as blocked (singular)
// Ramps by speed change: small changes (ripples along a limit curve, shallow dips) are planned as a
// change of at least this fraction of the ramp's top speed.  The logs show changes of 40-100 %; the
// law T(dv) would give a vanishing acceleration for dv -> 0 and the planning iteration would not settle.
constexpr double kMinPlannedChange = 0.5;
// The dip-ramp floor plans a change of at least this fraction of the top speed (ripples along a limit
// curve keep a finite acceleration).
constexpr double kMinDipChange = 0.1;
// Planning passes with ramp accelerations updated from the previous pass's ramps.  The update is a
// contraction for an isolated peak (16 -> 793 -> 701 -> 674 -> 667 mm/s between the fine points of a
// v1000 program; fixed point 665), but on dense corner sequences a ramp can switch between two shapes
// from one pass to the next, so the number of passes is fixed (deterministic, bounded cost).
constexpr int kRampPasses = 2;
}  // namespace

double ramp_duration(const ControllerProfile& p, double v_mm_s, bool braking) {
  const double T = p.ramp_time_s + p.ramp_time_per_speed_s * (v_mm_s / 1000.0);
  return braking ? T * p.brake_time_factor : T;
}

TimeLaw::TimeLaw(const Path& path, const RobotModel& robot, const ControllerProfile& profile, const Vector6d& start,
                 std::vector<EmulationWarning>& warnings) {
  // 1. Nodes.
  for (const PathSpan& sp : path.spans()) {
    const double len = sp.s1 - sp.s0;
    int n = std::max(1, static_cast<int>(std::ceil(len / kNodeSpacingMm)));
    if (sp.kind != PathSpan::Kind::Interior) n = std::max(n, static_cast<int>(kMinBlendNodes));
    if (s_.empty()) s_.push_back(sp.s0);
    for (int k = 1; k <= n; ++k) s_.push_back(sp.s0 + len * double(k) / n);
  }
  const int N = static_cast<int>(s_.size());
  std::vector<Vector6d>& q = q_;
  q.resize(N);
  std::vector<int>& prim = prim_;
  prim.resize(N);
  std::vector<Eigen::Vector3d> p(N);
  std::vector<Eigen::Matrix3d> R(N);
  Vector6d qq = start;
  for (int i = 0; i < N; ++i) {
    // Linear predictor from the last two nodes: the Newton iterations then start O(h^2) away.
    if (i >= 3 && s_[i - 1] > s_[i - 2] && s_[i - 2] > s_[i - 3]) {
      // Quadratic (Lagrange) predictor: the first Newton step is then ~h^3 small and usually final.
      const double x = s_[i], x0 = s_[i - 3], x1 = s_[i - 2], x2 = s_[i - 1];
      const double l0 = (x - x1) * (x - x2) / ((x0 - x1) * (x0 - x2)), l1 = (x - x0) * (x - x2) / ((x1 - x0) * (x1 - x2)),
                   l2 = (x - x0) * (x - x1) / ((x2 - x0) * (x2 - x1));
      qq = l0 * q[i - 3] + l1 * q[i - 2] + l2 * q[i - 1];
    } else if (i >= 2) {
      qq = q[i - 1] + (q[i - 1] - q[i - 2]) * ((s_[i] - s_[i - 1]) / std::max(s_[i - 1] - s_[i - 2], 1e-12));
    }
    const PathSample smp = path.evaluate(s_[i], qq);
    q[i] = smp.q;
    qq = smp.q;
    prim[i] = smp.primitive;
    p[i] = smp.position;
    R[i] = smp.rotation;
    if (!robot.within_limits(q[i], 1e-9)) {
      int j = 0;
      robot.distance_to_limits(q[i], &j);
      std::ostringstream os;
      os << "primitive " << smp.primitive << ": the path leaves the joint limits (joint " << j + 1 << " at "
         << q[i][j] << " rad, " << s_[i] << " mm along the path)";
      throw InvalidInputError(os.str());
    }
  }
  // The node at (or just after) arc length s.
  auto node_at = [&](double s) {
    const auto it = std::lower_bound(s_.begin(), s_.end(), s - 1e-9);
    return std::clamp(static_cast<int>(it - s_.begin()), 0, N - 1);
  };
  // Kinks of the joint path (fine points, unblended corners): one-sided derivatives there.
  std::vector<char> kink(N, 0);
  for (const auto& cap : path.point_caps()) kink[node_at(cap.first)] = 1;
  dq_left_.assign(N, Vector6d::Zero());
  dq_right_.assign(N, Vector6d::Zero());
  // Second-order one-sided derivative at node i from nodes i, i+d, i+2d (d = +-1).
  auto one_sided = [&](int i, int d) -> Vector6d {
    const int i1 = i + d, i2 = i + 2 * d;
    const double h1 = s_[i1] - s_[i], h2 = s_[i2] - s_[i1];
    if (std::abs(h1) <= 0 || std::abs(h2) <= 0) return (q[i1] - q[i]) / (h1 != 0 ? h1 : 1.0);
    return -(2 * h1 + h2) / (h1 * (h1 + h2)) * q[i] + (h1 + h2) / (h1 * h2) * q[i1] - h1 / (h2 * (h1 + h2)) * q[i2];
  };
  auto segment_ok = [&](int a, int b) {  // nodes a..b (a < b) without a kink strictly inside
    for (int k = a + 1; k < b; ++k)
      if (kink[k]) return false;
    return s_[b] > s_[a];
  };
  for (int i = 0; i < N; ++i) {
    const bool has_l = i > 0 && s_[i] > s_[i - 1], has_r = i + 1 < N && s_[i + 1] > s_[i];
    const Vector6d gl = has_l ? Vector6d((q[i] - q[i - 1]) / (s_[i] - s_[i - 1])) : Vector6d::Zero();
    const Vector6d gr = has_r ? Vector6d((q[i + 1] - q[i]) / (s_[i + 1] - s_[i])) : Vector6d::Zero();
    if (has_l && has_r && !kink[i]) {
      // Three-point derivative on a non-uniform grid.
      const double hl = s_[i] - s_[i - 1], hr = s_[i + 1] - s_[i];
      const Vector6d d = (gl * hr + gr * hl) / (hl + hr);
      dq_left_[i] = dq_right_[i] = d;
    } else {
      const bool l2 = i >= 2 && has_l && segment_ok(i - 2, i), r2 = i + 2 < N && has_r && segment_ok(i, i + 2);
      const Vector6d dl = l2 ? one_sided(i, -1) : gl, dr = r2 ? one_sided(i, +1) : gr;
      dq_left_[i] = has_l ? dl : dr;
      dq_right_[i] = has_r ? dr : dl;
    }
  }

  // Programmed speed per node (of the primitive the node belongs to) and the per-move semantics.
  std::vector<const MoveSemantics*> sem(N);
  {
    const std::vector<PlannedMove>& mv = path.moves();
    std::size_t m = 0;
    for (int i = 0; i < N; ++i) {
      // Node primitives are non-decreasing along the path, like the moves.
      while (m + 1 < mv.size() && mv[m].primitive < prim[i]) ++m;
      sem[i] = &mv[m].semantics;
    }
  }

  // 2. Speed limits.
  vlim_.assign(N, kInf);
  std::vector<Vector6d> d1(N), d2(N);  // dq/ds, d2q/ds2
  for (int i = 0; i < N; ++i) {
    const int a = std::max(0, i - 1), b = std::min(N - 1, i + 1);
    const double h = s_[b] - s_[a];
    d1[i] = h > 0 ? Vector6d((q[b] - q[a]) / h) : Vector6d::Zero();
    if (i > 0 && i + 1 < N) {
      const double h0 = s_[i] - s_[i - 1], h1 = s_[i + 1] - s_[i];
      d2[i] = 2.0 * ((q[i + 1] - q[i]) / h1 - (q[i] - q[i - 1]) / h0) / (h0 + h1);
    } else {
      d2[i].setZero();
    }
  }
  const Vector6d qd_max = robot.limits().velocity * profile.joint_velocity_scale;
  std::vector<Vector6d> alpha_n(N);
  for (int i = 0; i < N; ++i) alpha_n[i] = robot.acceleration_limits().at(q[i]) * profile.joint_acceleration_scale;
  for (int i = 0; i < N; ++i) {
    double v = sem[i]->tcp_speed_mm_s;
    const Vector6d& alpha = alpha_n[i];
    for (int j = 0; j < 6; ++j) {
      const double g = std::abs(d1[i][j]);
      if (g > 1e-12) v = std::min(v, std::min(qd_max[j], sem[i]->joint_speed_rad_s) / g);
      const double c = std::abs(d2[i][j]);
      if (c > 1e-12 && alpha[j] > 0) v = std::min(v, std::sqrt(alpha[j] / c));
    }
    vlim_[i] = v;
  }
  // Reorientation speed and curvature of the TCP path.
  {
    for (int i = 1; i + 1 < N; ++i) {
      const Eigen::Vector3d a = p[i] - p[i - 1], b = p[i + 1] - p[i], c = p[i + 1] - p[i - 1];
      const double den = a.norm() * b.norm() * c.norm();
      if (den > 1e-12) {
        const double kappa = 2.0 * a.cross(b).norm() / den;
        if (kappa > 1e-9) vlim_[i] = std::min(vlim_[i], std::sqrt(profile.max_normal_acceleration_mm_s2 / kappa));
      }
      if (std::isfinite(sem[i]->ori_speed_rad_s)) {
        const double ds = s_[i + 1] - s_[i - 1];
        const double ang = Eigen::AngleAxisd(Eigen::Matrix3d(R[i - 1].transpose() * R[i + 1])).angle();
        if (ds > 0 && ang > 1e-12) vlim_[i] = std::min(vlim_[i], sem[i]->ori_speed_rad_s * ds / ang);
      }
    }
  }
  // Point caps: stops, fine points passed, unblended corners.
  std::vector<char> planned_stop(N, 0);
  for (const auto& cap : path.point_caps()) {
    const int i = node_at(cap.first);
    vlim_[i] = std::min(vlim_[i], cap.second);
    if (cap.second == 0.0) planned_stop[i] = 1;
  }
  // The shortest corner time: in the middle of each corner path.
  for (const auto& cap : path.corner_caps()) {
    double& v = vlim_[node_at(cap.first)];
    v = std::min(v, cap.second);
  }
  vlim_[0] = 0.0;
  vlim_[N - 1] = 0.0;
  for (int i = 1; i + 1 < N; ++i) {
    if (!planned_stop[i] && !(vlim_[i] >= kMinSpeedMmS)) {
      std::ostringstream os;
      os << "primitive " << prim[i] << ": the speed along the path would drop to " << vlim_[i] << " mm/s at "
         << s_[i] << " mm (a singularity or a joint speed limit blocks the path)";
      throw UnreachableError(os.str());
    }
  }

  // 3. Ramp accelerations per node, from the programmed speed of the node's move: a ramp 0 -> v_prog
  // takes T(v_prog), and the mean acceleration is capped (vmax: the ramp lasts v_reached / cap).
  // With ramp_joint_acceleration_scale, a sin^2 ramp's mean acceleration keeps its peak (pi/2 x the
  // mean) of every joint's path-acceleration part |q'_j| a within the scaled limits.
  std::vector<double> ramp_acc_cap(N, kInf);
  if (profile.ramp_joint_acceleration_scale > 0) {
    const double k = 2.0 / M_PI * profile.ramp_joint_acceleration_scale / profile.joint_acceleration_scale;
    for (int i = 0; i < N; ++i)
      for (int j = 0; j < 6; ++j)
        if (std::abs(d1[i][j]) >= 1e-12 && alpha_n[i][j] > 0)
          ramp_acc_cap[i] = std::min(ramp_acc_cap[i], k * alpha_n[i][j] / std::abs(d1[i][j]));
  }
  std::vector<double> acc(N), dec(N);
  for (int i = 0; i < N; ++i) {
    const double v = std::max(sem[i]->tcp_speed_mm_s, 1e-3);
    acc[i] = std::min({v / ramp_duration(profile, v, false), profile.max_mean_acceleration_mm_s2, ramp_acc_cap[i]});
    dec[i] = std::min({v / ramp_duration(profile, v, true), profile.max_mean_acceleration_mm_s2 / profile.brake_time_factor,
                       ramp_acc_cap[i]});
  }

  // Joint acceleration bounds on the path acceleration a at speed^2 v2 (|q'' v2 + q' a| <= alpha):
  // a in -(q''/q') v2 -+ alpha / |q'|, with both ratios per node and joint computed once (the passes
  // below ask at every node several times).  Joints with q' ~ 0 do not bound a.
  std::vector<Vector6d> acc_centre(N), acc_half(N);
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < 6; ++j) {
      const double c1 = d1[i][j];
      const bool bounds = std::abs(c1) >= 1e-12;
      acc_centre[i][j] = bounds ? -d2[i][j] / c1 : 0.0;
      acc_half[i][j] = bounds ? alpha_n[i][j] / std::abs(c1) : kInf;
    }
  auto joint_acc_bounds = [&](int i, double speed2, double& lo, double& hi) {
    const Vector6d c = acc_centre[i] * speed2;
    lo = (c - acc_half[i]).maxCoeff();
    hi = (c + acc_half[i]).minCoeff();
  };

  // 4. Forward / backward passes in v^2, then cells (constant acceleration, split where a ramp ends or
  // starts inside a cell).  With ramp_by_speed_change the ramp of a speed change dv lasts T(dv), so
  // the accelerations depend on the ramps' own end speeds: iterate passes and ramp accelerations to
  // the fixed point (a contraction: a few passes).
  struct Cell {
    double s0, s1, v0, v1;
    int cls;  // +1 acceleration ramp, -1 braking ramp, 0 other
    double ramp;
  };
  std::vector<Cell> cells;
  std::vector<int> cell_node;  // node whose acc/dec each cell used
  // A ramp run: consecutive ramp cells [c, e) of one sign, from v_a to v_b.  v_t is the speed the ramp
  // was planned toward: v_b for a complete ramp; above v_b for an acceleration cut short by the next
  // braking (a peak between two slow points), whose braking then mirrors it (profile.ramp_truncation).
  struct Run {
    int c, e, cls;
    double va, vb, vt;
  };
  auto find_runs = [&]() {
    std::vector<Run> runs;
    const int nc = static_cast<int>(cells.size());
    for (int c = 0; c < nc;) {
      if (cells[c].cls == 0) {
        ++c;
        continue;
      }
      int e = c + 1;
      while (e < nc && cells[e].cls == cells[c].cls) ++e;
      Run r{c, e, cells[c].cls, cells[c].v0, cells[e - 1].v1, 0.0};
      r.vt = r.cls > 0 ? r.vb : r.va;
      if (profile.ramp_truncation) {
        if (r.cls > 0 && e < nc && cells[e].cls < 0) {
          // Heading for the programmed speed where the path allows it there (not where the robot's
          // limits set the speed, e.g. vmax programs); a peak that reaches it is a complete ramp.
          const int ip = cell_node[e - 1];
          const double vl = std::max(vlim_[ip], vlim_[std::min(ip + 1, N - 1)]);
          const double v_prog = sem[ip]->tcp_speed_mm_s;
          if (vl >= 0.999 * v_prog && r.vb < 0.95 * v_prog) r.vt = v_prog;
        } else if (r.cls < 0 && !runs.empty() && runs.back().cls > 0 && runs.back().e == c) {
          r.vt = std::max(r.va, runs.back().vt);
        }
      }
      runs.push_back(r);
      c = e;
    }
    return runs;
  };
  v_.assign(N, 0.0);
  std::vector<double> v2(N);
  std::vector<char> cap_f(N, 0), cap_b(N, 0);
  const bool iterate = profile.ramp_by_speed_change || profile.brake_only_to_stop || profile.ramp_truncation;
  const double rel = 1e-6;
  for (int iter = 0;; ++iter) {
    std::fill(cap_f.begin(), cap_f.end(), 0);
    std::fill(cap_b.begin(), cap_b.end(), 0);
    for (int i = 0; i < N; ++i) v2[i] = vlim_[i] * vlim_[i];
    v2[0] = 0.0;
    for (int i = 0; i + 1 < N; ++i) {
      double lo, hi;
      joint_acc_bounds(i, v2[i], lo, hi);
      const double a = std::max(0.0, std::min(acc[i], hi));
      const double reach = v2[i] + 2.0 * a * (s_[i + 1] - s_[i]);
      if (reach > v2[i + 1]) {
        cap_f[i + 1] = a == acc[i];
      } else {
        v2[i + 1] = reach;
      }
    }
    for (int i = N - 1; i > 0; --i) {
      double lo, hi;
      joint_acc_bounds(i, v2[i], lo, hi);
      const double a = std::max(0.0, std::min(dec[i - 1], -lo));
      const double reach = v2[i] + 2.0 * a * (s_[i] - s_[i - 1]);
      if (reach > v2[i - 1]) {
        cap_b[i - 1] = a == dec[i - 1];
      } else {
        v2[i - 1] = reach;
        cap_f[i - 1] = 0;
      }
    }
    for (int i = 0; i < N; ++i) v_[i] = std::sqrt(std::max(0.0, v2[i]));
    cells.clear();
    cells.reserve(N + 16);
    cell_node.clear();
    cell_node.reserve(N + 16);
    for (int i = 0; i + 1 < N; ++i) {
      const double ds = s_[i + 1] - s_[i];
      if (ds <= 0) continue;
      const double a = (v2[i + 1] - v2[i]) / (2.0 * ds);
      if (a > 0 && std::abs(a - acc[i]) <= rel * acc[i]) {
        cells.push_back({s_[i], s_[i + 1], v_[i], v_[i + 1], 1, acc[i]});
      } else if (a < 0 && std::abs(-a - dec[i]) <= rel * dec[i]) {
        cells.push_back({s_[i], s_[i + 1], v_[i], v_[i + 1], -1, dec[i]});
      } else if (a > 0 && a < acc[i] && cap_f[i + 1]) {
        const double sm = s_[i] + (v2[i + 1] - v2[i]) / (2.0 * acc[i]);
        cells.push_back({s_[i], sm, v_[i], v_[i + 1], 1, acc[i]});
        if (s_[i + 1] > sm) cells.push_back({sm, s_[i + 1], v_[i + 1], v_[i + 1], 0, 0.0});
      } else if (a < 0 && -a < dec[i] && cap_b[i]) {
        const double sm = s_[i + 1] - (v2[i] - v2[i + 1]) / (2.0 * dec[i]);
        if (sm > s_[i]) cells.push_back({s_[i], sm, v_[i], v_[i], 0, 0.0});
        cells.push_back({std::max(sm, s_[i]), s_[i + 1], v_[i], v_[i + 1], -1, dec[i]});
      } else {
        cells.push_back({s_[i], s_[i + 1], v_[i], v_[i + 1], 0, 0.0});
      }
      while (cell_node.size() < cells.size()) cell_node.push_back(i);
    }
    // A peak between an acceleration and a braking lies inside one cell: split it at the peak speed
    // (accelerate at the ramp's rate, then brake at the braking's) instead of a linear speed change.
    for (std::size_t k = 1; k + 1 < cells.size(); ++k) {
      const Cell& pc = cells[k - 1];
      const Cell& nc1 = cells[k + 1];
      const Cell cl = cells[k];
      if (cl.cls != 0 || pc.cls != 1 || nc1.cls != -1) continue;
      const double ds = cl.s1 - cl.s0, a1 = pc.ramp, a2 = nc1.ramp;
      const double vp2 = (a2 * cl.v0 * cl.v0 + a1 * cl.v1 * cl.v1 + 2.0 * a1 * a2 * ds) / (a1 + a2);
      const double d1 = (vp2 - cl.v0 * cl.v0) / (2.0 * a1);
      // A peak at either end of the cell, to rounding, is still this peak: the whole cell is the
      // ramp's end (or the braking's start).  Split or not must not hang on the last ulp: a cell
      // left in between makes the ramp a complete one, planned for another speed change.
      const double tie = 1e-6 * ds;
      if (!(d1 > -tie && d1 < ds + tie)) continue;
      if (d1 >= ds - tie || d1 <= tie) {
        cells[k].cls = d1 > tie ? 1 : -1;
        cells[k].ramp = d1 > tie ? a1 : a2;
        continue;
      }
      const double vp = std::sqrt(vp2);
      cells[k] = {cl.s0, cl.s0 + d1, cl.v0, vp, 1, a1};
      cells.insert(cells.begin() + static_cast<long>(k) + 1, Cell{cl.s0 + d1, cl.s1, vp, cl.v1, -1, a2});
      cell_node.insert(cell_node.begin() + static_cast<long>(k) + 1, cell_node[k]);
      ++k;
    }
    if (!iterate || iter >= kRampPasses) break;
    // Ramp accelerations from each ramp run's planned speed change.
    double change = 0.0;
    for (const Run& r : find_runs()) {
      const double v_lo = r.cls > 0 ? r.va : r.vb;
      const bool to_stop = r.cls < 0 && r.vb <= 1e-6;
      // From or to rest: the start, the stop and the passes through fine points.
      const bool from_rest = v_lo <= 1.01 * profile.fine_pass_speed_min_mm_s + 1e-6;
      const double f = r.cls < 0 && (to_stop || !profile.brake_only_to_stop) ? profile.brake_time_factor : 1.0;
      // The speed change the ramp is planned for: its own (ramp_by_speed_change), or 0 -> the
      // programmed speed of each node's move.
      const double v_top = std::max(r.vt, std::max(r.va, r.vb));
      double a_run = 0.0;
      // The ramp's joint acceleration capability over the nodes it covers (both ends of its cells).
      double a_joint = kInf;
      for (int i = cell_node[r.c]; i <= std::min(cell_node[r.e - 1] + 1, N - 1); ++i) a_joint = std::min(a_joint, ramp_acc_cap[i]);
      for (int k = r.c; k < r.e; ++k) {
        std::vector<double>& dst = r.cls > 0 ? acc : dec;
        const int i = cell_node[k];
        const double plan_dv = profile.ramp_by_speed_change
                                   ? std::max(r.vt - v_lo, kMinPlannedChange * v_top)
                                   : std::max(sem[i]->tcp_speed_mm_s, 1e-3);
        const double T_plan = ramp_duration(profile, plan_dv, false) + (from_rest ? profile.rest_ramp_extra_s : 0.0);
        double a_new = std::min(plan_dv / (T_plan * f), profile.max_mean_acceleration_mm_s2 / f);
        if (profile.ramp_by_speed_change && profile.dip_ramp_time_per_speed_s > 0 && !from_rest && !to_stop) {
          // A ramp between moving speeds (a corner dip) lasts at least dip_ramp_time_per_speed_s x its
          // top speed (up to the cap), however shallow it is.
          const double dv = std::max(r.vt - v_lo, kMinDipChange * v_top);
          const double v_floor =
              profile.dip_ramp_speed_cap_mm_s > 0 ? std::min(v_top, profile.dip_ramp_speed_cap_mm_s) : v_top;
          a_new = std::min(a_new, dv / (profile.dip_ramp_time_per_speed_s * (v_floor / 1000.0) * f));
        }
        a_new = std::min(a_new, a_joint);
        change = std::max(change, std::abs(dst[i] - a_new) / a_new);
        dst[i] = a_new;
        a_run = a_new;
      }
      // A gentler ramp needs more path than the run had: give the nodes it will reach the same rate,
      // else the next pass brakes (accelerates) at the old rate there and the ramp only grows by the
      // length of its previous pass.
      if (profile.ramp_by_speed_change && a_run > 0) {
        const double top = std::max(r.va, r.vb), low = std::min(r.va, r.vb);
        const double need = (top * top - low * low) / (2.0 * a_run);
        std::vector<double>& dst = r.cls > 0 ? acc : dec;
        if (r.cls > 0) {
          const double s_a = cells[r.c].s0, s_to = s_a + need;
          for (int i = cell_node[r.e - 1] + 1; i < N && s_[i] < s_to; ++i) dst[i] = a_run;
        } else {
          const double s_b = cells[r.e - 1].s1, s_from = s_b - need;
          for (int i = cell_node[r.c] - 1; i >= 0 && s_[i] > s_from; --i) dst[i] = a_run;
        }
      }
    }
    if (change < 1e-3) break;
  }

  // 5. Runs of ramp cells reshaped to sin^2 ramps (a truncated one: the first part of a full ramp
  // v_a -> v_t, or for braking the mirror image), keeping each run's distance.
  double t = 0.0;
  const int nc = static_cast<int>(cells.size());
  const std::vector<Run> runs = find_runs();
  std::size_t next_run = 0;
  for (int c = 0; c < nc;) {
    const Cell& cl = cells[c];
    const double ds = cl.s1 - cl.s0;
    if (cl.cls != 0) {
      while (next_run < runs.size() && runs[next_run].c < c) ++next_run;
      const Run& r = runs[next_run];
      Segment sg;
      sg.sine = true;
      sg.t0 = t;
      sg.s0 = cl.s0;
      sg.v0 = r.va;
      sg.v1 = r.vb;
      sg.decreasing = r.cls < 0;
      sg.v_lo = r.cls > 0 ? r.va : r.vb;
      sg.v_top = std::max(r.vt, r.cls > 0 ? r.vb : r.va);
      // Fraction of the full ramp that the run covers, and its time fraction e = tau_e / T.
      const double full = sg.v_top - sg.v_lo;
      const double frac = full > 0 ? std::clamp(std::abs(r.vb - r.va) / full, 0.0, 1.0) : 1.0;
      const double e_frac = 2.0 / M_PI * std::asin(std::sqrt(frac));
      // Distance of the shape per unit T: v_lo e + full (e / 2 - sin(pi e) / (2 pi)).
      const double per_T = sg.v_lo * e_frac + full * (0.5 * e_frac - std::sin(M_PI * e_frac) / (2.0 * M_PI));
      const double D = cells[r.e - 1].s1 - cl.s0;
      const double T = per_T > 0 ? D / per_T : 2.0 * D / std::max(r.va + r.vb, 1e-9);
      sg.T_full = T;
      sg.t1 = t + e_frac * T;
      {
        const double te = e_frac * T;
        sg.dist_te = sg.v_lo * te + full * (0.5 * te - T / (2.0 * M_PI) * std::sin(M_PI * te / T));
      }
      sg.a = (sg.v1 - sg.v0) / std::max(e_frac * T, 1e-12);
      segs_.push_back(sg);
      t = sg.t1;
      c = r.e;
      continue;
    }
    const double vs = cl.v0 + cl.v1;
    if (!(vs > 0)) throw UnreachableError("controller: the planned speed is zero inside the path at s = " +
                                          std::to_string(cl.s0) + " mm (internal planning failure)");
    Segment sg;
    sg.t0 = t;
    sg.s0 = cl.s0;
    sg.v0 = cl.v0;
    sg.v1 = cl.v1;
    sg.a = (cl.v1 * cl.v1 - cl.v0 * cl.v0) / (2.0 * ds);
    const double dt = 2.0 * ds / vs;
    sg.t1 = t + dt;
    segs_.push_back(sg);
    t += dt;
    ++c;
  }
  duration_ = t;
  // Joint speed limits that bind over most of a move are worth knowing (e.g. vmax programs).
  {
    std::size_t m = 0;
    const std::vector<PlannedMove>& mv = path.moves();
    std::vector<int> limited(mv.size(), 0), total(mv.size(), 0);
    for (int i = 0; i < N; ++i) {
      while (m + 1 < mv.size() && mv[m].primitive < prim[i]) ++m;
      ++total[m];
      if (vlim_[i] < 0.99 * sem[i]->tcp_speed_mm_s) ++limited[m];
    }
    for (std::size_t k = 0; k < mv.size(); ++k)
      if (total[k] > 4 && limited[k] * 2 > total[k] && mv[k].semantics.tcp_speed_mm_s < 5000.0)
        warnings.push_back({mv[k].primitive, "speed_limited",
                            "primitive " + std::to_string(mv[k].primitive) +
                                ": the programmed speed is not reached over most of the move (joint speed, "
                                "acceleration or corner limits)"});
  }
}

Vector6d TimeLaw::reference(double s, int* primitive) const {
  const int N = static_cast<int>(s_.size());
  if (s <= s_.front()) {
    if (primitive) *primitive = prim_.front();
    return q_.front();
  }
  if (s >= s_.back()) {
    if (primitive) *primitive = prim_.back();
    return q_.back();
  }
  int c = std::clamp(node_cursor_, 0, N - 2);
  while (c + 1 < N - 1 && s >= s_[c + 1]) ++c;
  while (c > 0 && s < s_[c]) --c;
  node_cursor_ = c;
  const double h = s_[c + 1] - s_[c];
  if (primitive) *primitive = prim_[c];
  if (h <= 0) return q_[c + 1];
  const double f = (s - s_[c]) / h;
  const double h00 = 2 * f * f * f - 3 * f * f + 1, h10 = f * f * f - 2 * f * f + f, h01 = -2 * f * f * f + 3 * f * f,
               h11 = f * f * f - f * f;
  return h00 * q_[c] + h10 * h * dq_right_[c] + h01 * q_[c + 1] + h11 * h * dq_left_[c + 1];
}

void TimeLaw::evaluate(double t, double& s, double& v) const {
  if (segs_.empty()) {
    s = 0.0;
    v = 0.0;
    return;
  }
  const int n = static_cast<int>(segs_.size());
  if (t >= duration_) {
    s = s_.back();
    v = 0.0;
    return;
  }
  if (t <= 0) {
    s = s_.front();
    v = 0.0;
    return;
  }
  int c = std::clamp(cursor_, 0, n - 1);
  while (c + 1 < n && t >= segs_[c].t1) ++c;
  while (c > 0 && t < segs_[c].t0) --c;
  cursor_ = c;
  const Segment& g = segs_[c];
  const double tau = t - g.t0;
  if (g.sine) {
    // v = v_lo + (v_top - v_lo) sin^2(pi u / 2T), u = time from the low-speed end of the full ramp.
    const double T = g.T_full, full = g.v_top - g.v_lo;
    const double te = g.t1 - g.t0;
    const double u = g.decreasing ? te - tau : tau;
    // One sincos: sin(pi u / T) = 2 sin(pi u / 2T) cos(pi u / 2T).
    const double sn = std::sin(0.5 * M_PI * u / T), cs = std::cos(0.5 * M_PI * u / T);
    const double d_u = g.v_lo * u + full * (0.5 * u - T / M_PI * sn * cs);
    s = g.decreasing ? g.s0 + g.dist_te - d_u : g.s0 + d_u;
    v = g.v_lo + full * sn * sn;
  } else {
    s = g.s0 + g.v0 * tau + 0.5 * g.a * tau * tau;
    v = g.v0 + g.a * tau;
  }
}

}  // namespace curvetrack::controller
