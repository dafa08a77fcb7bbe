// Primitive fitting: exact single-primitive errors against brute-force distances to finely sampled
// primitives, greedy fitting (thresholds, continuity, maximal reach of every segment, one primitive for
// a line / an arc), the equally spaced baseline, extensions, program contents (ABB and FANUC), bad
// input; on a resolved curve 1 and on the RobotStudio blade recording; and fitted programs run through
// the controller emulator at v50 / z1 (reference path and servo-model execution).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "curvetrack/configuration.hpp"
#include "curvetrack/curve_library.hpp"
#include "curvetrack/error.hpp"
#include "curvetrack/fitting/equal_spacing.hpp"
#include "curvetrack/fitting/extension.hpp"
#include "curvetrack/fitting/greedy_fitting.hpp"
#include "curvetrack/fitting/primitive_fit.hpp"
#include "curvetrack/controller/controller.hpp"
#include "curvetrack/kinematics.hpp"
#include "curvetrack/metrics.hpp"
#include "curvetrack/redundancy/tool_roll.hpp"

#include "test_paths.hpp"
#include "test_support.hpp"

using namespace curvetrack;
using namespace curvetrack::fitting;

namespace {

const std::vector<std::string> kSearch = {CURVETRACK_SOURCE_DIR "/robots"};
constexpr double kDeg = M_PI / 180.0;

const RobotModel& abb() {
  static const RobotModel r = RobotModel::load("abb_irb6640_180_255", kSearch);
  return r;
}
Pose gun() { return abb().tool("paint_gun").flange_T_tcp; }

ResolvedPath curve1_path(int points) { return curvetrack::testing::curve1_baseline_like(abb(), gun(), points); }

const ResolvedPath& curve1_5000() {
  static const ResolvedPath p = curve1_path(5000);
  return p;
}

// Joints for a sequence of TCP poses by IK, nearest the previous solution.
JointArray joints_along(const std::vector<Pose>& poses, const RobotModel& robot = abb()) {
  const InverseKinematics ik(robot, robot.tool("paint_gun").flange_T_tcp);
  JointArray Q(static_cast<Eigen::Index>(poses.size()), 6);
  Vector6d seed = ik.on_branch(poses[0], IkBranch{}).q;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    seed = ik.nearest(poses[i], seed).q;
    Q.row(static_cast<Eigen::Index>(i)) = seed.transpose();
  }
  return Q;
}

Pose pose_at(const Eigen::Vector3d& p, const Eigen::Matrix3d& R) {
  Pose T = Pose::Identity();
  T.linear() = R;
  T.translation() = p;
  return T;
}

// A tool orientation pointing forwards (+x) with its x axis down, reachable in front of the robot.
Eigen::Matrix3d forward_tool() {
  Eigen::Matrix3d R;
  R.col(2) = Eigen::Vector3d::UnitX();
  R.col(0) = -Eigen::Vector3d::UnitZ();
  R.col(1) = R.col(2).cross(R.col(0));
  return R;
}

ResolvedPath from_poses(const std::vector<Pose>& poses, const RobotModel& robot = abb()) {
  ResolvedPath rp;
  const Eigen::Index n = static_cast<Eigen::Index>(poses.size());
  rp.positions_mm.resize(n, 3);
  rp.normals.resize(n, 3);
  for (Eigen::Index i = 0; i < n; ++i) {
    rp.positions_mm.row(i) = poses[static_cast<std::size_t>(i)].translation().transpose();
    rp.normals.row(i) = poses[static_cast<std::size_t>(i)].linear().col(2).transpose();
  }
  rp.joints_rad = joints_along(poses, robot);
  return rp;
}

// Brute-force errors of a fit: distance to a polyline of M samples of the primitive, normal error at the
// nearest sample's interpolated tool z.
void brute_force(const PathFitter& F, const PrimitiveFit& f, int M, double& max_pos, double& max_nrm) {
  std::vector<Eigen::Vector3d> X(M + 1), Z(M + 1);
  const Eigen::AngleAxisd aa(Eigen::Matrix3d(f.start.rotation.transpose() * f.finish.rotation));
  for (int k = 0; k <= M; ++k) {
    const double t = static_cast<double>(k) / M;
    Eigen::Matrix3d R = f.start.rotation * Eigen::AngleAxisd(t * aa.angle(), aa.axis()).toRotationMatrix();
    if (f.type == MotionType::MoveL) {
      X[k] = f.start.position_mm + t * (f.finish.position_mm - f.start.position_mm);
    } else if (f.type == MotionType::MoveC) {
      const Eigen::Vector3d u = (f.start.position_mm - f.centre_mm).normalized(), w = f.axis.cross(u);
      X[k] = f.centre_mm + f.radius_mm * (std::cos(t * f.sweep_rad) * u + std::sin(t * f.sweep_rad) * w);
    } else {
      Eigen::Vector3d p;
      F.fk(f.start.joints_rad + t * (f.finish.joints_rad - f.start.joints_rad), p, R);
      X[k] = p;
    }
    Z[k] = R.col(2);
  }
  max_pos = max_nrm = 0;
  for (Eigen::Index i = f.begin; i <= f.end; ++i) {
    const Eigen::Vector3d p = F.path().positions_mm.row(i).transpose();
    double best = INFINITY;
    int bk = 0;
    for (int k = 0; k <= M; ++k) {
      const double d = (X[k] - p).norm();
      if (d < best) {
        best = d;
        bk = k;
      }
    }
    max_pos = std::max(max_pos, best);
    max_nrm = std::max(max_nrm, angle_between(Z[bk], F.path().normals.row(i).transpose()));
  }
}

