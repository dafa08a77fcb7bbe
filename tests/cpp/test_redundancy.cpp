// Redundancy resolution: PoE kinematics vs KDL, the exact 6-variable box QP vs enumeration of active
// sets, tool-roll tracking on curve 1 (checked with the independent KDL kinematics) and its failure
// reports, path-speed limits against closed forms and a feasibility re-check, placement evaluation.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>
#include <sstream>

#include "curvetrack/error.hpp"
#include "curvetrack/kinematics.hpp"
#include "curvetrack/redundancy/box_qp.hpp"
#include "curvetrack/curve_library.hpp"
#include "curvetrack/poe_kinematics.hpp"
#include "curvetrack/redundancy/orientation_turn.hpp"
#include "curvetrack/redundancy/placement.hpp"
#include "curvetrack/redundancy/speed_limits.hpp"
#include "curvetrack/redundancy/tool_roll.hpp"
#include "curvetrack/robot.hpp"

using namespace curvetrack;
using namespace curvetrack::redundancy;

namespace {

const std::vector<std::string> kSearch = {CURVETRACK_SOURCE_DIR "/robots"};
const char* kRobots[] = {"abb_irb6640_180_255", "fanuc_m710ic_70"};

// Curve 1 of the published method (curve frame, the built-in definition), n points.
void curve1(int n, Points3& P, Points3& N) {
  const Curve c = builtin_curve("curve1", {{"points", static_cast<double>(n)}});
  P = c.positions();
  N = c.normals();
}

// Baseline-like placement: curve x along base y, the curve normal (about -z in the curve frame) along
// base -z (the tool points down), centroid at `centre`.
Pose curve1_pose(const Eigen::Vector3d& centre, const Points3& P) {
  Pose T = Pose::Identity();
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d::UnitY();
  R.col(2) = Eigen::Vector3d::UnitZ();
  R.col(1) = R.col(2).cross(R.col(0));
  T.linear() = R;
  const Eigen::Vector3d c = P.colwise().mean().transpose();
  T.translation() = centre - R * c;
  return T;
}

void place(const Pose& T, const Points3& P, const Points3& N, Points3& Pb, Points3& Nb) {
  Pb = (P * T.linear().transpose()).rowwise() + T.translation().transpose();
  Nb = N * T.linear().transpose();
}

Eigen::Vector3d centre_for(const RobotModel& r) {
  // (2/3 x0, y0, z0/2) of the home TCP, as in the published baseline.
  Kinematics k(r, "paint_gun");
  const Eigen::Vector3d h = k.fk(Vector6d::Zero()).translation();
  return Eigen::Vector3d(2.0 / 3.0 * h.x(), h.y(), h.z() / 2.0);
}

}  // namespace

TEST(RedundancyBoxQp, MatchesEnumerationOfActiveSets) {
  // The exact optimum is the feasible KKT point; enumerate all 3^6 fixings (free / lower / upper),
  // solve each equality problem, keep feasible ones, take the best objective.
  std::mt19937 rng(11);
  std::normal_distribution<double> g;
  int with_active = 0;
  for (int t = 0; t < 300; ++t) {
    Eigen::Matrix<double, 8, 6> A;
    for (int i = 0; i < A.size(); ++i) A.data()[i] = g(rng);
    const Matrix6d H = A.transpose() * A + 0.01 * Matrix6d::Identity();
    Vector6d f, lo, hi;
    for (int i = 0; i < 6; ++i) {
      f[i] = 3.0 * g(rng);
      lo[i] = -std::abs(g(rng)) * 0.5;
      hi[i] = std::abs(g(rng)) * 0.5;
    }
    if (t % 5 == 0) hi[2] = std::numeric_limits<double>::infinity();
    if (t % 7 == 0) lo[4] = -std::numeric_limits<double>::infinity();
    const BoxQpResult r = solve_box_qp(H, f, lo, hi);
    ASSERT_TRUE(r.converged);
    EXPECT_TRUE(((r.x - lo).array() >= -1e-12).all() && ((hi - r.x).array() >= -1e-12).all());
    double best = std::numeric_limits<double>::infinity();
    Vector6d bx;
    for (int code = 0; code < 729; ++code) {
      int c = code, fix[6];
      for (int i = 0; i < 6; ++i) {
        fix[i] = c % 3;
        c /= 3;
      }
      Vector6d x = Vector6d::Zero();
      bool ok = true;
      std::vector<int> fr;
      for (int i = 0; i < 6; ++i) {
        if (fix[i] == 1) { if (!std::isfinite(lo[i])) ok = false; x[i] = lo[i]; }
        else if (fix[i] == 2) { if (!std::isfinite(hi[i])) ok = false; x[i] = hi[i]; }
        else fr.push_back(i);
      }
      if (!ok) continue;
      if (!fr.empty()) {
        Eigen::MatrixXd Hf(fr.size(), fr.size());
        Eigen::VectorXd rhs(fr.size());
        for (size_t a = 0; a < fr.size(); ++a) {
          rhs[a] = -f[fr[a]];
          for (int k = 0; k < 6; ++k)
            if (fix[k] != 0) rhs[a] -= H(fr[a], k) * x[k];
          for (size_t b = 0; b < fr.size(); ++b) Hf(a, b) = H(fr[a], fr[b]);
        }
        const Eigen::VectorXd xf = Hf.llt().solve(rhs);
        for (size_t a = 0; a < fr.size(); ++a) x[fr[a]] = xf[a];
      }
      if (((x - lo).array() < -1e-12).any() || ((hi - x).array() < -1e-12).any()) continue;
      const double v = 0.5 * x.dot(H * x) + f.dot(x);
      if (v < best) {
        best = v;
        bx = x;
      }
    }
    const double v = 0.5 * r.x.dot(H * r.x) + f.dot(r.x);
    EXPECT_NEAR(v, best, 1e-9 * (1 + std::abs(best)));
    EXPECT_LT((r.x - bx).norm(), 1e-6);
    if ((r.active.array() != 0).any()) ++with_active;
  }
  EXPECT_GT(with_active, 100);  // the test exercises the active-set logic, not just Cholesky
}

