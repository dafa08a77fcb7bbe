// Robot models: loading by name and path, limits, acceleration tables, controller joint maps, and
// clear errors for bad model files.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "curvetrack/error.hpp"
#include "curvetrack/robot.hpp"

#include "test_support.hpp"

using namespace curvetrack;
using namespace curvetrack::testing;
namespace fs = std::filesystem;

namespace {

constexpr double kDeg = M_PI / 180.0;
const std::vector<std::string> kSearch = {CURVETRACK_SOURCE_DIR "/robots"};

}  // namespace

TEST(Robot, LoadsAbbByNameWithDatasheetLimits) {
  const RobotModel r = RobotModel::load("abb_irb6640_180_255", kSearch);
  EXPECT_EQ(r.name(), "abb_irb6640_180_255");
  EXPECT_EQ(r.vendor(), "ABB");
  EXPECT_EQ(r.chain().getNrOfJoints(), 6u);
  const double lo[6] = {-170, -65, -180, -300, -120, -360}, hi[6] = {170, 85, 70, 300, 120, 360};
  const double vel[6] = {100, 90, 90, 190, 140, 190};
  for (int j = 0; j < 6; ++j) {
    EXPECT_NEAR(r.limits().lower[j], lo[j] * kDeg, 1e-12) << j;
    EXPECT_NEAR(r.limits().upper[j], hi[j] * kDeg, 1e-12) << j;
    EXPECT_NEAR(r.limits().velocity[j], vel[j] * kDeg, 1e-12) << j;
  }
  EXPECT_TRUE(r.acceleration_limits().has_table());
  EXPECT_NEAR(r.acceleration_limits().constants()[3], 42.491, 1e-12);
  EXPECT_NEAR(r.acceleration_limits().constants()[5], 50.453, 1e-12);
  const Tool& gun = r.tool("paint_gun");
  EXPECT_NEAR(gun.flange_T_tcp.translation().z(), 493.30127019, 1e-9);
  const Eigen::Matrix3d ry30 = Eigen::AngleAxisd(30 * kDeg, Eigen::Vector3d::UnitY()).toRotationMatrix();
  EXPECT_LT((gun.flange_T_tcp.linear() - ry30).norm(), 1e-12);
}

TEST(Robot, AbbZeroGeometryMatchesProductOfExponentials) {
  const RobotModel r = RobotModel::load("abb_irb6640_180_255", kSearch);
  const ZeroGeometry& g = r.zero_geometry();
  const Eigen::Vector3d axes[6] = {{0, 0, 1}, {0, 1, 0}, {0, 1, 0}, {1, 0, 0}, {0, 1, 0}, {1, 0, 0}};
  const Eigen::Vector3d points[6] = {{0, 0, 780}, {320, 0, 780}, {320, 0, 1855}, {320, 0, 2055}, {1462.5, 0, 2055}, {1662.5, 0, 2055}};
  for (int j = 0; j < 6; ++j) {
    EXPECT_LT((g.axis[j] - axes[j]).norm(), 1e-12) << j;
    EXPECT_LT((g.point[j] - points[j]).norm(), 1e-9) << j;
  }
  // Flange at q = 0: origin after p56, z along base x, x along base -z.
  EXPECT_LT((g.base_T_flange.translation() - Eigen::Vector3d(1662.5, 0, 2055)).norm(), 1e-9);
  EXPECT_LT((g.base_T_flange.linear().col(2) - Eigen::Vector3d::UnitX()).norm(), 1e-12);
  EXPECT_LT((g.base_T_flange.linear().col(0) + Eigen::Vector3d::UnitZ()).norm(), 1e-12);
  // The wrist centre: J4 (along x at z = 2055) meets J5 (along y through x = 1462.5).
  EXPECT_LT((g.wrist_centre() - Eigen::Vector3d(1462.5, 0, 2055)).norm(), 1e-9);
  // Skew and parallel lines: the midpoint of the closest approach, the distance between them.
  Eigen::Vector3d mid;
  EXPECT_NEAR(line_distance({0, 0, 0}, {1, 0, 0}, {0, 0, 4}, {0, 1, 0}, &mid), 4.0, 1e-12);
  EXPECT_LT((mid - Eigen::Vector3d(0, 0, 2)).norm(), 1e-12);
  EXPECT_NEAR(line_distance({0, 0, 0}, {1, 0, 0}, {5, 3, 0}, {1, 0, 0}, &mid), 3.0, 1e-12);
  EXPECT_NEAR(mid.y(), 1.5, 1e-12);
}