void check_chain(const PathFitter& F, const FitResult& r, const FitThresholds& thr) {
  ASSERT_FALSE(r.fits.empty());
  EXPECT_EQ(r.fits.front().begin, 0);
  EXPECT_EQ(r.fits.back().end, F.size() - 1);
  for (std::size_t k = 0; k < r.fits.size(); ++k) {
    const PrimitiveFit& f = r.fits[k];
    EXPECT_LE(f.max_position_error_mm, thr.max_position_error_mm) << "segment " << k;
    EXPECT_LE(f.max_normal_error_rad, thr.max_normal_error_rad) << "segment " << k;
    if (k > 0) {
      EXPECT_EQ(f.begin, r.fits[k - 1].end) << "segment " << k;
      EXPECT_LT((f.start.position_mm - r.fits[k - 1].finish.position_mm).norm(), 1e-12) << "segment " << k;
      EXPECT_LT((f.start.rotation - r.fits[k - 1].finish.rotation).norm(), 1e-12) << "segment " << k;
    }
  }
  EXPECT_LE(r.report.max_position_error_mm, thr.max_position_error_mm);
  EXPECT_LE(r.report.max_normal_error_rad, thr.max_normal_error_rad);
  EXPECT_TRUE(r.report.position_error_mm.allFinite());
  EXPECT_EQ(static_cast<std::size_t>(r.report.movel_count + r.report.movec_count + r.report.movej_count),
            r.fits.size());
  EXPECT_EQ(r.program.primitives.size(), r.fits.size() + 1);
}


}  // namespace

TEST(FittingPrimitive, ErrorsMatchBruteForceForEveryType) {
  const PathFitter F(abb(), gun(), curve1_5000());
  // A fixed start a little off the curve, as after a previous fit.
  PathState st = F.state_at(1000);
  st.position_mm += Eigen::Vector3d(0.01, -0.005, 0.008);
  for (MotionType type : {MotionType::MoveL, MotionType::MoveC, MotionType::MoveJ}) {
    for (const PathState* start : std::vector<const PathState*>{nullptr, &st}) {
      PrimitiveFit f = F.fit(type, 1000, 1400, start);
      ASSERT_TRUE(f.valid) << to_string(type) << ": " << f.reason;
      ASSERT_TRUE(F.measure(f));
      EXPECT_TRUE(f.measured);
      double bp, bn;
      brute_force(F, f, 200000, bp, bn);
      // The brute-force polyline's sampling adds at most (length / M) / 2 to a distance.
      EXPECT_NEAR(f.max_position_error_mm, bp, 2e-3) << to_string(type);
      EXPECT_NEAR(f.max_normal_error_rad, bn, 1e-4) << to_string(type);
      EXPECT_GT(f.max_position_error_mm, 1e-4) << to_string(type);  // a real curved stretch, not trivially 0
      if (start) {
        EXPECT_LT((f.start.position_mm - st.position_mm).norm(), 1e-12);
      }
    }
  }
}

TEST(FittingPrimitive, AbortStopsAtTheFirstPointAboveTheThreshold) {
  const PathFitter F(abb(), gun(), curve1_5000());
  PrimitiveFit f = F.fit(MotionType::MoveL, 0, 1500, nullptr);
  ASSERT_TRUE(f.valid);
  PrimitiveFit full = f;
  F.measure(full);
  FitThresholds thr;
  thr.max_normal_error_rad = M_PI;
  thr.max_position_error_mm = 0.5 * full.max_position_error_mm;
  EXPECT_FALSE(F.measure(f, &thr));
  EXPECT_FALSE(f.measured);
  EXPECT_GT(f.max_position_error_mm, thr.max_position_error_mm);
  thr.max_position_error_mm = 2.0 * full.max_position_error_mm;
  EXPECT_TRUE(F.measure(f, &thr));
  EXPECT_DOUBLE_EQ(f.max_position_error_mm, full.max_position_error_mm);
}

TEST(FittingGreedy, LineIsOneMoveLAndArcIsOneMoveC) {
  const Eigen::Matrix3d R = forward_tool();
  const Eigen::Vector3d c0(1800, -300, 900);
  std::vector<Pose> line, arc;
  for (int i = 0; i < 801; ++i) line.push_back(pose_at(c0 + Eigen::Vector3d(0, 0.75 * i, 0.2 * i), R));
  for (int i = 0; i < 801; ++i) {
    const double phi = 0.5 * M_PI * i / 800.0;
    arc.push_back(pose_at(Eigen::Vector3d(1800, 250 * std::cos(phi) - 100, 900 + 250 * std::sin(phi)), R));
  }
  {
    const PathFitter F(abb(), gun(), from_poses(line));
    const FitResult r = fit_greedy(F);
    ASSERT_EQ(r.fits.size(), 1u);
    EXPECT_EQ(r.fits[0].type, MotionType::MoveL);
    EXPECT_LT(r.report.max_position_error_mm, 1e-6);
    EXPECT_LT(r.report.max_normal_error_rad, 1e-6);
    EXPECT_EQ(r.program.primitives[1].type, MotionType::MoveL);
  }
  {
    const PathFitter F(abb(), gun(), from_poses(arc));
    const FitResult r = fit_greedy(F);
    ASSERT_EQ(r.fits.size(), 1u);
    EXPECT_EQ(r.fits[0].type, MotionType::MoveC);
    EXPECT_NEAR(r.fits[0].radius_mm, 250.0, 1e-6);
    EXPECT_NEAR(r.fits[0].sweep_rad, 0.5 * M_PI, 1e-6);
    EXPECT_LT(r.report.max_position_error_mm, 1e-6);
    const Primitive& p = r.program.primitives[1];
    ASSERT_EQ(p.type, MotionType::MoveC);
    // Circle point at mid-arc.
    const Eigen::Vector3d mid(1800, 250 * std::cos(M_PI / 4) - 100, 900 + 250 * std::sin(M_PI / 4));
    EXPECT_LT((p.via->pose->position_mm - mid).norm(), 1e-6);
    // MoveC alone also finds it.
    GreedyOptions oc;
    oc.use_movel = oc.use_movej = false;
    const FitResult rc = fit_greedy(F, oc);
    ASSERT_EQ(rc.fits.size(), 1u);
    EXPECT_EQ(rc.fits[0].type, MotionType::MoveC);
    // Without MoveC the arc needs several MoveL.
    GreedyOptions o;
    o.use_movec = false;
    o.use_movej = false;
    const FitResult rl = fit_greedy(F, o);
    EXPECT_GT(rl.fits.size(), 3u);
    for (const auto& f : rl.fits) EXPECT_EQ(f.type, MotionType::MoveL);
    check_chain(F, rl, o.thresholds);
  }
}