TEST(RedundancyBoxQp, RejectsBadInput) {
  const Matrix6d H = Matrix6d::Identity();
  const Vector6d f = Vector6d::Ones(), lo = -Vector6d::Ones(), hi = Vector6d::Ones();
  Vector6d bad = lo;
  bad[3] = 2.0;
  EXPECT_THROW(solve_box_qp(H, f, bad, hi), InvalidInputError);
  EXPECT_THROW(solve_box_qp(-H, f, lo, hi), InvalidInputError);
  Vector6d nanf = f;
  nanf[0] = std::nan("");
  EXPECT_THROW(solve_box_qp(H, nanf, lo, hi), InvalidInputError);
  // Least-squares form: unconstrained optimum of ||x - b||^2 clipped to the box.
  Eigen::MatrixXd A = Eigen::MatrixXd::Identity(6, 6);
  Eigen::VectorXd b(6);
  b << 2, -2, 0.5, 0, 3, -0.1;
  const BoxQpResult r = solve_box_least_squares(A, b, 0.0, lo, hi);
  Vector6d expect;
  expect << 1, -1, 0.5, 0, 1, -0.1;
  EXPECT_LT((r.x - expect).norm(), 1e-12);
  EXPECT_EQ(r.active[0], 1);
  EXPECT_EQ(r.active[1], -1);
}

TEST(RedundancyToolRoll, TracksCurve1OnBothRobotsCheckedWithKdl) {
  Points3 P, N;
  curve1(500, P, N);
  for (const char* name : kRobots) {
    const RobotModel r = RobotModel::load(name, kSearch);
    const ToolRollSolver solver(r, r.tool("paint_gun").flange_T_tcp);
    Points3 Pb, Nb;
    place(curve1_pose(centre_for(r), P), P, N, Pb, Nb);
    bool any = false;
    for (int b = 0; b < 8 && !any; ++b) {
      const IkBranch br{(b & 4) == 0, (b & 2) == 0, (b & 1) != 0};
      const ToolRollResult res = solver.resolve(Pb, Nb, 0.0, br);
      if (!res.success) continue;
      any = true;
      ASSERT_EQ(res.joints.rows(), 500);
      Kinematics kdl(r, "paint_gun");
      for (int i = 0; i < 500; ++i) {
        const Vector6d q = res.joints.row(i).transpose();
        EXPECT_TRUE(r.within_limits(q)) << name << " point " << i;
        const Pose T = kdl.fk(q);
        EXPECT_LT((T.translation() - Pb.row(i).transpose()).norm(), 1e-3) << name << " point " << i;
        const double ang = std::acos(std::min(1.0, T.linear().col(2).dot(Nb.row(i).transpose())));
        EXPECT_LT(ang, 1e-4) << name << " point " << i;
      }
      EXPECT_LE(res.max_position_error_mm, 1e-3);
      EXPECT_LE(res.max_normal_error_rad, 1e-5);
      // The start honours the roll: tool x along the tangent at point 0.
      const Pose T0 = kdl.fk(res.joints.row(0).transpose());
      const Eigen::Vector3d t0 = (Pb.row(1) - Pb.row(0)).normalized().transpose();
      EXPECT_GT(T0.linear().col(0).dot(t0), 0.99);
    }
    EXPECT_TRUE(any) << name << ": no branch tracks curve 1 at the baseline placement";
  }
}

