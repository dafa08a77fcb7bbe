// Analytic IK: round trips against the KDL forward kinematics on random joint vectors, branch
// labels, singular and unreachable poses, and the structure check.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <set>
#include <sstream>

#include <kdl/chain.hpp>
#include <kdl/frames.hpp>
#include <kdl/joint.hpp>
#include <kdl/segment.hpp>

#include "curvetrack/error.hpp"
#include "curvetrack/inverse_kinematics.hpp"
#include "curvetrack/kinematics.hpp"

using namespace curvetrack;

namespace {

constexpr double kDeg = M_PI / 180.0;

double wrapped(double a) { return std::remainder(a, 2 * M_PI); }

double joint_distance(const Vector6d& a, const Vector6d& b) {
  double d = 0;
  for (int j = 0; j < 6; ++j) d = std::max(d, std::abs(wrapped(a[j] - b[j])));
  return d;
}

double rotation_error(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return std::abs(Eigen::AngleAxisd(a.transpose() * b).angle());
}

Vector6d random_within_limits(const RobotModel& r, std::mt19937& rng) {
  while (true) {
    Vector6d q;
    for (int j = 0; j < 6; ++j)
      q[j] = std::uniform_real_distribution<double>(r.limits().lower[j], r.limits().upper[j])(rng);
    if (r.within_limits(q)) return q;
  }
}

// Common point of the J4 and J5 axes at q = 0 (computed here independently of the solver).
Eigen::Vector3d wrist_centre_at_zero(const RobotModel& r) {
  const ZeroGeometry& z = r.zero_geometry();
  const Eigen::Vector3d a = z.point[3], ha = z.axis[3], b = z.point[4], hb = z.axis[4];
  // Minimise |a + s ha - b - t hb|: 2x2 normal equations.
  Eigen::Matrix2d M;
  M << ha.dot(ha), -ha.dot(hb), ha.dot(hb), -hb.dot(hb);
  const Eigen::Vector2d rhs((b - a).dot(ha), (b - a).dot(hb));
  const Eigen::Vector2d st = M.colPivHouseholderQr().solve(rhs);
  return 0.5 * (a + st[0] * ha + b + st[1] * hb);
}

// |sin| of the elbow angle: 0 when J2, J3 and the wrist centre are aligned.
double elbow_sine(const RobotModel& r, const Vector6d& q) {
  const ZeroGeometry& z = r.zero_geometry();
  const Eigen::Vector3d h2 = z.axis[1];
  Eigen::Vector3d a = z.point[2] - z.point[1];
  Eigen::Vector3d b = Eigen::AngleAxisd(q[2], z.axis[2]) * (wrist_centre_at_zero(r) - z.point[2]);
  a -= a.dot(h2) * h2;
  b -= b.dot(h2) * h2;
  return a.cross(b).norm() / (a.norm() * b.norm());
}

int turn_variants(const RobotModel& r) {
  int n = 1;
  for (int j = 0; j < 6; ++j)
    n *= static_cast<int>(std::floor((r.limits().upper[j] - r.limits().lower[j]) / (2 * M_PI))) + 1;
  return n;
}

struct RoundTripStats {
  int samples = 0, generic = 0, missing_original = 0, bad_pose = 0, outside_limits = 0, too_many = 0,
      label_mismatch = 0, no_solution = 0;
  double worst_joint = 0, worst_pos = 0, worst_rot = 0;
  std::string first_failure;
};

RoundTripStats round_trip(const std::string& robot_name, const std::string& tool, unsigned seed, int samples) {
  const RobotModel robot = RobotModel::load(robot_name);
  Kinematics kin(robot, tool);
  const InverseKinematics ik(robot, tool);
  const int bound = 8 * turn_variants(robot);
  std::mt19937 rng(seed);
  std::vector<IkSolution> sols;
  RoundTripStats st;
  auto fail = [&](const std::string& what, const Vector6d& q) {
    if (!st.first_failure.empty()) return;
    std::ostringstream s;
    s << what << " at q = [" << q.transpose() << "]";
    st.first_failure = s.str();
  };
  for (int i = 0; i < samples; ++i) {
    const Vector6d q = random_within_limits(robot, rng);
    const Pose pose = kin.fk(q);
    const int n = ik.solve(pose, sols);
    ++st.samples;
    if (n == 0) {
      ++st.no_solution;
      fail("no solution", q);
      continue;
    }
    if (n > bound) {
      ++st.too_many;
      fail("too many solutions", q);
    }
    const bool generic = std::abs(std::sin(q[4])) >= 1e-3 && elbow_sine(robot, q) >= 1e-3;
    st.generic += generic;
    double best = 1e9;
    const IkSolution* match = nullptr;
    for (const IkSolution& s : sols) {
      const Pose p = kin.fk(s.q);
      const double pe = (p.translation() - pose.translation()).norm();
      const double re = rotation_error(p.linear(), pose.linear());
      st.worst_pos = std::max(st.worst_pos, pe);
      st.worst_rot = std::max(st.worst_rot, re);
      if (pe > 1e-6 || re > 1e-9) {
        ++st.bad_pose;
        fail("pose not reproduced by " + s.branch.label(), q);
      }
      if (!robot.within_limits(s.q)) {
        ++st.outside_limits;
        fail("solution outside limits", q);
      }
      if (generic && !(ik.branch_of(s.q) == s.branch)) {
        ++st.label_mismatch;
        fail("branch_of disagrees with the label " + s.branch.label(), q);
      }
      const double d = joint_distance(s.q, q);
      if (d < best) {
        best = d;
        match = &s;
      }
    }
    if (generic) {
      st.worst_joint = std::max(st.worst_joint, best);
      if (best > 1e-8) {
        ++st.missing_original;
        fail("original not among the solutions (closest " + std::to_string(best) + " rad)", q);
      } else if (!(match->branch == ik.branch_of(q))) {
        ++st.label_mismatch;
        fail("original's branch differs from its solution's label", q);
      }
    }
  }
  return st;
}

void expect_round_trip(const std::string& robot, const std::string& tool, unsigned seed) {
  const RoundTripStats st = round_trip(robot, tool, seed, 10000);
  SCOPED_TRACE(robot + " / " + tool);
  std::printf("%s / %s: %d poses (%d generic): worst joint error %.2e rad, pose error %.2e mm / %.2e rad\n",
              robot.c_str(), tool.c_str(), st.samples, st.generic, st.worst_joint, st.worst_pos, st.worst_rot);
  EXPECT_EQ(st.samples, 10000);
  EXPECT_GT(st.generic, 9000);
  EXPECT_EQ(st.no_solution, 0);
  EXPECT_EQ(st.missing_original, 0);
  EXPECT_EQ(st.bad_pose, 0);
  EXPECT_EQ(st.outside_limits, 0);
  EXPECT_EQ(st.too_many, 0);
  EXPECT_EQ(st.label_mismatch, 0);
  EXPECT_LE(st.worst_joint, 1e-8);
  EXPECT_LE(st.worst_pos, 1e-6);
  EXPECT_LE(st.worst_rot, 1e-9);
  EXPECT_TRUE(st.first_failure.empty()) << st.first_failure;
}

// The IRB 6640 chain (mm) with the J5 axis moved `wrist_offset` mm off the J4 axis; `j3` sets J3's axis.
KDL::Chain abb_like_chain(double wrist_offset, KDL::Joint::JointType j3 = KDL::Joint::RotY) {
  KDL::Chain c;
  c.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::Fixed), KDL::Frame(KDL::Vector(0, 0, 780))));
  c.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::RotZ), KDL::Frame(KDL::Vector(320, 0, 0))));
  c.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::RotY), KDL::Frame(KDL::Vector(0, 0, 1075))));
  c.addSegment(KDL::Segment(KDL::Joint(j3), KDL::Frame(KDL::Vector(0, 0, 200))));
  c.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::RotX), KDL::Frame(KDL::Vector(1142.5, 0, wrist_offset))));
  c.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::RotY), KDL::Frame(KDL::Vector(200, 0, 0))));
  c.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::RotX), KDL::Frame(KDL::Rotation::RotY(M_PI / 2))));
  return c;
}