TEST(FittingGreedy, Curve1SegmentsAreMaximalAndWithinThresholds) {
  const PathFitter F(abb(), gun(), curve1_5000());
  GreedyOptions o;
  o.thresholds.max_position_error_mm = 0.05;
  const FitResult r = fit_greedy(F, o);
  check_chain(F, r, o.thresholds);
  // Greedy: no enabled type reaches one point further from the same start.
  for (std::size_t k = 0; k < r.fits.size(); ++k) {
    const PrimitiveFit& f = r.fits[k];
    if (f.end == F.size() - 1) continue;
    const PathState* st = k == 0 ? nullptr : &r.fits[k - 1].finish;
    for (MotionType type : {MotionType::MoveL, MotionType::MoveC, MotionType::MoveJ}) {
      PrimitiveFit g = F.fit(type, f.begin, f.end + 1, st);
      if (!g.valid) continue;
      const bool ok = F.measure(g, &o.thresholds);
      if (type == MotionType::MoveC && g.length_mm < o.min_movec_length_mm) continue;
      EXPECT_FALSE(ok) << "segment " << k << " could reach further as " << to_string(type);
    }
  }
  // The report's per-point errors agree with the fits, and fewer segments than points / 50.
  EXPECT_LT(r.fits.size(), 100u);
  double mx = 0;
  for (const auto& s : r.report.segments) mx = std::max(mx, s.max_position_error_mm);
  EXPECT_DOUBLE_EQ(mx, r.report.max_position_error_mm);
  // A tighter threshold needs more segments.
  GreedyOptions tight = o;
  tight.thresholds.max_position_error_mm = 0.01;
  const FitResult rt = fit_greedy(F, tight);
  check_chain(F, rt, tight.thresholds);
  EXPECT_GT(rt.fits.size(), r.fits.size());
}

TEST(FittingGreedy, OrientationRateDeviationBoundsTheRateJumps) {
  // The path's own rate: a line along +y turning about the tool z at a constant 0.01 rad/mm.
  {
    std::vector<Pose> poses;
    for (int i = 0; i <= 400; ++i)
      poses.push_back(pose_at(Eigen::Vector3d(1800.0, -100.0 + 0.5 * i, 900.0),
                              forward_tool() * Eigen::AngleAxisd(0.01 * 0.5 * i, Eigen::Vector3d::UnitZ()).toRotationMatrix()));
    const PathFitter L(abb(), gun(), from_poses(poses));
    for (Eigen::Index i : {Eigen::Index(0), Eigen::Index(3), Eigen::Index(200), Eigen::Index(400)}) {
      const Eigen::Vector3d expect = 0.01 * (forward_tool() * Eigen::Vector3d::UnitZ());
      EXPECT_LT((L.path_orientation_rate(i) - expect).norm(), 1e-6) << "point " << i;
    }
    PrimitiveFit f = L.fit(MotionType::MoveL, 0, 400, nullptr);
    L.measure(f);
    EXPECT_LT(f.orientation_rate_deviation_rad_mm, 1e-6);
  }
  const PathFitter F(abb(), gun(), curve1_5000());
  GreedyOptions o;
  o.thresholds.max_position_error_mm = 0.05;
  o.use_movej = false;  // MoveJ has no slerp rate (exempt): the bound is on MoveL / MoveC junctions
  const FitResult free_fit = fit_greedy(F, o);
  const double jump0 = free_fit.report.max_orientation_rate_jump_rad_mm;
  ASSERT_GT(jump0, 0.0);
  GreedyOptions lim = o;
  lim.thresholds.max_orientation_rate_deviation_rad_mm = jump0 / 8;
  const FitResult r = fit_greedy(F, lim);
  check_chain(F, r, lim.thresholds);
  EXPECT_GT(r.fits.size(), free_fit.fits.size());
  EXPECT_LT(r.report.max_orientation_rate_jump_rad_mm, 0.5 * jump0);
  const double J = lim.thresholds.max_orientation_rate_deviation_rad_mm;
  const auto long_enough = [&](const PrimitiveFit& f) {
    return F.arc_length_mm()[f.end] - F.arc_length_mm()[f.begin] >= 2 * kPathRateHalfWindowMm;
  };
  int bounded = 0;
  for (std::size_t k = 0; k < r.fits.size(); ++k) {
    const PrimitiveFit& f = r.fits[k];
    if (!long_enough(f)) continue;
    EXPECT_LE(f.orientation_rate_deviation_rad_mm, J) << "segment " << k;
    if (k + 1 < r.fits.size() && long_enough(r.fits[k + 1])) {
      // Each rate within J of the path's rate at the shared waypoint: the jump is within 2 J.
      EXPECT_LE(r.report.segments[k].orientation_rate_jump_rad_mm, 2 * J + 1e-12) << "waypoint " << k;
      ++bounded;
    }
  }
  EXPECT_GT(bounded, 10);
  // A limit the path's own rate changes cannot meet everywhere is not a crash: the fit still advances.
  lim.thresholds.max_orientation_rate_deviation_rad_mm = 1e-9;
  const FitResult tiny = fit_greedy(F, lim);
  EXPECT_EQ(tiny.fits.back().end, F.size() - 1);
}

