// Forward kinematics and Jacobian: known poses, finite-difference Jacobian, batch = single calls, and
// the product-of-exponentials hot-loop kinematics against KDL.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "curvetrack/error.hpp"
#include "curvetrack/kinematics.hpp"
#include "curvetrack/poe_kinematics.hpp"
#include "test_support.hpp"

using namespace curvetrack;
using namespace curvetrack::testing;

namespace {

constexpr double kDeg = M_PI / 180.0;
const std::vector<std::string> kSearch = {CURVETRACK_SOURCE_DIR "/robots"};

Vector6d random_q(const RobotModel& r, std::mt19937& rng) {
  Vector6d q;
  for (int j = 0; j < 6; ++j) q[j] = std::uniform_real_distribution<double>(r.limits().lower[j], r.limits().upper[j])(rng);
  return q;
}

}  // namespace

TEST(Kinematics, AbbPaintGunAtZero) {
  const RobotModel r = RobotModel::load("abb_irb6640_180_255", kSearch);
  Kinematics kin(r, "paint_gun");
  const Pose p = kin.fk(Vector6d::Zero());
  // Flange (1662.5, 0, 2055); in the base-aligned end frame the gun is Ry(120 deg), (493.30127, 0, -75).
  EXPECT_LT((p.translation() - Eigen::Vector3d(1662.5 + 493.30127019, 0, 2055 - 75)).norm(), 1e-8);
  const Eigen::Matrix3d ry120 = Eigen::AngleAxisd(120 * kDeg, Eigen::Vector3d::UnitY()).toRotationMatrix();
  EXPECT_LT((p.linear() - ry120).norm(), 1e-12);
}

TEST(Kinematics, FanucFlangeAtKnownPose) {
  const RobotModel r = RobotModel::load("fanuc_m710ic_70", kSearch);
  Kinematics kin(r, "tool0");
  EXPECT_LT((kin.fk(Vector6d::Zero()).translation() - Eigen::Vector3d(150 + 1016 + 175, 0, 565 + 870 + 170)).norm(), 1e-9);
  // J2 = +90 deg about +y tips the upper arm forward: J3 lands 870 mm ahead of J2.
  Vector6d q = Vector6d::Zero();
  q[1] = 90 * kDeg;
  // The forearm, fixed to the upper arm at q3 = 0, now points down.
  const Pose p = kin.fk(q);
  EXPECT_LT((p.translation() - Eigen::Vector3d(150 + 870 + 170, 0, 565 - 1016 - 175)).norm(), 1e-9);
}

TEST(Kinematics, JacobianMatchesCentralDifferences) {
  for (const char* name : {"abb_irb6640_180_255", "fanuc_m710ic_70"}) {
    const RobotModel r = RobotModel::load(name, kSearch);
    Kinematics kin(r, "paint_gun");
    std::mt19937 rng(11);
    for (int trial = 0; trial < 200; ++trial) {
      const Vector6d q = random_q(r, rng);
      const Jacobian6d J = kin.jacobian(q);
      Jacobian6d Jfd;
      const double h = 1e-6;
      for (int j = 0; j < 6; ++j) {
        Vector6d qp = q, qm = q;
        qp[j] += h;
        qm[j] -= h;
        const Pose a = kin.fk(qp), b = kin.fk(qm);
        Jfd.block<3, 1>(0, j) = (a.translation() - b.translation()) / (2 * h);
        // Angular velocity from the rotation change: vee(R' R^T) / dt.
        const Eigen::Matrix3d dR = (a.linear() - b.linear()) / (2 * h) * kin.fk(q).linear().transpose();
        Jfd.block<3, 1>(3, j) = Eigen::Vector3d(dR(2, 1) - dR(1, 2), dR(0, 2) - dR(2, 0), dR(1, 0) - dR(0, 1)) / 2;
      }
      const double scale = std::max(1.0, J.norm());
      EXPECT_LT((J - Jfd).norm() / scale, 1e-6) << name << " trial " << trial;
    }
  }
}

TEST(Kinematics, BatchEqualsSingleCalls) {
  const RobotModel r = RobotModel::load("abb_irb6640_180_255", kSearch);
  Kinematics kin(r, "paint_gun");
  std::mt19937 rng(3);
  JointArray Q(50, 6);
  for (int i = 0; i < Q.rows(); ++i) Q.row(i) = random_q(r, rng).transpose();
  Points3 P;
  Rotations9 R;
  Eigen::Matrix<double, Eigen::Dynamic, 36, Eigen::RowMajor> J;
  kin.fk_jacobian_batch(Q, P, R, J);
  for (int i = 0; i < Q.rows(); ++i) {
    const Pose p = kin.fk(Q.row(i).transpose());
    EXPECT_LT((P.row(i).transpose() - p.translation()).norm(), 1e-12);
    const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> Ri = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(R.row(i).data());
    EXPECT_LT((Ri - p.linear()).norm(), 1e-14);
    const Eigen::Matrix<double, 6, 6, Eigen::RowMajor> Ji = Eigen::Map<const Eigen::Matrix<double, 6, 6, Eigen::RowMajor>>(J.row(i).data());
    EXPECT_LT((Ji - kin.jacobian(Q.row(i).transpose())).norm(), 1e-12);
  }
}