Pose nan_pose() {
  Pose p = Pose::Identity();
  p.translation().x() = std::numeric_limits<double>::quiet_NaN();
  return p;
}

}  // namespace

TEST(InverseKinematics, ParametersFromTheUrdf) {
  const InverseKinematics abb(RobotModel::load("abb_irb6640_180_255"));
  EXPECT_NEAR(abb.parameters().shoulder_offset_mm, 320, 1e-9);
  EXPECT_NEAR(abb.parameters().lateral_offset_mm, 0, 1e-9);
  EXPECT_NEAR(abb.parameters().shoulder_height_mm, 780, 1e-9);
  EXPECT_NEAR(abb.parameters().upper_arm_mm, 1075, 1e-9);
  EXPECT_NEAR(abb.parameters().forearm_mm, std::hypot(1142.5, 200), 1e-9);
  EXPECT_NEAR(abb.parameters().wrist_to_flange_mm, 200, 1e-9);
  const InverseKinematics fanuc(RobotModel::load("fanuc_m710ic_70"));
  EXPECT_NEAR(fanuc.parameters().shoulder_offset_mm, 150, 1e-9);
  EXPECT_NEAR(fanuc.parameters().shoulder_height_mm, 565, 1e-9);
  EXPECT_NEAR(fanuc.parameters().upper_arm_mm, 870, 1e-9);
  EXPECT_NEAR(fanuc.parameters().forearm_mm, std::hypot(1016, 170), 1e-9);
  EXPECT_NEAR(fanuc.parameters().wrist_to_flange_mm, 175, 1e-9);
  EXPECT_EQ(InverseKinematics::structure_problem(RobotModel::load("fanuc_m710ic_70")), "");
}