TEST(FittingGreedy, ProgramWaypointsMatchTheFitsAndConfigurations) {
  const PathFitter F(abb(), gun(), curve1_5000());
  const FitResult r = fit_greedy(F);
  const Program& p = r.program;
  EXPECT_NO_THROW(p.validate());
  EXPECT_EQ(p.robot, "abb_irb6640_180_255");
  ASSERT_TRUE(p.tool_frame);
  EXPECT_EQ(p.primitives[0].type, MotionType::MoveJ);
  EXPECT_TRUE(p.primitives.back().zone.is_fine());
  Kinematics kdl(abb(), gun());
  const InverseKinematics ik(abb(), gun());
  for (std::size_t k = 0; k < p.primitives.size(); ++k) {
    const Target& t = p.primitives[k].target;
    ASSERT_TRUE(t.joints_rad && t.pose && t.confdata) << "primitive " << k;
    const Pose T = kdl.fk(*t.joints_rad);
    EXPECT_LT((T.translation() - t.pose->position_mm).norm(), 1e-6) << "primitive " << k;
    EXPECT_LT(angle_between(T.linear().col(2), t.pose->to_pose().linear().col(2)), 1e-6) << "primitive " << k;
    EXPECT_TRUE(*t.confdata == abb_confdata(ik, *t.joints_rad)) << "primitive " << k;
    if (k > 0) {
      const PrimitiveFit& f = r.fits[k - 1];
      EXPECT_LT((t.pose->position_mm - f.finish.position_mm).norm(), 1e-9);
      // Same configuration as the resolved path at the segment end.
      EXPECT_TRUE(*t.confdata == abb_confdata(ik, F.path().joints_rad.row(f.end).transpose())) << "primitive " << k;
      EXPECT_LT((*t.joints_rad - F.path().joints_rad.row(f.end).transpose()).cwiseAbs().maxCoeff(), 0.05);
    }
  }
  // JSON round trip keeps it.
  EXPECT_EQ(program_from_json(program_to_json(p)), p);
}

TEST(FittingGreedy, ShortSegmentsAreMergedWhenAsked) {
  const PathFitter F(abb(), gun(), curve1_5000());
  GreedyOptions o;
  const FitResult r = fit_greedy(F, o);
  double shortest = INFINITY;
  for (const auto& f : r.fits) shortest = std::min(shortest, f.length_mm);
  ASSERT_LT(shortest, 8.0) << "no short segment to merge: the test would not exercise the merge";
  o.min_segment_length_mm = 8.0;
  const FitResult m = fit_greedy(F, o);
  EXPECT_LT(m.fits.size(), r.fits.size());
  EXPECT_EQ(m.fits.front().begin, 0);
  EXPECT_EQ(m.fits.back().end, F.size() - 1);
  for (std::size_t k = 0; k < m.fits.size(); ++k) {
    const PrimitiveFit& f = m.fits[k];
    EXPECT_GE(f.length_mm, 8.0) << "segment " << k;
    // The report flags what exceeds the thresholds after the merge.
    const bool ok = f.max_position_error_mm <= o.thresholds.max_position_error_mm &&
                    f.max_normal_error_rad <= o.thresholds.max_normal_error_rad;
    EXPECT_EQ(m.report.segments[k].within_thresholds, ok) << "segment " << k;
    EXPECT_DOUBLE_EQ(m.report.segments[k].max_position_error_mm, f.max_position_error_mm) << "segment " << k;
    if (k > 0) {
      EXPECT_EQ(f.begin, m.fits[k - 1].end) << "segment " << k;
      EXPECT_LT((f.start.position_mm - m.fits[k - 1].finish.position_mm).norm(), 1e-12) << "segment " << k;
      EXPECT_LT((f.start.rotation - m.fits[k - 1].finish.rotation).norm(), 1e-12) << "segment " << k;
    }
  }
  // Merging a 5 mm tail costs little here.
  EXPECT_LT(m.report.max_position_error_mm, 3.0 * o.thresholds.max_position_error_mm);
  EXPECT_NO_THROW(m.program.validate());
  o.min_segment_length_mm = -1.0;
  EXPECT_THROW(fit_greedy(F, o), InvalidInputError);
}

TEST(FittingEqualSpacing, BreakpointsAndExactErrors) {
  const PathFitter F(abb(), gun(), curve1_5000());
  const FitResult r = fit_equal_spacing(F, 30);
  ASSERT_EQ(r.fits.size(), 30u);
  for (std::size_t k = 0; k < 30; ++k) {
    EXPECT_EQ(r.fits[k].begin, static_cast<Eigen::Index>(k * 4999 / 30));
    EXPECT_EQ(r.fits[k].end, static_cast<Eigen::Index>((k + 1) * 4999 / 30));
    EXPECT_LT((r.fits[k].finish.position_mm - F.path().positions_mm.row(r.fits[k].end).transpose()).norm(), 1e-12);
  }
  // Every point's error is its distance to the chord it belongs to.
  double mx = 0;
  for (const auto& f : r.fits) {
    const Eigen::Vector3d a = f.start.position_mm, b = f.finish.position_mm;
    for (Eigen::Index i = f.begin; i <= f.end; ++i) {
      const Eigen::Vector3d p = F.path().positions_mm.row(i).transpose();
      const double t = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
      mx = std::max(mx, (p - a - t * (b - a)).norm());
    }
  }
  EXPECT_NEAR(r.report.max_position_error_mm, mx, 1e-12);
  // Greedy fitting reaches a far smaller error with the same number of segments.
  GreedyOptions o;
  o.thresholds.max_position_error_mm = 0.1 * r.report.max_position_error_mm;
  const FitResult g = fit_greedy(F, o);
  EXPECT_LE(g.fits.size(), 30u);
  // The smallest N for a threshold: N meets it, N - 1 does not.
  FitThresholds thr;
  thr.max_position_error_mm = 0.5;
  const FitResult rn = fit_equal_spacing_for(F, thr);
  const Eigen::Index n = static_cast<Eigen::Index>(rn.fits.size());
  EXPECT_LE(rn.report.max_position_error_mm, 0.5);
  EXPECT_LE(rn.report.max_normal_error_rad, thr.max_normal_error_rad);
  ASSERT_GT(n, 1);
  for (Eigen::Index m = 1; m < n; ++m) {
    const FitResult rm = fit_equal_spacing(F, m);
    EXPECT_TRUE(rm.report.max_position_error_mm > 0.5 || rm.report.max_normal_error_rad > thr.max_normal_error_rad) << m;
  }
  thr.max_position_error_mm = 1e-9;
  EXPECT_THROW(fit_equal_spacing_for(F, thr, 20), UnreachableError);
  EXPECT_THROW(fit_equal_spacing(F, 0), InvalidInputError);
  EXPECT_THROW(fit_equal_spacing(F, 5000), InvalidInputError);
}