TEST(RedundancyToolRoll, ReportsUnreachableAndJointLimitPoints) {
  const RobotModel r = RobotModel::load("abb_irb6640_180_255", kSearch);
  const ToolRollSolver solver(r, r.tool("paint_gun").flange_T_tcp);
  Points3 P, N;
  curve1(200, P, N);
  Points3 Pb, Nb;
  place(curve1_pose(centre_for(r), P), P, N, Pb, Nb);
  const IkBranch br{true, true, false};
  const Vector6d q0 = solver.initial_joints(Pb, Nb, 0.0, br);
  // A curve that runs straight away from the robot leaves the workspace part-way.
  Points3 Pf(200, 3), Nf(200, 3);
  for (int i = 0; i < 200; ++i) {
    Pf.row(i) = Pb.row(0) + Eigen::RowVector3d(15.0 * i, 0, 0);
    Nf.row(i) = Nb.row(0);
  }
  const ToolRollResult far = solver.solve(Pf, Nf, q0);
  EXPECT_FALSE(far.success);
  EXPECT_GT(far.failed_point, 0);
  EXPECT_EQ(far.joints.rows(), far.failed_point);
  EXPECT_TRUE(far.reason == TrackFailure::Unreachable || far.reason == TrackFailure::Singularity ||
              far.reason == TrackFailure::JointLimit) << far.message;
  EXPECT_NE(far.message.find("point " + std::to_string(far.failed_point)), std::string::npos) << far.message;

  // A circle around the base z axis drives J1 into its range limit (+-170 deg on the IRB 6640).
  Points3 Pc(360, 3), Nc(360, 3);
  for (int i = 0; i < 360; ++i) {
    const double phi = 2.0 * M_PI * 0.95 * i / 359.0;
    Pc.row(i) << 1500.0 * std::cos(phi), 1500.0 * std::sin(phi), 900.0;
    Nc.row(i) << 0, 0, -1;
  }
  const ToolRollResult circ = solver.resolve(Pc, Nc, 0.0, br);
  EXPECT_FALSE(circ.success);
  EXPECT_EQ(circ.reason, TrackFailure::JointLimit) << circ.message;
  EXPECT_NE(circ.message.find("joint 1"), std::string::npos) << circ.message;
  // J1 = 170 deg puts the TCP near 170 deg around the base; the tool offset reaches a little further.
  const double phi_fail_deg = 360.0 * 0.95 * circ.failed_point / 359.0;
  EXPECT_GT(phi_fail_deg, 165.0) << circ.message;
  EXPECT_LT(phi_fail_deg, 200.0) << circ.message;
  EXPECT_EQ(circ.joints.rows(), circ.failed_point);
  // Malformed input is an exception, not a failure report.
  Points3 Nz = Nb;
  Nz.row(5).setZero();
  EXPECT_THROW(solver.solve(Pb, Nz, q0), InvalidInputError);
  EXPECT_THROW(solver.solve(Pb, Nb.topRows(10), q0), InvalidInputError);
  Vector6d qbad = q0;
  qbad[0] = 10.0;
  EXPECT_THROW(solver.solve(Pb, Nb, qbad), InvalidInputError);
}

TEST(RedundancySpeedLimits, ClosedFormsOnLinearAndQuadraticPaths) {
  const RobotModel r = RobotModel::load("fanuc_m710ic_70", kSearch);  // constant acceleration limits
  const int n = 401;
  Eigen::VectorXd s = Eigen::VectorXd::LinSpaced(n, 0.0, 800.0);
  // Linear in s: only the velocity limits bind; the profile is constant.
  Vector6d c;
  c << 1e-3, -2e-3, 0.5e-3, 1e-4, 3e-3, -1e-3;  // rad/mm
  JointArray Q(n, 6);
  for (int i = 0; i < n; ++i) Q.row(i) = (c * s[i]).transpose();
  const SpeedLimitProfile a = path_speed_limits(r, Q, s);
  double vstar = 1e300;
  for (int j = 0; j < 6; ++j) vstar = std::min(vstar, r.limits().velocity[j] / std::abs(c[j]));
  EXPECT_NEAR(a.uniform_speed_mm_s, vstar, 1e-6 * vstar);
  EXPECT_NEAR(a.min_speed_limit_mm_s, vstar, 1e-6 * vstar);
  EXPECT_FALSE(a.uniform_by_acceleration);
  int jmin = 0;
  (r.limits().velocity.array() / c.array().abs()).minCoeff(&jmin);
  EXPECT_EQ(a.uniform_joint, jmin);
  for (int i = 0; i < n; ++i) EXPECT_NEAR(a.speed_limit_mm_s[i], vstar, 1e-6 * vstar) << i;
  // Quadratic in s for joint 2 only: q'' = 2k, q' = 2k s -> v* = min(v/(2k s_max), sqrt(a/(2k))).
  const double k = 2e-5;
  for (int i = 0; i < n; ++i) {
    Q.row(i).setZero();
    Q(i, 1) = k * s[i] * s[i];
  }
  const SpeedLimitProfile b = path_speed_limits(r, Q, s);
  const double amax = r.acceleration_limits().constants()[1];
  const double expect = std::min(r.limits().velocity[1] / (2 * k * 800.0), std::sqrt(amax / (2 * k)));
  EXPECT_NEAR(b.uniform_speed_mm_s, expect, 1e-6 * expect);
  // The maximal profile dominates uniform traversal.
  EXPECT_GE(b.min_speed_limit_mm_s, b.uniform_speed_mm_s * (1 - 1e-9));
  EXPECT_THROW(path_speed_limits(r, Q, Eigen::VectorXd::Zero(n)), InvalidInputError);
  EXPECT_THROW(path_speed_limits(r, Q.topRows(10), s), InvalidInputError);
}