TEST(Kinematics, SingularityMeasures) {
  const RobotModel r = RobotModel::load("abb_irb6640_180_255", kSearch);
  Kinematics kin(r, "tool0");
  Vector6d q = Vector6d::Zero();
  q[1] = 0.3;
  q[2] = 0.2;
  q[4] = 0.0;  // J4 and J6 aligned: wrist singularity
  EXPECT_LT(kin.min_singular_value(q), 1e-9);
  q[4] = -0.8;
  EXPECT_GT(kin.min_singular_value(q), 1e-3);
  EXPECT_GT(kin.manipulability(q), 0.0);
}

TEST(Kinematics, BadInput) {
  const RobotModel r = RobotModel::load("abb_irb6640_180_255", kSearch);
  Kinematics kin(r, "paint_gun");
  Vector6d q = Vector6d::Zero();
  q[2] = std::numeric_limits<double>::infinity();
  EXPECT_THROW(kin.fk(q), InvalidInputError);
  EXPECT_THROW(kin.jacobian(q), InvalidInputError);
  JointArray Q = JointArray::Zero(3, 6);
  Q(2, 1) = std::nan("");
  Points3 P;
  Rotations9 R;
  try {
    kin.fk_batch(Q, P, R);
    FAIL();
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("row 2"), std::string::npos);
  }
  EXPECT_THROW(Kinematics(r, "no_tool"), InvalidInputError);
}

TEST(PoeKinematics, MatchesKdlAndNewtonRecoversTheJoints) {
  std::mt19937 rng(3);
  for (const char* name : {"abb_irb6640_180_255", "fanuc_m710ic_70"}) {
    const RobotModel r = RobotModel::load(name, kSearch);
    Kinematics kdl(r, "paint_gun");
    const PoeKinematics poe(r, r.tool("paint_gun").flange_T_tcp);
    EXPECT_TRUE(poe.flange_T_tcp().isApprox(r.tool("paint_gun").flange_T_tcp));
    for (int t = 0; t < 200; ++t) {
      const Vector6d q = random_q(r, rng);
      Pose Tk;
      Jacobian6d Jk;
      kdl.fk_jacobian(q, Tk, Jk);
      Eigen::Vector3d p;
      Eigen::Matrix3d R;
      Jacobian6d J, J2;
      poe.fk_jacobian(q, p, R, J);
      EXPECT_LT((p - Tk.translation()).norm(), 1e-8) << name;
      EXPECT_LT((R - Tk.linear()).norm(), 1e-11) << name;
      EXPECT_LT((J - Jk).cwiseAbs().maxCoeff(), 1e-8) << name;
      EXPECT_LT((poe.fk(q).matrix() - Tk.matrix()).norm(), 1e-8) << name;
      Pose Tp;
      poe.fk_jacobian(q, Tp, J2);
      EXPECT_LT((Tp.matrix() - Tk.matrix()).norm(), 1e-8) << name;
      EXPECT_EQ(J2, J);
      // Newton from a nearby seed recovers the pose (and, away from singularities, the joints).
      Vector6d seed = q + Vector6d::Constant(0.01);
      EXPECT_LT(poe.solve_near(Tk, seed, 12), 1e-6) << name;
      EXPECT_LT((poe.fk(seed).translation() - Tk.translation()).norm(), 1e-6) << name;
      EXPECT_LT(PoeKinematics::pose_error(Tk, poe.fk(seed)).norm(), 1e-6) << name;
    }
  }
  const RobotModel r = RobotModel::load("abb_irb6640_180_255", kSearch);
  Pose bad = Pose::Identity();
  bad.translation().x() = NAN;
  EXPECT_THROW(PoeKinematics(r, bad), InvalidInputError);
}