TEST(FittingExtension, ExtendsAlongLineArcAndJointPath) {
  const Eigen::Matrix3d R = forward_tool();
  std::vector<Pose> arc;
  for (int i = 0; i < 801; ++i) {
    const double phi = 0.5 * M_PI * i / 800.0;
    arc.push_back(pose_at(Eigen::Vector3d(1800, 250 * std::cos(phi) - 100, 900 + 250 * std::sin(phi)), R));
  }
  const PathFitter Fa(abb(), gun(), from_poses(arc));
  const FitResult ra = fit_greedy(Fa);
  ASSERT_EQ(ra.program.primitives.size(), 2u);
  const Program ea = extend_program(ra.program, abb(), gun(), ExtensionOptions{50.0, 80.0});
  const Eigen::Vector3d c(1800, -100, 900);
  const Eigen::Vector3d s = ea.primitives[0].target.pose->position_mm, e = ea.primitives[1].target.pose->position_mm;
  const Eigen::Vector3d v = ea.primitives[1].via->pose->position_mm;
  EXPECT_NEAR((s - c).norm(), 250.0, 1e-6);
  EXPECT_NEAR((e - c).norm(), 250.0, 1e-6);
  EXPECT_NEAR((v - c).norm(), 250.0, 1e-6);
  EXPECT_NEAR(arc_length_mm(s, v, e), 0.5 * M_PI * 250.0 + 130.0, 1e-6);
  EXPECT_NEAR(arc_length_mm(s, v, ra.program.primitives[1].target.pose->position_mm), 0.5 * M_PI * 250.0 + 50.0, 1e-6);
  // The start MoveJ moved with the start; joints consistent with the poses.
  Kinematics kdl(abb(), gun());
  EXPECT_LT((kdl.fk(*ea.primitives[0].target.joints_rad).translation() - s).norm(), 1e-6);
  EXPECT_LT((kdl.fk(*ea.primitives[1].target.joints_rad).translation() - e).norm(), 1e-6);

  // Curve 1: MoveL / MoveJ ends extended by the requested TCP length.
  const PathFitter F(abb(), gun(), curve1_5000());
  for (bool movej : {false, true}) {
    GreedyOptions o;
    o.use_movec = false;
    o.use_movel = !movej;
    o.use_movej = movej;
    o.thresholds.max_position_error_mm = 0.1;
    const FitResult r = fit_greedy(F, o);
    const Program ext = extend_program(r.program, abb(), gun());

    const auto n = r.program.primitives.size();
    ASSERT_EQ(ext.primitives.size(), n);
    const Eigen::Vector3d s0 = r.program.primitives[0].target.pose->position_mm;
    const Eigen::Vector3d s1 = ext.primitives[0].target.pose->position_mm;
    const Eigen::Vector3d e0 = r.program.primitives[n - 1].target.pose->position_mm;
    const Eigen::Vector3d e1 = ext.primitives[n - 1].target.pose->position_mm;
    const Eigen::Vector3d first_end = r.program.primitives[1].target.pose->position_mm;
    const Eigen::Vector3d last_start = r.program.primitives[n - 2].target.pose->position_mm;
    if (!movej) {
      EXPECT_NEAR((s1 - s0).norm(), 100.0, 1e-6);
      EXPECT_NEAR((s1 - s0).normalized().dot((s0 - first_end).normalized()), 1.0, 1e-9);
      EXPECT_NEAR((e1 - e0).norm(), 100.0, 1e-6);
      EXPECT_NEAR((e1 - e0).normalized().dot((e0 - last_start).normalized()), 1.0, 1e-9);
    } else {
      // TCP length of the added joint-space stretch (the joint line's TCP speed is nearly uniform).
      auto tcp_len = [&](const Vector6d& qa, const Vector6d& qb) {
        double len = 0;
        Eigen::Vector3d prev = kdl.fk(qa).translation();
        for (int k = 1; k <= 2000; ++k) {
          const Eigen::Vector3d p = kdl.fk(qa + (k / 2000.0) * (qb - qa)).translation();
          len += (p - prev).norm();
          prev = p;
        }
        return len;
      };
      EXPECT_NEAR(tcp_len(*ext.primitives[0].target.joints_rad, *r.program.primitives[0].target.joints_rad), 100.0, 0.01);
      EXPECT_NEAR(tcp_len(*r.program.primitives[n - 1].target.joints_rad, *ext.primitives[n - 1].target.joints_rad), 100.0, 0.01);
      EXPECT_EQ(ext.primitives[1].type, MotionType::MoveJ);
    }
    // Far beyond the reach: unreachable, naming the primitive.
    try {
      extend_program(r.program, abb(), gun(), ExtensionOptions{0.0, 5000.0});
      ADD_FAILURE() << "expected UnreachableError";
    } catch (const UnreachableError& e) {
      EXPECT_NE(std::string(e.what()).find("primitive " + std::to_string(n - 1)), std::string::npos) << e.what();
    }
    // Interior waypoints are untouched.
    for (std::size_t k = 1; k + 1 < n; ++k) EXPECT_EQ(ext.primitives[k], r.program.primitives[k]) << k;
  }
  EXPECT_THROW(extend_program(Program(), abb(), gun()), InvalidInputError);
  EXPECT_THROW(extend_program(ra.program, abb(), gun(), ExtensionOptions{-1.0, 0.0}), InvalidInputError);
  // An arc extended to a full turn has no circle point.
  EXPECT_THROW(extend_program(ra.program, abb(), gun(), ExtensionOptions{0.0, 1500.0}), InvalidInputError);
}