TEST(RedundancySpeedLimits, ProfileIsFeasibleAndMaximalOnAResolvedPath) {
  for (const char* name : kRobots) {
    const RobotModel r = RobotModel::load(name, kSearch);
    const ToolRollSolver solver(r, r.tool("paint_gun").flange_T_tcp);
    Points3 P, N, Pb, Nb;
    curve1(500, P, N);
    place(curve1_pose(centre_for(r), P), P, N, Pb, Nb);
    ToolRollResult tr;
    for (int b = 0; b < 8 && !tr.success; ++b) tr = solver.resolve(Pb, Nb, 0.0, IkBranch{(b & 4) == 0, (b & 2) == 0, (b & 1) != 0});
    ASSERT_TRUE(tr.success) << name;
    const Eigen::VectorXd s = arc_length(Pb);
    JointArray d, dd;
    path_derivatives(tr.joints, s, d, dd);
    const SpeedLimitProfile sp = path_speed_limits(r, tr.joints, d, dd, s);
    ASSERT_GT(sp.min_speed_limit_mm_s, 0.0);
    EXPECT_GE(sp.min_speed_limit_mm_s, sp.uniform_speed_mm_s * (1 - 1e-9)) << name;
    // The profile respects the joint velocity limits and the pointwise bounds, and is at least the
    // controllable (backward-pass) speed wherever that is reachable.
    const Vector6d vmax = r.limits().velocity;
    for (int i = 0; i < s.size(); ++i) {
      for (int j = 0; j < 6; ++j)
        EXPECT_LE(std::abs(d(i, j)) * sp.speed_limit_mm_s[i], vmax[j] * (1 + 1e-6)) << name << " i=" << i;
      EXPECT_LE(sp.speed_limit_mm_s[i], sp.max_velocity_curve_mm_s[i] * (1 + 1e-9));
      EXPECT_LE(sp.speed_limit_mm_s[i], sp.controllable_mm_s[i] * (1 + 1e-12));
    }
    // A traversal at the profile's minimum speed, braking and accelerating as needed, must exist:
    // the uniform speed min(profile) is feasible only if it does not exceed v*; check instead that
    // the constant profile at v* satisfies every discretised constraint (u = 0).
    for (int i = 0; i < s.size(); ++i) {
      const Vector6d q = tr.joints.row(i).transpose();
      const Vector6d ahi = r.acceleration_limits().at(q, Vector6d::Ones());
      const Vector6d alo = r.acceleration_limits().at(q, -Vector6d::Ones());
      const double x = sp.uniform_speed_mm_s * sp.uniform_speed_mm_s;
      for (int j = 0; j < 6; ++j) {
        EXPECT_LE(dd(i, j) * x, ahi[j] * (1 + 1e-9)) << name << " i=" << i << " j=" << j;
        EXPECT_GE(dd(i, j) * x, -alo[j] * (1 + 1e-9)) << name << " i=" << i << " j=" << j;
      }
    }
    // Uniform traversal at v* violates nothing, and at 1.01 v* violates the binding joint.
    const int i = sp.uniform_index, j = sp.uniform_joint;
    const Vector6d q = tr.joints.row(i).transpose();
    const double v = 1.01 * sp.uniform_speed_mm_s;
    if (sp.uniform_by_acceleration) {
      const double acc = dd(i, j) * v * v;
      const double lim = acc > 0 ? r.acceleration_limits().at(q, Vector6d::Ones())[j]
                                 : r.acceleration_limits().at(q, -Vector6d::Ones())[j];
      EXPECT_GT(std::abs(acc), lim);
    } else {
      EXPECT_GT(std::abs(d(i, j)) * v, vmax[j]);
    }
  }
}