TEST(InverseKinematics, RoundTripAbbTool0) { expect_round_trip("abb_irb6640_180_255", "tool0", 1); }
TEST(InverseKinematics, RoundTripAbbPaintGun) { expect_round_trip("abb_irb6640_180_255", "paint_gun", 2); }
TEST(InverseKinematics, RoundTripFanucTool0) { expect_round_trip("fanuc_m710ic_70", "tool0", 3); }
TEST(InverseKinematics, RoundTripFanucPaintGun) { expect_round_trip("fanuc_m710ic_70", "paint_gun", 4); }

TEST(InverseKinematics, EightDistinctBranchesForAGenericPose) {
  // Limits of +-180 deg on every joint keep all 8 branches and exactly one turn variant each.
  const RobotModel real = RobotModel::load("abb_irb6640_180_255");
  for (const char* tool : {"tool0", "paint_gun"}) {
    RobotModel wide("abb_wide", real.chain(), JointLimits{});
    wide.add_tool(real.tool("paint_gun"));
    const InverseKinematics ik(wide, tool);
    Kinematics kin(wide, tool);
    Vector6d q;
    q << 0.3, -0.5, 0.5, 0.5, 0.6, 0.7;  // wrist centre close enough to J1 for the back branches
    const Pose pose = kin.fk(q);
    const std::vector<IkSolution> sols = ik.solve(pose);
    ASSERT_EQ(sols.size(), 8u) << tool;
    std::set<int> idx;
    std::set<std::string> labels;
    for (const IkSolution& s : sols) {
      idx.insert(s.branch.index());
      labels.insert(s.branch.label());
      EXPECT_TRUE(ik.branch_of(s.q) == s.branch) << s.branch.label();
      const Pose p = kin.fk(s.q);
      EXPECT_LT((p.translation() - pose.translation()).norm(), 1e-6);
      EXPECT_LT(rotation_error(p.linear(), pose.linear()), 1e-9);
    }
    EXPECT_EQ(idx.size(), 8u);
    EXPECT_EQ(labels.size(), 8u);
    EXPECT_EQ(*idx.begin(), 0);
    EXPECT_EQ(*idx.rbegin(), 7);
  }
}