TEST(FittingGreedy, TwoAndThreePointPaths) {
  const Eigen::Matrix3d R = forward_tool();
  for (int n : {2, 3}) {
    std::vector<Pose> poses;
    for (int i = 0; i < n; ++i) poses.push_back(pose_at(Eigen::Vector3d(1800, 10.0 * i, 900 + 0.01 * i * i), R));
    const PathFitter F(abb(), gun(), from_poses(poses));
    const FitResult r = fit_greedy(F);
    ASSERT_EQ(r.fits.size(), 1u) << n;
    EXPECT_EQ(r.fits[0].end, n - 1);
    EXPECT_LE(r.report.max_position_error_mm, 0.02);
  }
}

TEST(FittingInput, BadInputIsRejectedWithNames) {
  ResolvedPath rp = curve1_5000();
  rp.joints_rad.conservativeResize(100, 6);
  EXPECT_THROW(PathFitter(abb(), gun(), rp), InvalidInputError);
  rp = curve1_5000();
  rp.positions_mm(17, 1) = NAN;
  try {
    PathFitter bad(abb(), gun(), rp);
    ADD_FAILURE() << "expected InvalidInputError";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("row 17"), std::string::npos) << e.what();
  }
  rp = curve1_5000();
  rp.positions_mm.row(9) = rp.positions_mm.row(8);
  try {
    PathFitter bad(abb(), gun(), rp);
    ADD_FAILURE() << "expected InvalidInputError";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("row 9"), std::string::npos) << e.what();
  }
  const PathFitter F(abb(), gun(), curve1_5000());
  GreedyOptions o;
  o.thresholds.max_position_error_mm = -1;
  EXPECT_THROW(fit_greedy(F, o), InvalidInputError);
  for (double bad : {0.0, -1e-3, double(NAN)}) {
    o = GreedyOptions();
    o.thresholds.max_orientation_rate_deviation_rad_mm = bad;
    try {
      fit_greedy(F, o);
      ADD_FAILURE() << "expected InvalidInputError for " << bad;
    } catch (const InvalidInputError& e) {
      EXPECT_NE(std::string(e.what()).find("max_orientation_rate_deviation_rad_mm"), std::string::npos) << e.what();
    }
  }
  o = GreedyOptions();
  o.use_movel = o.use_movec = o.use_movej = false;
  EXPECT_THROW(fit_greedy(F, o), InvalidInputError);
  EXPECT_THROW(F.fit(MotionType::MoveL, 10, 10, nullptr), InvalidInputError);
  EXPECT_THROW(F.fit(MotionType::MoveL, 10, 5000, nullptr), InvalidInputError);
  PrimitiveFit inv = F.fit(MotionType::MoveC, 10, 11, nullptr);
  EXPECT_FALSE(inv.valid);
  EXPECT_THROW(F.measure(inv), InvalidInputError);
}

TEST(FittingRsdata, BladeRecordingFitsWithFewPrimitives) {
  const std::string dir = CURVETRACK_SHARED_DIR "/rsdata/blade";
  CURVETRACK_SKIP_WITHOUT_SHARED();
  ASSERT_TRUE(std::filesystem::exists(dir + "/curve_js.csv")) << dir;
  const ResolvedPath rp = ResolvedPath::read(dir);
  const Eigen::Index n = rp.positions_mm.rows();
  const Pose tool = pose_from_quaternion(Eigen::Vector3d(75, 0, 493.30127019), Eigen::Vector4d(0.9659258, 0, 0.2588190, 0));
  const PathFitter F(abb(), tool, rp);
  // The recording's joints track its path (the resolved-path contract).
  Eigen::Vector3d p;
  Eigen::Matrix3d R;
  F.fk(rp.joints_rad.row(n / 2).transpose(), p, R);
  EXPECT_LT((p - rp.positions_mm.row(n / 2).transpose()).norm(), 0.05);
  GreedyOptions o;
  o.thresholds.max_position_error_mm = 0.1;
  const FitResult r = fit_greedy(F, o);
  check_chain(F, r, o.thresholds);
  EXPECT_LT(r.fits.size(), 40u);
  const FitResult eq = fit_equal_spacing(F, static_cast<Eigen::Index>(r.fits.size()));
  EXPECT_GT(eq.report.max_position_error_mm, r.report.max_position_error_mm);
}

