// Throughput of the redundancy-resolution kernels on curve 1 (IRB 6640 and M-710iC/70, paint gun):
// PoE FK + Jacobian, the 6-variable box QP, tool-roll stepping (500-point search curve and the
// 50,000-point dense curve, one core), path-speed limits, and whole-population candidate evaluation
// on 1 and 2 threads.  Run: build/<dir>/bench/cpp/bench_redundancy (configure with CURVETRACK_BUILD_BENCH=ON).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>

#include "curvetrack/kinematics.hpp"
#include "curvetrack/redundancy/box_qp.hpp"
#include "curvetrack/curve_library.hpp"
#include "curvetrack/poe_kinematics.hpp"
#include "curvetrack/redundancy/placement.hpp"
#include "curvetrack/redundancy/speed_limits.hpp"
#include "curvetrack/redundancy/tool_roll.hpp"

using namespace curvetrack;
using namespace curvetrack::redundancy;

namespace {

double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Curve 1 of the published method (curve frame, the built-in definition), n points.
void curve1(int n, Points3& P, Points3& N) {
  const Curve c = builtin_curve("curve1", {{"points", static_cast<double>(n)}});
  P = c.positions();
  N = c.normals();
}

// Baseline placement of curve 1: x along base y, normal along base -z, centroid at (2/3 x0, y0, z0/2).
Pose baseline(const RobotModel& r, const Points3& P) {
  Kinematics k(r, "paint_gun");
  const Eigen::Vector3d h = k.fk(Vector6d::Zero()).translation();
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d::UnitY();
  R.col(2) = Eigen::Vector3d::UnitZ();
  R.col(1) = R.col(2).cross(R.col(0));
  Pose T = Pose::Identity();
  T.linear() = R;
  T.translation() = Eigen::Vector3d(2.0 / 3.0 * h.x(), h.y(), h.z() / 2.0) - R * P.colwise().mean().transpose();
  return T;
}

}  // namespace