TEST(InverseKinematics, BranchLabels) {
  IkBranch b;
  EXPECT_EQ(b.label(), "front/up/noflip");
  EXPECT_EQ(b.index(), 0);
  b.front = false;
  b.elbow_up = false;
  b.wrist_flip = true;
  EXPECT_EQ(b.label(), "back/down/flip");
  EXPECT_EQ(b.index(), 7);
  // The zero pose points the arm forward with the elbow above the shoulder-wrist line.
  const InverseKinematics ik(RobotModel::load("abb_irb6640_180_255"));
  Vector6d q = Vector6d::Zero();
  q[4] = 0.5;
  EXPECT_EQ(ik.branch_of(q).label(), "front/up/noflip");
  q[4] = -0.5;
  EXPECT_EQ(ik.branch_of(q).label(), "front/up/flip");
  // Lower arm tilted forward, forearm folded back up: the wrist centre is still in front of J1 but
  // behind the lower arm, i.e. the elbow is below the shoulder-wrist line.
  q[1] = 60 * kDeg;
  q[2] = -120 * kDeg;
  EXPECT_EQ(ik.branch_of(q).label(), "front/down/flip");
}

TEST(InverseKinematics, NearestAndOnBranchReturnTheSeedConfiguration) {
  const RobotModel robot = RobotModel::load("fanuc_m710ic_70");
  Kinematics kin(robot, "paint_gun");
  const InverseKinematics ik(robot, "paint_gun");
  std::mt19937 rng(21);
  for (int i = 0; i < 500; ++i) {
    const Vector6d q = random_within_limits(robot, rng);
    if (std::abs(std::sin(q[4])) < 1e-3 || elbow_sine(robot, q) < 1e-3) continue;
    const Pose pose = kin.fk(q);
    EXPECT_LT((ik.nearest(pose, q).q - q).cwiseAbs().maxCoeff(), 1e-8);
    const IkBranch b = ik.branch_of(q);
    const IkSolution s = ik.on_branch(pose, b, &q);
    EXPECT_TRUE(s.branch == b);
    EXPECT_LT((s.q - q).cwiseAbs().maxCoeff(), 1e-8);
  }
}

TEST(InverseKinematics, WristSingularityGivesFiniteSolutions) {
  const RobotModel robot = RobotModel::load("abb_irb6640_180_255");
  Kinematics kin(robot, "paint_gun");
  const InverseKinematics ik(robot, "paint_gun");
  Vector6d q;
  q << 0.2, 0.1, -0.3, 0.4, 0.0, 0.5;
  const Pose pose = kin.fk(q);
  const std::vector<IkSolution> sols = ik.solve(pose);
  ASSERT_FALSE(sols.empty());
  for (const IkSolution& s : sols) {
    EXPECT_TRUE(s.q.allFinite());
    const Pose p = kin.fk(s.q);
    EXPECT_LT((p.translation() - pose.translation()).norm(), 1e-6);
    EXPECT_LT(rotation_error(p.linear(), pose.linear()), 1e-9);
  }
  // Only q4 + q6 is determined; nearest() keeps the seed's split.
  const IkSolution n = ik.nearest(pose, q);
  EXPECT_LT((n.q - q).cwiseAbs().maxCoeff(), 1e-8) << n.q.transpose();
}