TEST(PoeKinematics, LinkPointsMoveWithTheJointsBeforeThem) {
  std::mt19937 rng(5);
  for (const char* name : {"abb_irb6640_180_255", "fanuc_m710ic_70"}) {
    const RobotModel r = RobotModel::load(name, kSearch);
    const PoeKinematics poe(r, r.tool("paint_gun").flange_T_tcp);
    const Eigen::Vector3d tcp0 = poe.fk(Vector6d::Zero()).translation();
    const Eigen::Vector3d elbow0 = r.zero_geometry().point[3];  // on J4's axis: moved by J1..J3 only
    for (int t = 0; t < 50; ++t) {
      const Vector6d q = random_q(r, rng);
      // The TCP is a point on the last link; no joints leave a point where it is.
      EXPECT_LT((poe.link_point(q, 6, tcp0) - poe.fk(q).translation()).norm(), 1e-9) << name;
      EXPECT_EQ(poe.link_point(q, 0, tcp0), tcp0);
      // A point on link 3 ignores the wrist joints.
      Vector6d q_wrist = q;
      q_wrist.tail<3>() += Vector6d::Constant(0.7).tail<3>();
      EXPECT_LT((poe.link_point(q, 3, elbow0) - poe.link_point(q_wrist, 3, elbow0)).norm(), 1e-12) << name;
      // ... and follows the elbow: its distance from J3's current axis point stays what it was at zero.
      const Eigen::Vector3d j3 = poe.link_point(q, 2, r.zero_geometry().point[2]);
      EXPECT_NEAR((poe.link_point(q, 3, elbow0) - j3).norm(), (elbow0 - r.zero_geometry().point[2]).norm(), 1e-9) << name;
    }
  }
}

TEST(PoeKinematics, TiltedAxesMatchKdl) {
  // The shipped arms have every joint axis along a base axis at q = 0.  Tilting the base joint's frame
  // makes all six axes general, and a 1e-15 rad tilt of joint 3 leaves ~1e-15 residues off the axis:
  // the product of exponentials must still match KDL.
  namespace fs = std::filesystem;
  const fs::path d = scratch_dir("poe_axes");
  fs::copy(fs::path(CURVETRACK_SOURCE_DIR) / "robots" / "abb_irb6640_180_255", d / "r", fs::copy_options::recursive);
  std::string urdf = read_file(d / "r" / "robot.urdf");
  for (const auto& [rpy, nth] : {std::pair<std::string, int>{"0.1 0.2 0.3", 0}, {"1e-15 0 0", 2}}) {
    std::size_t at = 0;
    for (int k = 0; k <= nth; ++k) at = urdf.find("rpy=\"0 0 0\"", k == 0 ? 0 : at + 1);
    ASSERT_NE(at, std::string::npos);
    urdf.replace(at, 11, "rpy=\"" + rpy + "\"");
  }
  write_file(d / "r" / "robot.urdf", urdf);
  const RobotModel r = RobotModel::load((d / "r").string());
  Kinematics kdl(r, "paint_gun");
  const PoeKinematics poe(r, r.tool("paint_gun").flange_T_tcp);
  std::mt19937 rng(5);
  for (int t = 0; t < 100; ++t) {
    const Vector6d q = random_q(r, rng);
    Pose Tk;
    Jacobian6d Jk, J;
    kdl.fk_jacobian(q, Tk, Jk);
    Pose Tp;
    poe.fk_jacobian(q, Tp, J);
    EXPECT_LT((Tp.translation() - Tk.translation()).norm(), 1e-8);
    EXPECT_LT((Tp.linear() - Tk.linear()).norm(), 1e-11);
    EXPECT_LT((J - Jk).cwiseAbs().maxCoeff(), 1e-8);
  }
  fs::remove_all(d);
}

TEST(PoeKinematics, NewtonStopsOnTheStepSizeWithinItsResidualBound) {
  const RobotModel r = RobotModel::load("abb_irb6640_180_255", kSearch);
  const PoeKinematics poe(r, r.tool("paint_gun").flange_T_tcp);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int t = 0; t < 200; ++t) {
    Vector6d q;
    for (int j = 0; j < 6; ++j) q[j] = 0.8 * u(rng);
    q[4] = 0.6 + 0.3 * u(rng);  // away from the wrist singularity
    const Pose target = poe.fk(q);
    for (double final_step : {1e-5, 1e-4}) {
      Vector6d seed = q;
      for (int j = 0; j < 6; ++j) seed[j] += 2e-3 * u(rng);
      poe.solve_near(target, seed, 12, final_step);
      // The residual after a last step of m rad is ~1.5e3 m^2 mm (and rad * 1000), quadratic convergence.
      const Vector6d e = PoeKinematics::pose_error(target, poe.fk(seed));
      const double bound = std::max(1e-7, 1.5e3 * final_step * final_step);
      EXPECT_LT(e.head<3>().norm(), bound) << "trial " << t << ", final step " << final_step;
      EXPECT_LT(1e3 * e.tail<3>().norm(), bound) << "trial " << t << ", final step " << final_step;
    }
  }
  // At a wrist singularity, reaching for an orientation the wrist cannot turn to in one step: the
  // Newton step is clamped, the joints stay finite, and the returned error says it did not converge.
  Vector6d q = Vector6d::Zero();
  q[1] = 0.3;
  q[2] = 0.2;
  Pose target = poe.fk(q);
  target.linear() = target.linear() * Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()).toRotationMatrix();
  Vector6d seed = q;
  const double err = poe.solve_near(target, seed, 1);
  EXPECT_TRUE(seed.allFinite());
  EXPECT_TRUE(std::isfinite(err));
  EXPECT_GT(err, 1e-3);
}