namespace {

// The greedy program at v50 / z1 for a position threshold (mm), with or without the widened
// orientation zones.
FitResult fit_v50_z1(const PathFitter& F, double thr, bool smooth_orientation = true) {
  GreedyOptions o;
  o.thresholds.max_position_error_mm = thr;
  o.program.speed = abb_speed("v50");
  o.program.zone = abb_zone("z1");
  o.program.smooth_orientation = smooth_orientation;
  return fit_greedy(F, o);
}

// Runs the greedy program of curve 1 at v50 / z1 through the emulator and compares the executed max
// position error with the fit's.
void check_low_speed_execution(const PathFitter& F, bool dynamics) {
  for (double thr : {0.02, 0.1}) {
    const FitResult r = fit_v50_z1(F, thr);
    const controller::Controller ctl(abb(), gun(), controller::ControllerProfile::for_robot(abb()));
    controller::EmulationOptions eo;
    eo.dynamics = dynamics;
    // Extended at both ends (as the programs are run) so that start and stop lie off the curve.
    const Program prog = extend_program(r.program, abb(), gun(), ExtensionOptions{20.0, 20.0});
    const controller::EmulationResult run = ctl.run(prog, eo);
    Eigen::VectorXd t(static_cast<Eigen::Index>(run.t.size()));
    for (Eigen::Index i = 0; i < t.size(); ++i) t[i] = run.t[static_cast<std::size_t>(i)];
    const TrackingEvaluator ev(F.path().positions_mm, F.path().normals);
    Kinematics kin(abb(), gun());
    const TrackingReport rep = ev.evaluate(kin, t, run.q);
    EXPECT_NEAR(rep.summary.max_position_error_mm, r.report.max_position_error_mm, 0.05)
        << "threshold " << thr << " mm, dynamics " << dynamics << ": worst executed sample at s = "
        << rep.summary.worst_position.s_mm << " mm";
    // The reference reproduces the fit's normal error; the servo model adds its wrist deflection
    // (about 0.5 deg at v50 on the blade), far inside the 3 deg specification.
    EXPECT_NEAR(rep.summary.max_normal_error_rad, r.report.max_normal_error_rad, dynamics ? 0.02 : 1e-3)
        << "threshold " << thr;
    // It really ran the curve at about v50.
    const double length = F.arc_length_mm()[F.size() - 1];
    EXPECT_GT(rep.summary.counted_samples, 0.9 * length / 50.0 / 0.004);
    EXPECT_NEAR(rep.summary.mean_speed_mm_s, 50.0, 2.5);
    EXPECT_NEAR(rep.summary.counted_path_length_mm, length, 5.0);
  }
}

}  // namespace

// The controller's reference path (vendor semantics, corner zones, MoveC circle points, time law; no
// servo model) of a fitted program.
TEST(FittingEmulator, ReferencePathShowsThePredictedError) {
  check_low_speed_execution(PathFitter(abb(), gun(), curve1_5000()), false);
}

// With the servo model, on the RobotStudio blade recording's own resolved path: the executed max error
// is the predicted one (0.0225 vs 0.0198 mm, 0.0969 vs 0.0996 mm); without the widened orientation
// zones it is 0.23 / 0.30 mm.  (On curve 1 the servo model's deflection under the path's own joint
// accelerations adds 0.04-0.08 mm at v50 whatever the fit: see bench/fitting.py.)
TEST(FittingEmulator, ServoModelShowsThePredictedErrorOnTheRecordedBlade) {
  CURVETRACK_SKIP_WITHOUT_SHARED();
  const std::string dir = CURVETRACK_SHARED_DIR "/rsdata/blade";
  ASSERT_TRUE(std::filesystem::exists(dir + "/curve_js.csv")) << dir;
  check_low_speed_execution(PathFitter(abb(), gun(), ResolvedPath::read(dir)), true);
}


namespace {

// Largest |q''| per joint (rad/s^2) of the controller's reference over the counted part of a run of
// `p` (second differences on the 4 ms log grid).
Vector6d reference_joint_acceleration(const PathFitter& F, const Program& p) {
  const controller::Controller ctl(abb(), gun(), controller::ControllerProfile::for_robot(abb()));
  controller::EmulationOptions eo;
  eo.dynamics = false;
  const controller::EmulationResult run = ctl.run(extend_program(p, abb(), gun(), ExtensionOptions{20.0, 20.0}), eo);
  Eigen::VectorXd t(static_cast<Eigen::Index>(run.t.size()));
  for (Eigen::Index i = 0; i < t.size(); ++i) t[i] = run.t[static_cast<std::size_t>(i)];
  Kinematics kin(abb(), gun());
  const TrackingReport rep = TrackingEvaluator(F.path().positions_mm, F.path().normals).evaluate(kin, t, run.q_reference);
  const double dt = run.sample_period_s;
  Vector6d a = Vector6d::Zero();
  for (Eigen::Index i = 1; i + 1 < run.q_reference.rows(); ++i) {
    if (!rep.samples.counted[i]) continue;
    const Vector6d d2 = (run.q_reference.row(i + 1) - 2.0 * run.q_reference.row(i) + run.q_reference.row(i - 1)).transpose();
    a = a.cwiseMax(d2.cwiseAbs() / (dt * dt));
  }
  return a;
}

}  // namespace