TEST(RedundancyPlacement, PopulationIsDeterministicAndPenaltiesAreOrdered) {
  const RobotModel r = RobotModel::load("abb_irb6640_180_255", kSearch);
  Points3 P, N;
  curve1(300, P, N);
  const PlacementProblem prob(r, r.tool("paint_gun").flange_T_tcp, P, N);
  const Pose T = curve1_pose(centre_for(r), P);
  Decision x = prob.decision_of(T, 0.0);
  EXPECT_LT((prob.part_pose(x).matrix() - T.matrix()).norm(), 1e-9);
  const SearchBox box = prob.search_box();
  EXPECT_TRUE(((x.array() >= box.lower.array()) && (x.array() <= box.upper.array())).all());
  // Population: the baseline-like pose on all branches, a far-away pose, a pose below the floor.
  DecisionArray X(10, 7);
  std::vector<int> br;
  for (int b = 0; b < 8; ++b) {
    X.row(b) = x.transpose();
    br.push_back(b);
  }
  X.row(8) = x.transpose();
  X(8, 3) += 4000;  // out of reach
  br.push_back(0);
  X.row(9) = x.transpose();
  X(9, 5) = -500;  // below the floor
  br.push_back(0);
  const auto r1 = prob.evaluate_population(X, br, 1);
  const auto r2 = prob.evaluate_population(X, br, 2);
  int feasible = 0;
  for (int i = 0; i < 10; ++i) {
    EXPECT_EQ(r1[i].objective, r2[i].objective) << i;
    if (r1[i].feasible) {
      ++feasible;
      EXPECT_LT(r1[i].objective, 0);
      EXPECT_NEAR(-r1[i].objective, r1[i].min_speed_mm_s, 1e-12);
      EXPECT_GE(r1[i].min_speed_mm_s, r1[i].uniform_speed_mm_s * (1 - 1e-9));
    } else {
      EXPECT_GT(r1[i].objective, 0);
      EXPECT_FALSE(r1[i].message.empty());
    }
  }
  EXPECT_GE(feasible, 1);
  EXPECT_FALSE(r1[8].feasible);
  EXPECT_GE(r1[8].objective, 1000);
  EXPECT_GE(r1[9].objective, 3000);
  EXPECT_THROW(prob.evaluate_population(X, std::vector<int>(10, 9), 1), InvalidInputError);
  // Refinement never returns worse than its start.
  int best_b = 0;
  for (int b = 1; b < 8; ++b)
    if (r1[b].objective < r1[best_b].objective) best_b = b;
  Decision step(7);
  step << 0.05, 0.05, 0.05, 20, 20, 20, 0.05;
  const RefineResult rr = prob.refine(x, IkBranch{(best_b & 4) == 0, (best_b & 2) == 0, (best_b & 1) != 0}, box, 40,
                                      "bobyqa", step);
  EXPECT_LE(rr.objective, r1[best_b].objective);
  EXPECT_LE(rr.evaluations, 40);
  // The minimax (epigraph) refinement keeps the same contract: never worse, within its budget.
  const RefineResult rm = prob.refine(x, IkBranch{(best_b & 4) == 0, (best_b & 2) == 0, (best_b & 1) != 0}, box, 40,
                                      "minimax", step);
  EXPECT_LE(rm.objective, r1[best_b].objective);
  EXPECT_LE(rm.evaluations, 41);
  EXPECT_THROW(prob.refine(x, IkBranch{}, box, 10, "bogus", step), InvalidInputError);
}

TEST(RedundancyToolRoll, JointWeightsSteerTheFreeRollAndOptionsAreValidated) {
  const RobotModel r = RobotModel::load("abb_irb6640_180_255", kSearch);
  Points3 P, N, Pb, Nb;
  curve1(500, P, N);
  place(curve1_pose(centre_for(r), P), P, N, Pb, Nb);
  const ToolRollSolver plain(r, r.tool("paint_gun").flange_T_tcp);
  ToolRollOptions o;
  o.joint_weights << 1, 1, 1, 1, 1, 100;  // make J6 motion expensive
  const ToolRollSolver heavy(r, r.tool("paint_gun").flange_T_tcp, o);
  const IkBranch br{true, true, false};
  const Vector6d q0 = plain.initial_joints(Pb, Nb, 0.0, br);
  const ToolRollResult a = plain.solve(Pb, Nb, q0), b = heavy.solve(Pb, Nb, q0);
  ASSERT_TRUE(a.success && b.success) << a.message << b.message;
  auto travel = [](const JointArray& Q, int j) {
    double t = 0;
    for (Eigen::Index i = 1; i < Q.rows(); ++i) t += std::abs(Q(i, j) - Q(i - 1, j));
    return t;
  };
  EXPECT_LT(travel(b.joints, 5), 0.9 * travel(a.joints, 5));
  EXPECT_LE(b.max_position_error_mm, 1e-3);
  ToolRollOptions bad;
  bad.joint_weights[2] = 0;
  EXPECT_THROW(ToolRollSolver(r, Pose::Identity(), bad), InvalidInputError);
  bad = ToolRollOptions();
  bad.position_tolerance_mm = -1;
  EXPECT_THROW(ToolRollSolver(r, Pose::Identity(), bad), InvalidInputError);
  bad = ToolRollOptions();
  bad.max_iterations = 0;
  EXPECT_THROW(ToolRollSolver(r, Pose::Identity(), bad), InvalidInputError);
}