TEST(Robot, FanucCoupledLimitsAndControllerJ3) {
  const RobotModel r = RobotModel::load("fanuc_m710ic_70", kSearch);
  EXPECT_EQ(r.vendor(), "FANUC");
  EXPECT_NEAR(r.limits().upper[2], 205 * kDeg, 1e-12);
  EXPECT_NEAR(r.acceleration_limits().constants()[0], 285.741 * kDeg, 1e-12);
  // q2 < -54 deg: q3 upper bound 180 deg.
  Vector6d q = Vector6d::Zero();
  q[1] = -60 * kDeg;
  q[2] = 190 * kDeg;
  EXPECT_FALSE(r.within_limits(q));
  q[2] = 179 * kDeg;
  EXPECT_TRUE(r.within_limits(q));
  // q2 > 20 deg: q3 lower bound -80 + (q2 - 20) / 2 deg.
  q[1] = 60 * kDeg;
  q[2] = -65 * kDeg;
  EXPECT_FALSE(r.within_limits(q));
  q[2] = -59 * kDeg;
  EXPECT_TRUE(r.within_limits(q));
  Vector6d lo, hi;
  r.bounds_at(q, lo, hi);
  EXPECT_NEAR(lo[2], -60 * kDeg, 1e-12);
  const std::string msg = message_of<InvalidInputError>([&] {
    Vector6d bad = q;
    bad[2] = -70 * kDeg;
    r.check_limits(bad, "target 3");
  });
  EXPECT_NE(msg.find("J3"), std::string::npos) << msg;
  EXPECT_NE(msg.find("coupled"), std::string::npos) << msg;
  EXPECT_NE(msg.find("target 3"), std::string::npos) << msg;

  // Controller J3 = q3 - q2, both ways.
  Vector6d m;
  m << 0.1, 0.4, 0.7, -0.2, 0.3, 1.1;
  const Vector6d c = r.to_controller_joints(m);
  EXPECT_NEAR(c[2], 0.7 - 0.4, 1e-15);
  EXPECT_NEAR(c[1], 0.4, 1e-15);
  EXPECT_NEAR(c[0], 0.1, 1e-15);
  EXPECT_LT((r.from_controller_joints(c) - m).norm(), 1e-15);
  Vector6d c2;
  c2 << 0.0, -0.5, 0.25, 0, 0, 0;
  EXPECT_NEAR(r.from_controller_joints(c2)[2], 0.25 + -0.5, 1e-15);
}

TEST(Robot, AccelerationTableBilinearClampedAndDirectional) {
  const RobotModel r = RobotModel::load("abb_irb6640_180_255", kSearch);
  const AccelerationTable& t = r.acceleration_limits().table();
  ASSERT_EQ(t.q2_grid_rad.size(), 14u);
  ASSERT_EQ(t.q3_grid_rad.size(), 22u);
  const std::size_t n3 = t.q3_grid_rad.size();
  // At a grid node: the tabulated values; J2 direction-aware.
  Vector6d q = Vector6d::Zero();
  q[1] = t.q2_grid_rad[3];
  q[2] = t.q3_grid_rad[5];
  Vector6d up = Vector6d::Ones(), down = -Vector6d::Ones();
  const std::size_t k = 3 * n3 + 5;
  EXPECT_NEAR(r.acceleration_limits().at(q, up)[1], t.values[2][k], 1e-12);
  EXPECT_NEAR(r.acceleration_limits().at(q, down)[1], t.values[3][k], 1e-12);
  EXPECT_NEAR(r.acceleration_limits().at(q)[2], std::min(t.values[4][k], t.values[5][k]), 1e-12);
  EXPECT_NEAR(r.acceleration_limits().at(q)[4], 36.840, 1e-12);
  // Mid-cell: the average of the four corners.
  q[1] = 0.5 * (t.q2_grid_rad[3] + t.q2_grid_rad[4]);
  q[2] = 0.5 * (t.q3_grid_rad[5] + t.q3_grid_rad[6]);
  const double mid = 0.25 * (t.values[0][k] + t.values[0][k + 1] + t.values[0][k + n3] + t.values[0][k + n3 + 1]);
  EXPECT_NEAR(r.acceleration_limits().at(q)[0], mid, 1e-12);
  // Beyond the grid: clamped to the edge value.
  q[1] = 5.0;
  q[2] = 5.0;
  EXPECT_NEAR(r.acceleration_limits().at(q)[0], t.values[0].back(), 1e-12);
}