int main() {
  for (const char* name : {"abb_irb6640_180_255", "fanuc_m710ic_70"}) {
    const RobotModel r = RobotModel::load(name, {CURVETRACK_SOURCE_DIR "/robots"});
    const Pose tool = r.tool("paint_gun").flange_T_tcp;
    std::printf("== %s\n", name);
    {
      const PoeKinematics fk(r, tool);
      Kinematics kdl(r, tool);
      std::mt19937 rng(1);
      std::vector<Vector6d> qs(10000);
      for (auto& q : qs)
        for (int j = 0; j < 6; ++j) q[j] = std::uniform_real_distribution<double>(-1, 1)(rng);
      Eigen::Vector3d p;
      Eigen::Matrix3d R;
      Jacobian6d J;
      double sink = 0;
      double t0 = now();
      for (int rep = 0; rep < 50; ++rep)
        for (const auto& q : qs) {
          fk.fk_jacobian(q, p, R, J);
          sink += p.x();
        }
      const double t_fast = now() - t0;
      Pose T;
      t0 = now();
      for (const auto& q : qs) {
        kdl.fk_jacobian(q, T, J);
        sink += T.translation().x();
      }
      const double t_kdl = now() - t0;
      std::printf("FK+Jacobian: PoE %.2f M/s, KDL %.2f M/s   (%g)\n", 50 * 1e4 / t_fast / 1e6, 1e4 / t_kdl / 1e6,
                  sink * 0);
    }
    {
      std::mt19937 rng(2);
      std::normal_distribution<double> g;
      std::vector<Matrix6d> Hs(2000);
      std::vector<Vector6d> fs(2000);
      for (int i = 0; i < 2000; ++i) {
        Eigen::Matrix<double, 6, 6> A;
        for (int k = 0; k < 36; ++k) A.data()[k] = g(rng);
        Hs[i] = A.transpose() * A + 0.01 * Matrix6d::Identity();
        for (int k = 0; k < 6; ++k) fs[i][k] = 3 * g(rng);
      }
      const Vector6d lo = -0.5 * Vector6d::Ones(), hi = 0.5 * Vector6d::Ones();
      const Vector6d wide = 1e9 * Vector6d::Ones();
      double sink = 0;
      double t0 = now();
      for (int rep = 0; rep < 100; ++rep)
        for (int i = 0; i < 2000; ++i) sink += solve_box_qp_unchecked(Hs[i], fs[i], lo, hi).x[0];
      const double t_act = now() - t0;
      t0 = now();
      for (int rep = 0; rep < 100; ++rep)
        for (int i = 0; i < 2000; ++i) sink += solve_box_qp_unchecked(Hs[i], fs[i], -wide, wide).x[0];
      const double t_free = now() - t0;
      std::printf("box QP: %.2f M/s with active bounds, %.2f M/s unconstrained   (%g)\n", 2e5 / t_act / 1e6,
                  2e5 / t_free / 1e6, sink * 0);
    }
    const ToolRollSolver solver(r, tool);
    for (int n : {500, 50000}) {
      Points3 P, N;
      curve1(n, P, N);
      const Pose T = baseline(r, P);
      const Points3 Pb = (P * T.linear().transpose()).rowwise() + T.translation().transpose();
      const Points3 Nb = N * T.linear().transpose();
      ToolRollResult res;
      int b = 0;
      for (; b < 8; ++b) {
        res = solver.resolve(Pb, Nb, 0.0, IkBranch{(b & 4) == 0, (b & 2) == 0, (b & 1) != 0});
        if (res.success) break;
      }
      if (!res.success) {
        std::printf("tool roll on %d points: no branch tracks the baseline placement\n", n);
        continue;
      }
      const Vector6d q0 = res.joints.row(0).transpose();
      const int reps = n == 500 ? 400 : 4;
      double t0 = now();
      for (int k = 0; k < reps; ++k) res = solver.solve(Pb, Nb, q0);
      const double dt = (now() - t0) / reps;
      std::printf("tool-roll stepping, curve1 %5d points: %.0f points/s (one core), %.2f QP/point, "
                  "max error %.1e mm %.1e rad\n",
                  n, n / dt, static_cast<double>(res.iterations) / n, res.max_position_error_mm, res.max_normal_error_rad);
      if (n == 500) {
        const Eigen::VectorXd s = arc_length(Pb);
        t0 = now();
        SpeedLimitProfile sp;
        for (int k = 0; k < 400; ++k) sp = path_speed_limits(r, res.joints, s);
        std::printf("path-speed limits, 500 points: %.0f paths/s; baseline min speed limit %.1f mm/s, v* %.1f mm/s\n",
                    400 / (now() - t0), sp.min_speed_limit_mm_s, sp.uniform_speed_mm_s);
        // Population evaluation: the baseline pose jittered (mostly feasible candidates).
        PlacementOptions po;
        const PlacementProblem prob(r, tool, P, N, po);
        const Decision x = prob.decision_of(T, 0.0);
        std::mt19937 rng(4);
        std::normal_distribution<double> g(0.0, 1.0);
        DecisionArray X(240, 7);
        std::vector<int> br(240, b);
        for (int i = 0; i < 240; ++i)
          for (int j = 0; j < 7; ++j) X(i, j) = x[j] + (j >= 3 && j < 6 ? 20.0 : 0.02) * g(rng);
        for (int th : {1, 2}) {
          t0 = now();
          const auto out = prob.evaluate_population(X, br, th);
          const double dtp = now() - t0;
          int feas = 0;
          for (const auto& o : out) feas += o.feasible;
          std::printf("population of 240 candidates (%d feasible), %d thread(s): %.1f ms, %.0f candidates/s\n", feas, th,
                      1e3 * dtp, 240 / dtp);
        }
      }
    }
  }
  return 0;
}