// Servo-independent form of the low-speed check: the reference of a fitted program has no joint
// acceleration pulses at its waypoints, i.e. its joint accelerations at v50 / z1 stay of the order of
// the resolved path's own (v^2 |d^2q/ds^2|, over +-5 mm), not the pulses that orientation-rate jumps
// blended within z1's +-0.2 mm orientation zone give (smooth_orientation off: 20-40x).
TEST(FittingEmulator, ReferenceHasNoJointAccelerationPulsesAtWaypoints) {
  const PathFitter F(abb(), gun(), curve1_5000());
  const double v = 50.0;
  Vector6d natural = Vector6d::Zero();
  {
    const JointArray& Q = F.path().joints_rad;
    const Eigen::VectorXd& s = F.arc_length_mm();
    const Eigen::Index h = 25;  // 5 mm at 5000 points
    for (Eigen::Index i = h; i + h < F.size(); ++i) {
      const double d1 = s[i] - s[i - h], d2 = s[i + h] - s[i];
      const Vector6d dd = (2.0 * ((Q.row(i + h) - Q.row(i)) / d2 - (Q.row(i) - Q.row(i - h)) / d1) / (d1 + d2)).transpose();
      natural = natural.cwiseMax(dd.cwiseAbs() * v * v);
    }
  }
  for (double thr : {0.02, 0.1}) {
    const FitResult r = fit_v50_z1(F, thr);
    // The widened zones: position zone as programmed, orientation zone half the shorter neighbour.
    for (std::size_t k = 0; k + 1 < r.fits.size(); ++k) {
      const Zone& z = r.program.primitives[k + 1].zone;
      EXPECT_EQ(z.pzone_tcp_mm, 1.0) << k;
      EXPECT_NEAR(z.pzone_ori_mm, 0.5 * std::min(r.fits[k].length_mm, r.fits[k + 1].length_mm), 1e-9) << k;
      EXPECT_NEAR(r.report.segments[k].orientation_zone_mm, z.pzone_ori_mm, 1e-12) << k;
      EXPECT_GE(z.zone_ori_deg * kDeg, z.pzone_ori_mm * r.report.segments[k].orientation_rate_rad_mm) << k;
      EXPECT_GE(z.zone_ori_deg * kDeg, z.pzone_ori_mm * r.report.segments[k + 1].orientation_rate_rad_mm) << k;
    }
    EXPECT_TRUE(r.program.primitives.back().zone.is_fine());
    const Vector6d a = reference_joint_acceleration(F, r.program);
    for (int j = 0; j < 6; ++j)
      EXPECT_LT(a[j], 3.0 * natural[j] + 0.05) << "joint " << j + 1 << ", threshold " << thr << " mm";
    // Without the widened orientation zones the same fit has the pulses (the check can fail).
    const FitResult rr = fit_v50_z1(F, thr, false);
    for (std::size_t k = 1; k < rr.program.primitives.size(); ++k)
      EXPECT_EQ(rr.program.primitives[k].zone, k + 1 < rr.program.primitives.size() ? abb_zone("z1") : abb_zone("fine"));
    const Vector6d b = reference_joint_acceleration(F, rr.program);
    EXPECT_GT((b.array() / (3.0 * natural.array() + 0.05)).maxCoeff(), 3.0) << "threshold " << thr;
    // The jumps themselves are the fit's (the zones do not change the geometry).
    EXPECT_DOUBLE_EQ(rr.report.max_orientation_rate_jump_rad_mm, r.report.max_orientation_rate_jump_rad_mm);
    EXPECT_GT(r.report.max_orientation_rate_jump_rad_mm, 0.0);
  }
  ProgramOptions bad;
  bad.orientation_zone_fraction = 0.6;
  EXPECT_THROW(fit_equal_spacing(F, 10, bad), InvalidInputError);
  bad.orientation_zone_fraction = NAN;
  EXPECT_THROW(fit_equal_spacing(F, 10, bad), InvalidInputError);
}


TEST(FittingGreedy, FanucProgramCarriesFanucConfigurationsAndSpeeds) {
  const RobotModel fanuc = RobotModel::load("fanuc_m710ic_70", kSearch);
  const Pose tcp = fanuc.tool("paint_gun").flange_T_tcp;
  std::vector<Pose> arc;
  for (int i = 0; i < 601; ++i) {
    const double phi = 0.6 * M_PI * i / 600.0;
    arc.push_back(pose_at(Eigen::Vector3d(1300, 200 * std::cos(phi), 800 + 200 * std::sin(phi) + 0.05 * i), forward_tool()));
  }
  const PathFitter F(fanuc, tcp, from_poses(arc, fanuc));
  const FitResult r = fit_greedy(F);
  check_chain(F, r, GreedyOptions().thresholds);
  const InverseKinematics ik(fanuc, tcp);
  for (const Primitive& p : r.program.primitives) {
    EXPECT_EQ(p.speed.vendor, Vendor::Fanuc);
    EXPECT_EQ(p.zone.vendor, Vendor::Fanuc);
    ASSERT_TRUE(p.target.fanuc_config && p.target.joints_rad);
    EXPECT_FALSE(p.target.confdata);
    EXPECT_EQ(*p.target.fanuc_config, fanuc_config(ik, *p.target.joints_rad).to_string());
  }
  EXPECT_EQ(r.program.robot, "fanuc_m710ic_70");
}

TEST(FittingResolvedPath, ReadsAFolderAndNamesBadRows) {
  namespace t = curvetrack::testing;
  const auto d = t::scratch_dir("resolved_path");
  t::write_file(d / "curve.csv", "x,y,z,nx,ny,nz\n1000,0,800,0,0,-1\n1000,10,800,0,0,-1\n1000,20,800,0,0,-1\n");
  t::write_file(d / "curve_js.csv", "q1,q2,q3,q4,q5,q6\n0,0.1,0.2,0,0.5,0\n0,0.1,0.2,0,0.5,0.01\n0,0.1,0.2,0,0.5,0.02\n");
  const ResolvedPath rp = ResolvedPath::read(d.string());
  ASSERT_EQ(rp.positions_mm.rows(), 3);
  EXPECT_DOUBLE_EQ(rp.positions_mm(2, 1), 20.0);
  EXPECT_DOUBLE_EQ(rp.normals(1, 2), -1.0);
  EXPECT_DOUBLE_EQ(rp.joints_rad(2, 5), 0.02);
  // One joint row short, a value that is not a number, five columns, a missing file.
  t::write_file(d / "curve_js.csv", "q1,q2,q3,q4,q5,q6\n0,0.1,0.2,0,0.5,0\n0,0.1,0.2,0,0.5,0.01\n");
  EXPECT_CONTAINS(t::message_of([&] { ResolvedPath::read(d.string()); }), "3 points but curve_js.csv 2 joint rows");
  t::write_file(d / "curve_js.csv", "q1,q2,q3,q4,q5,q6\n0,0.1,0.2,0,0.5,0\n0,0.1,x,0,0.5,0.01\n0,0.1,0.2,0,0.5,0.02\n");
  EXPECT_CONTAINS(t::message_of([&] { ResolvedPath::read(d.string()); }), "curve_js.csv:3: a value is not a number");
  t::write_file(d / "curve_js.csv", "q1,q2,q3,q4,q5,q6\n0,0.1,0.2,0,0.5\n0,0.1,0.2,0,0.5,0.01\n0,0.1,0.2,0,0.5,0.02\n");
  EXPECT_CONTAINS(t::message_of([&] { ResolvedPath::read(d.string()); }), "curve_js.csv:2: expected 6 joint values");
  std::filesystem::remove(d / "curve_js.csv");
  EXPECT_CONTAINS(t::message_of([&] { ResolvedPath::read(d.string()); }), "cannot read the joint path");
  std::filesystem::remove_all(d);
}