TEST(InverseKinematics, ShoulderSingularityGivesFiniteSolutions) {
  const RobotModel robot = RobotModel::load("abb_irb6640_180_255");
  Kinematics kin(robot, "tool0");
  const InverseKinematics ik(robot, "tool0");
  // Flange 200 mm beyond a wrist centre on the J1 axis, pointing up and forward.
  const Eigen::Matrix3d R = Eigen::AngleAxisd(30 * kDeg, Eigen::Vector3d::UnitY()).toRotationMatrix();
  Pose pose = Pose::Identity();
  pose.linear() = R;
  pose.translation() = Eigen::Vector3d(0, 0, 2400) + 200 * R.col(2);
  const std::vector<IkSolution> sols = ik.solve(pose);
  ASSERT_FALSE(sols.empty());
  for (const IkSolution& s : sols) {
    EXPECT_TRUE(s.q.allFinite());
    EXPECT_NEAR(std::abs(std::sin(s.q[0])), 0.0, 1e-12) << "q1 kept at 0 or pi";
    const Pose p = kin.fk(s.q);
    EXPECT_LT((p.translation() - pose.translation()).norm(), 1e-6);
    EXPECT_LT(rotation_error(p.linear(), pose.linear()), 1e-9);
  }
}

TEST(InverseKinematics, ElbowSingularityIsSolvedAtFullStretch) {
  const RobotModel robot = RobotModel::load("abb_irb6640_180_255");
  Kinematics kin(robot, "paint_gun");
  const InverseKinematics ik(robot, "paint_gun");
  // Forearm (1142.5, 200) aligned with the lower arm: q3 = -(90 deg - atan(200 / 1142.5)).
  Vector6d q;
  q << 0.1, 0.3, -(M_PI / 2 - std::atan2(200.0, 1142.5)), 0.2, 0.7, -0.4;
  EXPECT_LT(elbow_sine(robot, q), 1e-12);
  const Pose pose = kin.fk(q);
  const std::vector<IkSolution> sols = ik.solve(pose);
  ASSERT_FALSE(sols.empty());
  double best = 1e9;
  for (const IkSolution& s : sols) {
    const Pose p = kin.fk(s.q);
    EXPECT_LT((p.translation() - pose.translation()).norm(), 1e-6);
    EXPECT_LT(rotation_error(p.linear(), pose.linear()), 1e-9);
    best = std::min(best, joint_distance(s.q, q));
  }
  EXPECT_LT(best, 1e-6);
}

TEST(InverseKinematics, UnreachablePose) {
  const RobotModel robot = RobotModel::load("abb_irb6640_180_255");
  const InverseKinematics ik(robot, "paint_gun");
  Pose far = Pose::Identity();
  far.translation() = Eigen::Vector3d(6000, 0, 1000);
  std::vector<IkSolution> sols;
  EXPECT_EQ(ik.solve(far, sols), 0);
  EXPECT_TRUE(sols.empty());
  try {
    ik.nearest(far, Vector6d::Zero());
    FAIL() << "nearest() must throw";
  } catch (const UnreachableError& e) {
    EXPECT_NE(std::string(e.what()).find("out of reach by"), std::string::npos) << e.what();
  }
  try {
    IkBranch b;
    b.front = false;
    ik.on_branch(far, b);
    FAIL() << "on_branch() must throw";
  } catch (const UnreachableError& e) {
    EXPECT_NE(std::string(e.what()).find("back/up/noflip"), std::string::npos) << e.what();
  }
}

TEST(InverseKinematics, BranchOutsideTheJointLimits) {
  // With q1 = 0 the back solutions need q1 = +-180 deg, beyond the IRB 6640's +-170 deg.
  const RobotModel robot = RobotModel::load("abb_irb6640_180_255");
  Kinematics kin(robot, "tool0");
  const InverseKinematics ik(robot, "tool0");
  Vector6d q;
  q << 0.0, -0.5, 0.5, 0.3, 0.8, 0.1;
  const Pose pose = kin.fk(q);
  for (const IkSolution& s : ik.solve(pose)) EXPECT_TRUE(s.branch.front);
  IkBranch back;
  back.front = false;
  try {
    ik.on_branch(pose, back);
    FAIL() << "on_branch() must throw";
  } catch (const UnreachableError& e) {
    EXPECT_NE(std::string(e.what()).find("outside joint limits"), std::string::npos) << e.what();
  }
}