// A roll bias turns the tool about its own axis by about bias x arc length beyond the minimum-norm
// roll, the curve still tracked; a zero bias changes nothing; the placement problem carries the bias
// knots as decision variables after theta.
TEST(RedundancyToolRoll, RollBiasTurnsTheToolAboutItsAxisAlongTheCurve) {
  const RobotModel r = RobotModel::load("abb_irb6640_180_255", kSearch);
  Points3 P, N, Pb, Nb;
  curve1(500, P, N);
  place(curve1_pose(centre_for(r), P), P, N, Pb, Nb);
  const ToolRollSolver solver(r, r.tool("paint_gun").flange_T_tcp);
  const Vector6d q0 = solver.initial_joints(Pb, Nb, 0.0, IkBranch{true, true, false});
  const ToolRollResult a = solver.solve(Pb, Nb, q0);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(3), bias = Eigen::VectorXd::Constant(1, 4e-4);
  const ToolRollResult z = solver.solve(Pb, Nb, q0, &zero), b = solver.solve(Pb, Nb, q0, &bias);
  ASSERT_TRUE(a.success && z.success && b.success) << a.message << b.message;
  EXPECT_EQ(z.joints, a.joints);
  EXPECT_LE(b.max_position_error_mm, 1e-3);
  EXPECT_LE(b.max_normal_error_rad, 1e-5);
  double length = 0;
  for (Eigen::Index i = 1; i < Pb.rows(); ++i) length += (Pb.row(i) - Pb.row(i - 1)).norm();
  Eigen::Vector3d p;
  Eigen::Matrix3d Ra, Rb;
  Jacobian6d J;
  solver.kinematics().fk_jacobian(a.joints.bottomRows<1>().transpose(), p, Ra, J);
  solver.kinematics().fk_jacobian(b.joints.bottomRows<1>().transpose(), p, Rb, J);
  const double turned = std::atan2(Ra.col(0).cross(Rb.col(0)).dot(Ra.col(2)), Ra.col(0).dot(Rb.col(0)));
  EXPECT_NEAR(turned, 4e-4 * length, 0.05 * 4e-4 * length);
  const Eigen::VectorXd nan = Eigen::VectorXd::Constant(2, std::nan(""));
  EXPECT_THROW(solver.solve(Pb, Nb, q0, &nan), InvalidInputError);

  PlacementOptions with_bias;
  with_bias.roll_bias_knots = 4;
  const PlacementProblem plain(r, r.tool("paint_gun").flange_T_tcp, P, N), biased(r, r.tool("paint_gun").flange_T_tcp, P, N, with_bias);
  EXPECT_EQ(plain.decision_size(), 7);
  EXPECT_EQ(biased.decision_size(), 11);
  const SearchBox box = biased.search_box();
  EXPECT_EQ(box.lower.size(), 11);
  EXPECT_DOUBLE_EQ(box.upper[10], with_bias.roll_bias_bound_rad_per_mm);
  const Decision x7 = plain.decision_of(curve1_pose(centre_for(r), P), 0.0);
  Decision x11 = biased.decision_of(curve1_pose(centre_for(r), P), 0.0);
  ASSERT_EQ(x11.size(), 11);
  EXPECT_EQ(x11.head<7>(), x7);
  EXPECT_EQ(x11.tail<4>(), Eigen::Vector4d::Zero());
  const IkBranch br{true, true, false};
  EXPECT_EQ(biased.evaluate(x11, br).objective, plain.evaluate(x7, br).objective);
  x11.tail<4>().setConstant(4e-4);
  EXPECT_NE(biased.evaluate(x11, br).objective, plain.evaluate(x7, br).objective);
  EXPECT_THROW(biased.evaluate(x7, br), InvalidInputError);
  EXPECT_THROW(plain.evaluate(x11, br), InvalidInputError);
  PlacementOptions bad;
  bad.roll_bias_knots = 17;
  EXPECT_THROW(bad.validate(), InvalidInputError);
}