TEST(Robot, AccelerationTableLookupAllIsBilinearInEverySlot) {
  const RobotModel r = RobotModel::load("abb_irb6640_180_255", kSearch);
  const AccelerationTable& t = r.acceleration_limits().table();
  const std::vector<double>&g2 = t.q2_grid_rad, &g3 = t.q3_grid_rad;
  const std::size_t n3 = g3.size();
  // Seeded random points over the grid and a margin beyond it (clamped to the edge).
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> q2(g2.front() - 0.3, g2.back() + 0.3), q3(g3.front() - 0.3, g3.back() + 0.3);
  for (int n = 0; n < 200; ++n) {
    const double a = q2(rng), b = q3(rng);
    const double ac = std::clamp(a, g2.front(), g2.back()), bc = std::clamp(b, g3.front(), g3.back());
    std::size_t i = 0, j = 0;
    while (i + 2 < g2.size() && ac > g2[i + 1]) ++i;
    while (j + 2 < n3 && bc > g3[j + 1]) ++j;
    const double wi = (ac - g2[i]) / (g2[i + 1] - g2[i]), wj = (bc - g3[j]) / (g3[j + 1] - g3[j]);
    const std::array<double, 6> all = t.lookup_all(a, b);
    for (int k = 0; k < 6; ++k) {
      const std::vector<double>& v = t.values[k];
      const double expected = (1 - wi) * (1 - wj) * v[i * n3 + j] + (1 - wi) * wj * v[i * n3 + j + 1] +
                              wi * (1 - wj) * v[(i + 1) * n3 + j] + wi * wj * v[(i + 1) * n3 + j + 1];
      EXPECT_NEAR(all[k], expected, 1e-9 * std::abs(expected)) << "slot " << k << " at (" << a << ", " << b << ")";
      EXPECT_EQ(all[k], t.lookup(k, a, b));
    }
  }
  EXPECT_CONTAINS(message_of([&] { t.lookup(6, 0.0, 0.0); }), "slot 6");
}

TEST(Robot, BadModelsGiveClearErrors) {
  // Unknown robot: names the robot and lists those available.
  std::string msg = message_of<RobotModelError>([] { RobotModel::load("no_such_robot", kSearch); });
  EXPECT_NE(msg.find("no_such_robot"), std::string::npos);
  EXPECT_NE(msg.find("abb_irb6640_180_255"), std::string::npos);

  const fs::path src = fs::path(CURVETRACK_SOURCE_DIR) / "robots" / "abb_irb6640_180_255";
  const fs::path d = scratch_dir("bad");
  fs::copy(src, d / "r", fs::copy_options::recursive);
  const std::string yaml = read_file(d / "r" / "robot.yaml"), urdf = read_file(d / "r" / "robot.urdf");

  write_file(d / "r" / "robot.yaml", "name: [unclosed\n");
  msg = message_of<RobotModelError>([&] { RobotModel::load((d / "r").string()); });
  EXPECT_NE(msg.find("malformed YAML"), std::string::npos) << msg;

  write_file(d / "r" / "robot.yaml", "name: x\nurdf: robot.urdf\n");
  msg = message_of<RobotModelError>([&] { RobotModel::load((d / "r").string()); });
  EXPECT_NE(msg.find("acceleration_limits"), std::string::npos) << msg;

  write_file(d / "r" / "robot.yaml", yaml);
  write_file(d / "r" / "robot.urdf", "<robot name='x'><link name='base_link'/>");
  msg = message_of<RobotModelError>([&] { RobotModel::load((d / "r" / "robot.yaml").string()); });
  EXPECT_NE(msg.find("robot.urdf"), std::string::npos) << msg;

  std::string prismatic = urdf;
  prismatic.replace(prismatic.find("type=\"revolute\""), 15, "type=\"prismatic\"");
  write_file(d / "r" / "robot.urdf", prismatic);
  msg = message_of<RobotModelError>([&] { RobotModel::load((d / "r").string()); });
  EXPECT_NE(msg.find("joint_1"), std::string::npos) << msg;

  write_file(d / "r" / "robot.urdf", urdf);
  fs::remove(d / "r" / "acceleration_table.csv");
  msg = message_of<RobotModelError>([&] { RobotModel::load((d / "r").string()); });
  EXPECT_NE(msg.find("acceleration_table.csv"), std::string::npos) << msg;

  write_file(d / "r" / "acceleration_table.csv", "q2_rad,q3_rad,j1_acc,j2_acc,j3_acc\n0,0,1,nan,1\n");
  msg = message_of<RobotModelError>([&] { RobotModel::load((d / "r").string()); });
  EXPECT_NE(msg.find("row 2"), std::string::npos) << msg;

  EXPECT_THROW(RobotModel::load("abb_irb6640_180_255", kSearch).tool("welding_torch"), InvalidInputError);
  fs::remove_all(d);
}

TEST(Robot, NonFiniteJointsRejected) {
  const RobotModel r = RobotModel::load("abb_irb6640_180_255", kSearch);
  Vector6d q = Vector6d::Zero();
  q[4] = std::nan("");
  const std::string msg = message_of<InvalidInputError>([&] { r.check_limits(q); });
  EXPECT_NE(msg.find("J5"), std::string::npos) << msg;
  EXPECT_FALSE(r.within_limits(q));
}