TEST(InverseKinematics, NonFiniteInputThrows) {
  const InverseKinematics ik(RobotModel::load("abb_irb6640_180_255"));
  std::vector<IkSolution> sols;
  EXPECT_THROW(ik.solve(nan_pose(), sols), InvalidInputError);
  EXPECT_THROW(ik.nearest(nan_pose(), Vector6d::Zero()), InvalidInputError);
  EXPECT_THROW(ik.on_branch(nan_pose(), IkBranch{}), InvalidInputError);
  Pose ok = Pose::Identity();
  ok.translation() = Eigen::Vector3d(1500, 0, 1500);
  Vector6d seed = Vector6d::Zero();
  seed[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(ik.nearest(ok, seed), InvalidInputError);
  EXPECT_THROW(ik.branch_of(seed), InvalidInputError);
}

TEST(InverseKinematics, NonSphericalWristIsRejected) {
  const RobotModel abb = RobotModel::load("abb_irb6640_180_255");
  const RobotModel offset("offset_wrist", abb_like_chain(10.0), abb.limits());
  const std::string why = InverseKinematics::structure_problem(offset);
  EXPECT_NE(why.find("J4, J5, J6 axes do not intersect (distance 10.000000 mm)"), std::string::npos) << why;
  try {
    InverseKinematics ik(offset);
    FAIL() << "constructor must throw";
  } catch (const KinematicStructureError& e) {
    EXPECT_NE(std::string(e.what()).find("do not intersect"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("offset_wrist"), std::string::npos) << e.what();
  }
  const RobotModel skew("skew_elbow", abb_like_chain(0.0, KDL::Joint::RotX), abb.limits());
  EXPECT_NE(InverseKinematics::structure_problem(skew).find("J2 and J3 axes are not parallel"), std::string::npos)
      << InverseKinematics::structure_problem(skew);
  EXPECT_THROW(InverseKinematics{skew}, KinematicStructureError);
}

TEST(InverseKinematics, NearlySphericalWristIsPolishedNumerically) {
  // 0.1 um off: within the structure tolerance, so the analytic answer is refined by Newton steps.
  const RobotModel abb = RobotModel::load("abb_irb6640_180_255");
  RobotModel robot("almost_spherical", abb_like_chain(1e-4), abb.limits());
  robot.add_tool(abb.tool("paint_gun"));
  const InverseKinematics ik(robot, "paint_gun");
  Kinematics kin(robot, "paint_gun");
  std::mt19937 rng(5);
  int checked = 0;
  for (int i = 0; i < 300; ++i) {
    const Vector6d q = random_within_limits(robot, rng);
    if (std::abs(std::sin(q[4])) < 1e-2 || elbow_sine(robot, q) < 1e-2) continue;
    const Pose pose = kin.fk(q);
    const std::vector<IkSolution> sols = ik.solve(pose);
    double best = 1e9;
    for (const IkSolution& s : sols) {
      const Pose p = kin.fk(s.q);
      EXPECT_LT((p.translation() - pose.translation()).norm(), 1e-6);
      EXPECT_LT(rotation_error(p.linear(), pose.linear()), 1e-9);
      best = std::min(best, joint_distance(s.q, q));
    }
    EXPECT_LT(best, 1e-8) << q.transpose();
    ++checked;
  }
  EXPECT_GT(checked, 200);
}

// Path tracking: from a seed near a configuration, its exact joints, in the seed's turns; no answer
// (seed untouched) where the closed form is not the path's continuation.
TEST(InverseKinematics, TrackNearReturnsTheSeedsConfigurationOrNothing) {
  for (const char* name : {"abb_irb6640_180_255", "fanuc_m710ic_70"}) {
    const RobotModel robot = RobotModel::load(name);
    Kinematics kin(robot, "paint_gun");
    const InverseKinematics ik(robot, "paint_gun");
    std::mt19937 rng(8);
    // Seeds a few mrad off (a path's predicted joints are closer); configurations with another
    // solution within 0.05 rad (near a singularity) are left out: either could be the nearer one.
    std::uniform_real_distribution<double> small(-0.005, 0.005);
    int tracked = 0;
    for (int i = 0; i < 400; ++i) {
      const Vector6d q = random_within_limits(robot, rng);
      if (std::abs(std::sin(q[4])) < 1e-2 || elbow_sine(robot, q) < 1e-2) continue;
      const Pose pose = kin.fk(q);
      bool isolated = true;
      for (const IkSolution& s : ik.solve(pose)) {
        const double d = joint_distance(s.q, q);
        isolated &= d < 1e-9 || d > 0.05;
      }
      if (!isolated) continue;
      Vector6d turned = q;
      turned[5] += (i % 2 ? 2 : -2) * M_PI;  // another turn of joint 6: tracking keeps it
      for (const Vector6d& exact : {q, turned}) {
        Vector6d seed = exact;
        for (int j = 0; j < 6; ++j) seed[j] += small(rng);
        ASSERT_TRUE(ik.track_near(pose, seed)) << name << ": " << q.transpose();
        EXPECT_LT((seed - exact).cwiseAbs().maxCoeff(), 1e-9) << name << ": " << q.transpose();
      }
      // A seed beyond the step (1 rad away on joint 1): no solution that near.
      Vector6d far = q;
      far[0] += 1.0;
      const Vector6d far_before = far;
      EXPECT_FALSE(ik.track_near(pose, far, 0.5));
      EXPECT_EQ(far, far_before);
      ++tracked;
    }
    EXPECT_GT(tracked, 250) << name;
    // The wrist at its singularity, a pose out of reach, non-finite input: false, seed untouched.
    Vector6d qs;
    qs << 0.2, 0.1, -0.3, 0.4, 0.0, 0.5;
    Vector6d seed = qs;
    EXPECT_FALSE(ik.track_near(kin.fk(qs), seed));
    EXPECT_EQ(seed, qs);
    Pose out = kin.fk(qs);
    out.translation() *= 5.0;
    EXPECT_FALSE(ik.track_near(out, seed));
    Pose bad = kin.fk(qs);
    bad.translation().x() = NAN;
    EXPECT_FALSE(ik.track_near(bad, seed));
    EXPECT_EQ(seed, qs);
    // Joints many turns out (finite): an answer in those turns, at once.
    Vector6d q;
    q << 0.3, 0.2, 0.1, 0.4, 0.9, -0.6;
    Vector6d wound = q;
    wound[3] += 2 * M_PI * 1e6;
    Vector6d result = wound;
    ASSERT_TRUE(ik.track_near(kin.fk(q), result)) << name;
    EXPECT_LT((result - wound).cwiseAbs().maxCoeff(), 1e-6) << name;
  }
  // A chain that only approximates the structure: the closed form is not exact, Newton must decide.
  const RobotModel abb = RobotModel::load("abb_irb6640_180_255");
  RobotModel robot("almost_spherical", abb_like_chain(1e-4), abb.limits());
  robot.add_tool(abb.tool("paint_gun"));
  const InverseKinematics ik(robot, "paint_gun");
  Kinematics kin(robot, "paint_gun");
  Vector6d q;
  q << 0.2, 0.4, 0.1, 0.3, 0.9, -0.4;
  Vector6d seed = q;
  EXPECT_FALSE(ik.track_near(kin.fk(q), seed));
  EXPECT_EQ(seed, q);
}