// The wrist margin: a tracked candidate whose J4 and J6 axes come closer than the margin is penalised
// (graded by how close), the angle is reported either way, and the margin is validated.
TEST(RedundancyPlacement, WristMarginPenalisesNearSingularCandidates) {
  const RobotModel r = RobotModel::load("abb_irb6640_180_255", kSearch);
  Points3 P, N;
  curve1(300, P, N);
  PlacementOptions none;
  none.wrist_margin_rad = 0.0;
  const PlacementProblem free(r, r.tool("paint_gun").flange_T_tcp, P, N, none);
  const Decision x = free.decision_of(curve1_pose(centre_for(r), P), 0.0);
  int b = 0;
  CandidateResult ok;
  for (; b < 8; ++b) {
    ok = free.evaluate(x, IkBranch{(b & 4) == 0, (b & 2) == 0, (b & 1) != 0});
    if (ok.feasible) break;
  }
  ASSERT_TRUE(ok.feasible);
  const IkBranch branch{(b & 4) == 0, (b & 2) == 0, (b & 1) != 0};
  // The angle itself, from the resolved joints: J5 between the two axes (spherical wrist).
  const CandidateDetail d = free.evaluate_detail(x, branch);
  const double q5 = d.tool_roll.joints.col(4).cwiseAbs().minCoeff();
  PlacementOptions tight;
  tight.wrist_margin_rad = std::min(1.5, q5 + 0.2);
  const PlacementProblem strict(r, r.tool("paint_gun").flange_T_tcp, P, N, tight);
  const CandidateResult pen = strict.evaluate(x, branch);
  EXPECT_NEAR(pen.wrist_angle_rad, q5, 1e-9);
  EXPECT_FALSE(pen.feasible);
  EXPECT_GT(pen.objective, 1.0);
  EXPECT_LT(pen.objective, 1000.0);
  EXPECT_NEAR(pen.objective, 1.0 + 999.0 * (tight.wrist_margin_rad - q5) / tight.wrist_margin_rad, 1e-9);
  EXPECT_NE(pen.message.find("wrist comes within"), std::string::npos) << pen.message;
  // Below the angle the same candidate is feasible with the same speed as without a margin.
  PlacementOptions loose;
  loose.wrist_margin_rad = 0.5 * q5;
  const CandidateResult fine = PlacementProblem(r, r.tool("paint_gun").flange_T_tcp, P, N, loose).evaluate(x, branch);
  EXPECT_TRUE(fine.feasible);
  EXPECT_EQ(fine.objective, ok.objective);
  PlacementOptions bad;
  bad.wrist_margin_rad = 2.0;
  EXPECT_THROW(PlacementProblem(r, r.tool("paint_gun").flange_T_tcp, P, N, bad), InvalidInputError);
}

TEST(RedundancyOrientationTurn, LimitIsTheBudgetOverTheRateJumpOfMovesOfOneLength) {
  // Tool turning about a fixed axis by theta(s) = c s^2 / 2 (rad): moves of length L through s have
  // rates c (s - L/2) and c (s + L/2), a jump of c L at every point, so the limit is (a + b w) / (c L).
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const Eigen::Vector3d axis = Eigen::Vector3d(U(rng), U(rng), U(rng)).normalized();
  const Eigen::Quaterniond r0(Eigen::AngleAxisd(0.7, Eigen::Vector3d(U(rng), U(rng), U(rng)).normalized()));
  const int n = 401;
  Eigen::VectorXd s(n);
  std::vector<Eigen::Quaterniond> R(n), Rlin(n);
  const double c = 2e-5;  // rad/mm^2: the rate grows by 0.0011 deg/mm per mm
  for (int i = 0; i < n; ++i) {
    s[i] = 0.5 * i + 0.01 * std::sin(1.3 * i);  // a slightly uneven grid
    R[i] = r0 * Eigen::Quaterniond(Eigen::AngleAxisd(0.5 * c * s[i] * s[i], axis));
    Rlin[i] = r0 * Eigen::Quaterniond(Eigen::AngleAxisd(0.004 * s[i], axis));  // constant rate: no jump
  }
  OrientationTurnBudget b{20.0, 0.88, 5.0, 2.5};
  ASSERT_TRUE(b.active());
  const Eigen::VectorXd v = orientation_turn_speed_limits(R, s, b);
  const double expect = (20.0 + 0.88 * 2.5) * M_PI / 180.0 / (c * 5.0);
  int checked = 0;
  for (int i = 0; i < n; ++i) {
    if (s[i] - 5.0 < s[0] || s[i] + 5.0 > s[n - 1]) {
      EXPECT_TRUE(std::isinf(v[i])) << i;  // no move fits before or after
    } else {
      // The slerp between grid points turns linearly in s where theta is quadratic: a chord error of
      // at most c h^2 / 8 at each end of the moves (h = 0.5 mm), against the jump's c L^2.
      EXPECT_NEAR(v[i] / expect, 1.0, 2.0 * 0.25 / 8.0 / 25.0) << i;
      ++checked;
    }
  }
  EXPECT_GT(checked, 350);
  // Doubling the move length doubles the jump; the window's share of the budget grows with it.
  OrientationTurnBudget b10{20.0, 0.88, 10.0, 5.0};
  const Eigen::VectorXd v10 = orientation_turn_speed_limits(R, s, b10);
  EXPECT_NEAR(v10[200] / v[200], (20.0 + 0.88 * 5.0) / (20.0 + 0.88 * 2.5) / 2.0, 1e-4);
  // A constant rate has no jumps; an inactive budget limits nothing.
  EXPECT_TRUE(orientation_turn_speed_limits(Rlin, s, b).array().isInf().all());
  EXPECT_TRUE(orientation_turn_speed_limits(R, s, OrientationTurnBudget{}).array().isInf().all());
  EXPECT_TRUE(orientation_turn_speed_limits(R, s, OrientationTurnBudget{20.0, 0.88, 0.0, 0.0}).array().isInf().all());
  // Bad input is named.
  const auto message = [&](const OrientationTurnBudget& bb, const Eigen::VectorXd& ss) {
    try {
      orientation_turn_speed_limits(R, ss, bb);
    } catch (const InvalidInputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message({-1.0, 0.88, 5.0, 2.5}, s).find("rate_deg_s"), std::string::npos);
  EXPECT_NE(message({20.0, std::nan(""), 5.0, 2.5}, s).find("rate_per_mm_deg_s"), std::string::npos);
  EXPECT_NE(message({20.0, 0.88, 5.0, 3.0}, s).find("window_mm"), std::string::npos);
  EXPECT_NE(message({20.0, 0.88, -5.0, 0.0}, s).find("segment_length_mm"), std::string::npos);
  Eigen::VectorXd bad = s;
  bad[100] = bad[99];
  EXPECT_NE(message(b, bad).find("point 100"), std::string::npos);
  bad = s;
  bad[7] = std::nan("");
  EXPECT_NE(message(b, bad).find("point 7"), std::string::npos);
  EXPECT_NE(message(b, s.head(n - 1)).find("400 arc-length values"), std::string::npos);
}

TEST(RedundancyOrientationTurn, PlacementMaximisesTheCappedLimitAndTheCapIsTheProfilesMinimum) {
  const RobotModel r = RobotModel::load("abb_irb6640_180_255", kSearch);
  const Pose tool = r.tool("paint_gun").flange_T_tcp;
  Points3 P, N;
  curve1(300, P, N);
  PlacementOptions capped;
  capped.orientation_turn = OrientationTurnBudget{20.0, 0.88, 5.0, 2.5};
  const PlacementProblem plain(r, tool, P, N), with_budget(r, tool, P, N, capped);
  const Decision x = plain.decision_of(curve1_pose(centre_for(r), P), 0.0);
  int b = 0;
  for (; b < 8; ++b)
    if (plain.evaluate(x, IkBranch{(b & 4) == 0, (b & 2) == 0, (b & 1) != 0}).feasible) break;
  ASSERT_LT(b, 8);
  const IkBranch branch{(b & 4) == 0, (b & 2) == 0, (b & 1) != 0};
  const CandidateDetail d0 = plain.evaluate_detail(x, branch), d1 = with_budget.evaluate_detail(x, branch);
  ASSERT_TRUE(d1.result.feasible);
  EXPECT_EQ(d0.speed.orientation_turn_limit_mm_s.size(), 0);
  ASSERT_EQ(d1.speed.orientation_turn_limit_mm_s.size(), d1.speed.speed_limit_mm_s.size());
  // The same joint path; the capped profile is the pointwise minimum of the joint limits and the cap,
  // computed here again from the flange orientations (the tool's fixed rotation does not matter).
  EXPECT_EQ((d0.tool_roll.joints - d1.tool_roll.joints).cwiseAbs().maxCoeff(), 0.0);
  const Eigen::VectorXd s = arc_length(d0.positions);
  const Eigen::VectorXd cap =
      orientation_turn_speed_limits(PoeKinematics(r, Pose::Identity()), d0.tool_roll.joints, s, capped.orientation_turn);
  double lowest = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < cap.size(); ++i) {
    if (std::isinf(cap[i]))
      EXPECT_TRUE(std::isinf(d1.speed.orientation_turn_limit_mm_s[i])) << i;
    else
      EXPECT_NEAR(d1.speed.orientation_turn_limit_mm_s[i], cap[i], 1e-6 * cap[i]) << i;
    const double v = std::min(d0.speed.speed_limit_mm_s[i], cap[i]);
    EXPECT_NEAR(d1.speed.speed_limit_mm_s[i], v, 1e-6 * v) << i;
    lowest = std::min(lowest, v);
  }
  EXPECT_NEAR(d1.result.min_speed_mm_s, lowest, 1e-6 * lowest);
  EXPECT_NEAR(-d1.result.objective, lowest, 1e-6 * lowest);
  EXPECT_LE(d1.result.min_speed_mm_s, d0.result.min_speed_mm_s);
  // The cap binds somewhere on curve 1 at this roll (its normal turns up to 0.65 deg/mm near the end).
  EXPECT_LT(cap.minCoeff(), d0.speed.speed_limit_mm_s.maxCoeff());
  // cap_speed_limits names its problems; a bad budget is named by the options.
  SpeedLimitProfile p = d0.speed;
  EXPECT_THROW(cap_speed_limits(p, cap.head(3)), InvalidInputError);
  Eigen::VectorXd nan_cap = cap;
  nan_cap[5] = std::nan("");
  EXPECT_THROW(cap_speed_limits(p, nan_cap), InvalidInputError);
  PlacementOptions bad;
  bad.orientation_turn = OrientationTurnBudget{20.0, 0.88, 5.0, 4.0};
  try {
    PlacementProblem(r, tool, P, N, bad);
    ADD_FAILURE() << "a window wider than half a move was accepted";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("PlacementOptions: orientation turn budget: window_mm"), std::string::npos)
        << e.what();
  }
}
