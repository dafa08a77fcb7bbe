// Controller emulator: kinematics, geometry (lines, corners), time law, determinism, vendor profiles,
// bad input, and (when ../shared/rsdata is present) a cycle time against a RobotStudio recording.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>

#include "curvetrack/controller/controller.hpp"
#include "curvetrack/controller/servo.hpp"
#include "curvetrack/error.hpp"
#include "curvetrack/kinematics.hpp"
#include "curvetrack/program.hpp"

#include "test_support.hpp"

using namespace curvetrack;
using namespace curvetrack::controller;
namespace fs = std::filesystem;

namespace {

const std::vector<std::string> kSearch = {CURVETRACK_SOURCE_DIR "/robots"};

RobotModel abb() { return RobotModel::load("abb_irb6640_180_255", kSearch); }

Vector6d home() {
  Vector6d q;
  q << 0.1, 0.3, 0.2, 0.1, 0.8, -0.2;
  return q;
}

// A pose `d` mm from the start pose along base direction `dir` (same orientation).
Pose shifted(const Pose& T, const Eigen::Vector3d& d) {
  Pose out = T;
  out.translation() += d;
  return out;
}

Program line_program(const RobotModel& robot, const Vector6d& q0, const std::vector<Eigen::Vector3d>& offsets,
                     const Speed& speed, const Zone& zone) {
  Kinematics kin(robot, "paint_gun");
  const Pose T0 = kin.fk(q0);
  Program p;
  p.robot = robot.name();
  p.tool = "paint_gun";
  p.start_joints_rad = q0;
  Eigen::Vector3d acc = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < offsets.size(); ++i) {
    acc += offsets[i];
    p.primitives.push_back(Primitive::move_l(Target::from_pose(shifted(T0, acc)), speed,
                                             i + 1 == offsets.size() ? abb_zone("fine") : zone));
  }
  return p;
}

// A MoveJ turning joint 1 by 0.3 rad from home(), then a MoveC (zone `circle_zone`) through T1 +
// (0, 100, 100) to T1 + (0, 200, 0), T1 the TCP pose after the MoveJ (returned in *T1).
Program joint_move_and_circle(const RobotModel& r, const Zone& circle_zone, Pose* T1) {
  Kinematics kin(r, "paint_gun");
  Program p;
  p.robot = r.name();
  p.tool = "paint_gun";
  p.start_joints_rad = home();
  Vector6d q1 = home();
  q1[0] += 0.3;
  p.primitives.push_back(Primitive::move_j(q1, abb_speed("v500"), abb_zone("z50")));
  *T1 = kin.fk(q1);
  p.primitives.push_back(Primitive::move_c(Target::from_pose(shifted(*T1, {0, 100, 100})),
                                           Target::from_pose(shifted(*T1, {0, 200, 0})), abb_speed("v500"), circle_zone));
  return p;
}

double distance_to_segment(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double u = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (a + u * ab - p).norm();
}

EmulationOptions kinematic() {
  EmulationOptions o;
  o.dynamics = false;
  o.tcp = true;
  return o;
}

}  // namespace

TEST(Controller, StraightLineIsStraightAtTheLoggedSpeed) {
  const RobotModel r = abb();
  const Controller ctl(r, "paint_gun");
  const Program p = line_program(r, home(), {{0, 400, 0}}, abb_speed("v500"), abb_zone("fine"));
  const EmulationResult res = ctl.run(p, kinematic());
  ASSERT_GT(res.t.size(), 100u);
  EXPECT_DOUBLE_EQ(res.sample_period_s, 0.004);
  EXPECT_NEAR(res.t[1] - res.t[0], 0.004, 1e-15);
  const Eigen::Vector3d a = res.tcp_position.row(0).transpose();
  const Eigen::Vector3d b = a + Eigen::Vector3d(0, 400, 0);
  double worst = 0.0, vmax = 0.0;
  for (Eigen::Index k = 0; k < res.tcp_position.rows(); ++k) {
    worst = std::max(worst, distance_to_segment(res.tcp_position.row(k).transpose(), a, b));
    vmax = std::max(vmax, res.tcp_speed_mm_s[k]);
  }
  EXPECT_LT(worst, 1e-3);  // joint interpolation between IK nodes <= 4 mm apart
  EXPECT_LT((res.tcp_position.bottomRows<1>().transpose() - b).norm(), 1e-6);
  // Plateau speed in log time: log_clock_factor (1.008) x programmed.
  EXPECT_NEAR(vmax, 500.0 * ctl.profile().log_clock_factor, 0.5);
  // Cycle time = path / speed + ramp overhead, well bounded.
  EXPECT_GT(res.cycle_time_s, 400.0 / 504.0);
  EXPECT_LT(res.cycle_time_s, 400.0 / 504.0 + 0.4);
  for (int prim : res.primitive) EXPECT_EQ(prim, 0);
}

TEST(Controller, SpeedRampIsSineSquaredOfTheProfileDuration) {
  const RobotModel r = abb();
  ControllerProfile prof = ControllerProfile::for_robot(r);
  prof.log_clock_factor = 1.0;
  const Controller ctl(r, r.tool("paint_gun").flange_T_tcp, prof);
  const Program p = line_program(r, home(), {{0, 500, 0}}, abb_speed("v300"), abb_zone("fine"));
  const EmulationResult res = ctl.run(p, kinematic());
  // Ramp 0 -> 300 mm/s of duration T: at T/2 the speed is 150 mm/s (sin^2(pi/4) = 1/2), at T/4 it is
  // 300 sin^2(pi/8) = 43.9 mm/s.
  // A ramp from rest: the profile's extra time applies when ramps go by speed change.
  const double T = prof.ramp_time_s + prof.ramp_time_per_speed_s * 0.3 + (prof.ramp_by_speed_change ? prof.rest_ramp_extra_s : 0.0);
  auto speed_at = [&](double t) {
    const double k = t / res.sample_period_s;
    const long k0 = static_cast<long>(std::floor(k));
    const double f = k - k0;
    return (1 - f) * res.tcp_speed_mm_s[k0] + f * res.tcp_speed_mm_s[k0 + 1];
  };
  EXPECT_NEAR(speed_at(0.5 * T), 150.0, 3.0);
  EXPECT_NEAR(speed_at(0.25 * T), 300.0 * std::pow(std::sin(M_PI / 8), 2), 3.0);
  EXPECT_NEAR(speed_at(1.2 * T), 300.0, 0.5);
}

TEST(Controller, CornerPathHasTheRecordedCut) {
  const RobotModel r = abb();
  const Controller ctl(r, "paint_gun");
  const double turn = 30.0 * M_PI / 180.0;
  const Eigen::Vector3d leg1(0, 300, 0), leg2 = 300.0 * Eigen::Vector3d(0, std::cos(turn), -std::sin(turn));
  const Program p = line_program(r, home(), {leg1, leg2}, abb_speed("v50"), abb_zone("z10"));
  const EmulationResult res = ctl.run(p, kinematic());
  const Eigen::Vector3d w = res.tcp_position.row(0).transpose() + leg1;
  double closest = 1e9;
  for (Eigen::Index k = 0; k < res.tcp_position.rows(); ++k)
    closest = std::min(closest, (res.tcp_position.row(k).transpose() - w).norm());
  // 0.2125 * d * |t2 - t1| with d = 1.02 z (blend start factor) and |t2 - t1| = 2 sin(turn / 2).
  EXPECT_NEAR(closest, 0.2125 * 1.02 * 10.0 * 2.0 * std::sin(turn / 2), 0.01);
  // The primitive index switches from 0 to 1 in the corner.
  EXPECT_EQ(res.primitive.front(), 0);
  EXPECT_EQ(res.primitive.back(), 1);
  // With a fine point instead, the corner is passed on the waypoint.
  const Program pf = line_program(r, home(), {leg1, leg2}, abb_speed("v50"), abb_zone("fine"));
  const EmulationResult rf = ctl.run(pf, kinematic());
  closest = 1e9;
  for (Eigen::Index k = 0; k < rf.tcp_position.rows(); ++k)
    closest = std::min(closest, (rf.tcp_position.row(k).transpose() - w).norm());
  EXPECT_LT(closest, 0.1);
}

TEST(Controller, BitIdenticalRuns) {
  const RobotModel r = abb();
  const Controller ctl(r, "paint_gun");
  const Program p = line_program(r, home(), {{0, 200, 0}, {0, 100, -100}, {50, 0, 50}}, abb_speed("v1000"), abb_zone("z20"));
  const EmulationResult a = ctl.run(p), b = ctl.run(p);
  ASSERT_EQ(a.q.rows(), b.q.rows());
  EXPECT_EQ(std::memcmp(a.q.data(), b.q.data(), sizeof(double) * a.q.size()), 0);
  EXPECT_TRUE(a.q.allFinite());
}

TEST(Controller, DynamicsBowsTheFastPathAndEndsAtTheTarget) {
  const RobotModel r = abb();
  const Controller ctl(r, "paint_gun");
  const Program p = line_program(r, home(), {{0, 600, 0}}, abb_speed("v1500"), abb_zone("fine"));
  EmulationOptions o;
  o.tcp = true;
  const EmulationResult res = ctl.run(p, o);
  const Eigen::Vector3d a = res.tcp_position.row(0).transpose(), b = a + Eigen::Vector3d(0, 600, 0);
  double worst = 0.0;
  for (Eigen::Index k = 0; k < res.tcp_position.rows(); ++k)
    worst = std::max(worst, distance_to_segment(res.tcp_position.row(k).transpose(), a, b));
  EXPECT_GT(worst, 0.05);  // the servo model leaves the line at speed
  EXPECT_LT(worst, 10.0);
  EXPECT_LT((res.tcp_position.bottomRows<1>().transpose() - b).norm(), 1e-3);
  EXPECT_GE(res.cycle_time_s, res.reference_duration_s);
}

TEST(Controller, JointMoveAndCircle) {
  const RobotModel r = abb();
  const Controller ctl(r, "paint_gun");
  Pose T1;
  const Program p = joint_move_and_circle(r, abb_zone("fine"), &T1);
  const Pose end = shifted(T1, {0, 200, 0});
  const EmulationResult res = ctl.run(p, kinematic());
  EXPECT_TRUE(res.q.allFinite());
  EXPECT_LT((res.tcp_position.bottomRows<1>().transpose() - end.translation()).norm(), 1e-6);
  // On the arc (after the corner zone) the TCP stays on the circle through start, via, end: centre
  // T1 + (0, 100, 0), radius 100.
  const Eigen::Vector3d c = T1.translation() + Eigen::Vector3d(0, 100, 0);
  double worst = 0.0;
  for (Eigen::Index k = 0; k < res.tcp_position.rows(); ++k)
    if (res.primitive[k] == 1 && (res.tcp_position.row(k).transpose() - T1.translation()).norm() > 60.0)
      worst = std::max(worst, std::abs((res.tcp_position.row(k).transpose() - c).norm() - 100.0));
  EXPECT_LT(worst, 1e-3);
}

TEST(Controller, BadInputGivesClearErrors) {
  const RobotModel r = abb();
  const Controller ctl(r, "paint_gun");
  // Speed <= 0 is rejected by validation, naming the primitive.
  Program p = line_program(r, home(), {{0, 100, 0}}, abb_speed("v100"), abb_zone("fine"));
  p.primitives[0].speed.v_tcp_mm_s = 0.0;
  EXPECT_THROW(ctl.run(p), InvalidInputError);
  // Unreachable target.
  const Program far = line_program(r, home(), {{0, 0, 5000}}, abb_speed("v100"), abb_zone("fine"));
  EXPECT_THROW(ctl.run(far), UnreachableError);
  // MoveJ target outside the joint limits.
  Program pj;
  pj.robot = r.name();
  pj.tool = "paint_gun";
  pj.start_joints_rad = home();
  Vector6d bad = home();
  bad[1] = 3.0;
  pj.primitives.push_back(Primitive::move_j(bad, abb_speed("v100"), abb_zone("fine")));
  try {
    ctl.run(pj);
    ADD_FAILURE() << "expected InvalidInputError";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("primitive 0"), std::string::npos) << e.what();
  }
  // Zero-length move: a warning naming the primitive, and a valid trajectory.
  const Program z = line_program(r, home(), {{0, 100, 0}, {0, 0, 0}}, abb_speed("v100"), abb_zone("z10"));
  const EmulationResult rz = ctl.run(z);
  ASSERT_FALSE(rz.warnings.empty());
  EXPECT_EQ(rz.warnings[0].code, "zero_length");
  EXPECT_EQ(rz.warnings[0].primitive, 1);
  EXPECT_TRUE(rz.q.allFinite());
  // Start joints with NaN.
  EmulationOptions o;
  Vector6d qn = home();
  qn[2] = std::nan("");
  o.start_joints = qn;
  EXPECT_THROW(ctl.run(z, o), InvalidInputError);
}

TEST(Controller, SingularWristIsAWarningOrAnErrorNeverNan) {
  const RobotModel r = abb();
  const Controller ctl(r, "paint_gun");
  // Start close to the wrist singularity (q5 ~ 0) and move so that q5 crosses 0.
  Vector6d q0 = home();
  q0[4] = 0.02;
  Kinematics kin(r, "paint_gun");
  Vector6d q1 = q0;
  q1[4] = -0.02;
  const Pose T0 = kin.fk(q0), T1 = kin.fk(q1);
  Program p;
  p.robot = r.name();
  p.tool = "paint_gun";
  p.start_joints_rad = q0;
  p.primitives.push_back(Primitive::move_l(Target::from_pose(T1, q1), abb_speed("v500"), abb_zone("fine")));
  (void)T0;
  try {
    const EmulationResult res = ctl.run(p);
    EXPECT_TRUE(res.q.allFinite());
    EXPECT_FALSE(res.warnings.empty());
  } catch (const UnreachableError& e) {
    EXPECT_NE(std::string(e.what()).find("primitive 0"), std::string::npos) << e.what();
  }
}

TEST(Controller, FanucProfileSamplesAt8msAndCntGrowsWithSpeed) {
  const RobotModel r = RobotModel::load("fanuc_m710ic_70", kSearch);
  const Controller ctl(r, "paint_gun");
  EXPECT_EQ(ctl.profile().vendor, ControllerVendor::Fanuc);
  EXPECT_DOUBLE_EQ(ctl.profile().sample_period_s, 0.008);
  Vector6d q0;
  q0 << 0.0, 0.2, 0.1, 0.0, 0.7, 0.0;
  Kinematics kin(r, "paint_gun");
  const Pose T0 = kin.fk(q0);
  auto cut = [&](double v, int cnt) {
    Program p;
    p.robot = r.name();
    p.tool = "paint_gun";
    p.start_joints_rad = q0;
    const Pose A = shifted(T0, {0, 300, 0}), B = shifted(A, {0, 0, -300});
    p.primitives.push_back(Primitive::move_l(Target::from_pose(A), fanuc_speed(v), fanuc_cnt(cnt)));
    p.primitives.push_back(Primitive::move_l(Target::from_pose(B), fanuc_speed(v), fanuc_fine()));
    const EmulationResult res = ctl.run(p, kinematic());
    double closest = 1e9;
    for (Eigen::Index k = 0; k < res.tcp_position.rows(); ++k)
      closest = std::min(closest, (res.tcp_position.row(k).transpose() - A.translation()).norm());
    return closest;
  };
  const double slow = cut(200, 50), fast = cut(1000, 50), fast_more = cut(1000, 100);
  EXPECT_GT(fast, slow + 1.0);
  EXPECT_GT(fast_more, fast);
  // An ABB zone on the FANUC profile is an error.
  Program bad;
  bad.robot = r.name();
  bad.tool = "paint_gun";
  bad.start_joints_rad = q0;
  bad.primitives.push_back(Primitive::move_l(Target::from_pose(shifted(T0, {0, 100, 0})), abb_speed("v100"), abb_zone("fine")));
  EXPECT_THROW(ctl.run(bad), InvalidInputError);
}

TEST(Controller, ProfileFileErrorsNameTheKey) {
  const fs::path d = fs::temp_directory_path() / ("curvetrack_ctl_" + std::to_string(::getpid()));
  fs::create_directories(d);
  // The file's error names the key (and, for a matrix, the row / entry).
  auto named = [&](const std::string& yaml, const std::string& what) {
    std::ofstream(d / "c.yaml") << yaml;
    try {
      ControllerProfile::load((d / "c.yaml").string());
      ADD_FAILURE() << "expected RobotModelError for " << what;
    } catch (const RobotModelError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  named("vendor: ABB\ntime_law:\n  ramp_time_s: fast\n", "time_law.ramp_time_s");
  named("vendor: ABB\nservo:\n  model: spring\n", "servo.model");
  std::ofstream(d / "c.yaml") << "vendor: ABB\ntime_law:\n  ramp_truncation: maybe\n";
  EXPECT_THROW(ControllerProfile::load((d / "c.yaml").string()), RobotModelError);
  // A coupled compliance must be 6 rows of 6 numbers.
  named("vendor: ABB\nservo:\n  compliance_matrix_s2: [[0, 0, 0, 0, 0, 0], [0, 0, 0]]\n", "servo.compliance_matrix_s2");
  named("vendor: ABB\nservo:\n  compliance_matrix_s2: "
        "[[0,0,0,0,0,0],[0,0,0,0,0,0],[0,0,x,0,0,0],[0,0,0,0,0,0],[0,0,0,0,0,0],[0,0,0,0,0,0]]\n",
        "row 3, column 3");
  std::ofstream(d / "c.yaml") << "vendor: KUKA\n";
  EXPECT_THROW(ControllerProfile::load((d / "c.yaml").string()), RobotModelError);
  fs::remove_all(d);
}

TEST(Controller, CycleTimeOfARecordedRun) {
  // RobotStudio recording movel_30_car v500 z10 (rsdata): path motion from the recorded start joints.
  const fs::path dir = fs::path(CURVETRACK_SHARED_DIR) / "rsdata" / "movel_30_car";
  CURVETRACK_SKIP_WITHOUT_SHARED();
  ASSERT_TRUE(fs::exists(dir / "program.json")) << dir;
  const RobotModel r = abb();
  Program p = load_rsdata_program(dir.string(), "v500", "z10");
  p.primitives.erase(p.primitives.begin());  // the setup MoveAbsJ
  // Recorded start and end of the path motion (rows of the log).
  std::ifstream in(dir / "runs" / "v500_z10.csv");
  std::string line;
  std::getline(in, line);
  std::vector<std::array<double, 8>> rows;
  while (std::getline(in, line)) {
    std::array<double, 8> v{};
    std::stringstream ss(line);
    for (double& x : v) {
      ss >> x;
      ss.ignore();
    }
    rows.push_back(v);
  }
  std::size_t first = 0;
  while (first < rows.size() && rows[first][7] < 5) ++first;
  std::size_t k0 = first;
  auto moved = [&](std::size_t k) {
    double m = 0;
    for (int j = 1; j <= 6; ++j) m = std::max(m, std::abs(rows[k][j] - rows[k - 1][j]));
    return m > 1e-9;
  };
  while (k0 > 0 && moved(k0)) --k0;
  std::size_t k1 = rows.size() - 1;
  while (k1 > k0 && !moved(k1)) --k1;
  Vector6d q0;
  for (int j = 0; j < 6; ++j) q0[j] = rows[k0][j + 1];
  const Controller ctl(r, program_tool(r, p), ControllerProfile::for_robot(r));
  EmulationOptions o;
  o.start_joints = q0;
  const EmulationResult res = ctl.run(p, o);
  // Standstill as in bench/fidelity.py: the last sample where the TCP moves more than 0.005 mm.
  Kinematics kin(r, program_tool(r, p));
  auto last_moving = [&](auto&& joints_at, std::size_t from, std::size_t to) {
    std::size_t last = from;
    Eigen::Vector3d prev = kin.fk(joints_at(from)).translation();
    for (std::size_t k = from + 1; k <= to; ++k) {
      const Eigen::Vector3d p = kin.fk(joints_at(k)).translation();
      if ((p - prev).norm() > 0.005) last = k;
      prev = p;
    }
    return last;
  };
  const std::size_t k_rec = last_moving([&](std::size_t k) {
    Vector6d q;
    for (int j = 0; j < 6; ++j) q[j] = rows[k][j + 1];
    return q;
  }, k0, rows.size() - 1);
  const std::size_t k_emu = last_moving([&](std::size_t k) { return Vector6d(res.q.row(k).transpose()); }, 0,
                                        res.q.rows() - 1);
  const double T_rec = (k_rec - k0) * 0.004, T_emu = k_emu * 0.004;
  (void)k1;
  EXPECT_NEAR(T_emu, T_rec, 0.02 * T_rec);
  // Final joints: the program's last target.
  EXPECT_LT((res.q.bottomRows<1>().transpose() - *p.primitives.back().target.joints_rad).cwiseAbs().maxCoeff(), 1e-4);
}

TEST(Controller, ConfigurationChangeInsideAMoveIsAWarning) {
  const RobotModel r = abb();
  const Controller ctl(r, "paint_gun");
  Kinematics kin(r, "paint_gun");
  Vector6d q1 = home();
  q1[1] += 0.05;
  const Pose T1 = kin.fk(q1);
  // The same pose with the wrist flipped: q4 + pi, -q5, q6 + pi.
  Vector6d flipped = q1;
  flipped[3] += M_PI;
  flipped[4] = -flipped[4];
  flipped[5] += M_PI;
  ASSERT_LT((kin.fk(flipped).translation() - T1.translation()).norm(), 1e-6);
  Program p;
  p.robot = r.name();
  p.tool = "paint_gun";
  p.start_joints_rad = home();
  p.primitives.push_back(Primitive::move_l(Target::from_pose(T1, flipped), abb_speed("v200"), abb_zone("fine")));
  const EmulationResult res = ctl.run(p);
  bool found = false;
  for (const auto& w : res.warnings)
    if (w.code == "configuration" && w.primitive == 0) found = true;
  EXPECT_TRUE(found);
  EXPECT_TRUE(res.q.allFinite());
}

namespace {

ControllerProfile deflection_profile(const RobotModel& r, double w_rad_s) {
  ControllerProfile prof = ControllerProfile::for_robot(r);
  prof.servo_model = ServoModel::Deflection;
  prof.servo_compliance_s2 << 4e-4, 3e-4, 1.5e-4, 1e-4, 5e-5, 3e-4;
  prof.servo_tangential_compliance_s2.reset();  // one compliance for the whole acceleration
  prof.servo_tangential_speed_softening = 0.0;
  prof.servo_tangential_softening_exponent = 2.0;
  prof.servo_tangential_softening_window_s = 0.0;
  prof.servo_compliance_matrix_s2.reset();       // per joint
  prof.servo_coupling_window_s = 0.0;
  prof.servo_curvature_smoothing_s = 0.0;      // the curvature part sample by sample
  prof.servo_swing_inertia_radius_mm = 0.0;    // no J1 inertia-rate term
  prof.servo_arm_compliance.reset();            // no configuration-dependent arm compliance
  prof.servo_along_path_lead_share = 1.0;       // the joints as deflected, timing included
  prof.servo_natural_frequency_rad_s.setConstant(w_rad_s);
  prof.servo_damping.setConstant(0.9);
  prof.servo_delay_s.setZero();
  return prof;
}

// Time (s) at which a sampled speed first crosses `level` upwards after sample `from`, interpolated.
double crossing_time(const EmulationResult& res, double level, std::size_t from = 0) {
  for (std::size_t k = std::max<std::size_t>(from, 1); k < res.tcp_speed_mm_s.size(); ++k) {
    const double a = res.tcp_speed_mm_s[k - 1], b = res.tcp_speed_mm_s[k];
    if (a < level && b >= level) return res.t[k - 1] + (level - a) / (b - a) * (res.t[k] - res.t[k - 1]);
  }
  return std::nan("");
}

}  // namespace

TEST(Controller, DeflectionServoIsTheReferencePlusComplianceTimesJointAcceleration) {
  const RobotModel r = abb();
  // Unfiltered (w = 0), no delay: q = r + C (r[k+1] - 2 r[k] + r[k-1]) / dt^2 at every sample.
  const ControllerProfile prof = deflection_profile(r, 0.0);
  const Controller ctl(r, r.tool("paint_gun").flange_T_tcp, prof);
  const Program p = line_program(r, home(), {{0, 300, 0}, {0, 200, -150}}, abb_speed("v1000"), abb_zone("z20"));
  EmulationOptions o;
  o.tcp = true;
  const EmulationResult res = ctl.run(p, o);
  const double dt = prof.sample_period_s * prof.log_clock_factor;
  double worst = 0.0, largest = 0.0;
  for (Eigen::Index k = 1; k + 1 < res.q.rows(); ++k) {
    const Vector6d rdd = (res.q_reference.row(k + 1) - 2.0 * res.q_reference.row(k) + res.q_reference.row(k - 1)).transpose() / (dt * dt);
    const Vector6d d = (res.q.row(k) - res.q_reference.row(k)).transpose();
    worst = std::max(worst, (d - prof.servo_compliance_s2.cwiseProduct(rdd)).cwiseAbs().maxCoeff());
    largest = std::max(largest, d.cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-9);
  EXPECT_GT(largest, 1e-5);  // the deflection is really there
  // It ends on the target, at rest.
  EXPECT_LT((res.q.bottomRows<1>() - res.q_reference.bottomRows<1>()).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(Controller, DeflectionServoKeepsTheReferenceTiming) {
  const RobotModel r = abb();
  const ControllerProfile prof = deflection_profile(r, 120.0);
  const Controller ctl(r, r.tool("paint_gun").flange_T_tcp, prof);
  const Program p = line_program(r, home(), {{0, 600, 0}}, abb_speed("v1500"), abb_zone("fine"));
  EmulationOptions o;
  o.tcp = true;
  const EmulationResult dyn = ctl.run(p, o), kin = ctl.run(p, kinematic());
  // The filter shapes only the deflection: the motion starts and ends with the reference (unlike a
  // low-pass of the joints, which stretches ramps and stops).
  EXPECT_NEAR(dyn.cycle_time_s, kin.cycle_time_s, 0.06);
  // Against its own reference (re-indexed to the output grid): progress along the line.
  Kinematics fk(r, "paint_gun");
  double lead = 0.0;
  for (Eigen::Index k = 0; k < dyn.q.rows(); ++k) {
    const Eigen::Vector3d ref = fk.fk(Vector6d(dyn.q_reference.row(k).transpose())).translation();
    lead = std::max(lead, std::abs(dyn.tcp_position(k, 1) - ref.y()));
  }
  EXPECT_LT(lead, 10.0);  // progress along the line: the deflection C a only (mm), no lag of tens of mm
  const Eigen::Vector3d a = dyn.tcp_position.row(0).transpose(), b = a + Eigen::Vector3d(0, 600, 0);
  double worst = 0.0;
  for (Eigen::Index k = 0; k < dyn.tcp_position.rows(); ++k)
    worst = std::max(worst, distance_to_segment(dyn.tcp_position.row(k).transpose(), a, b));
  EXPECT_GT(worst, 0.05);
  EXPECT_LT(worst, 10.0);
  EXPECT_LT((dyn.tcp_position.bottomRows<1>().transpose() - b).norm(), 1e-3);
}

TEST(Controller, RampDurationFollowsTheSpeedChange) {
  const RobotModel r = abb();
  ControllerProfile prof = ControllerProfile::for_robot(r);
  prof.log_clock_factor = 1.0;
  prof.max_mean_acceleration_mm_s2 = 1e6;  // no cap: the law alone
  Kinematics kin(r, "paint_gun");
  const Pose T0 = kin.fk(home());
  Program p;
  p.robot = r.name();
  p.tool = "paint_gun";
  p.start_joints_rad = home();
  // 400 mm at v500, then 500 mm further on the same line at v1000: a speed-up 500 -> 1000 mm/s.
  p.primitives.push_back(Primitive::move_l(Target::from_pose(shifted(T0, {0, 400, 0})), abb_speed("v500"), abb_zone("z10")));
  p.primitives.push_back(Primitive::move_l(Target::from_pose(shifted(T0, {0, 900, 0})), abb_speed("v1000"), abb_zone("fine")));
  auto speed_up_time = [&](bool by_change) {
    ControllerProfile q = prof;
    q.ramp_by_speed_change = by_change;
    const Controller ctl(r, r.tool("paint_gun").flange_T_tcp, q);
    const EmulationResult res = ctl.run(p, kinematic());
    const double t_plateau = crossing_time(res, 499.0);
    std::size_t k = 0;
    while (k < res.t.size() && res.t[k] < t_plateau + 0.05) ++k;
    // sin^2 from 1 % to 99 % of the change lasts (2/pi)(asin(sqrt .99) - asin(sqrt .01)) T = 0.8724 T.
    return (crossing_time(res, 995.0, k) - crossing_time(res, 505.0, k)) / 0.87241;
  };
  const double T500 = prof.ramp_time_s + prof.ramp_time_per_speed_s * 0.5;
  const double T1000 = prof.ramp_time_s + prof.ramp_time_per_speed_s * 1.0;
  EXPECT_NEAR(speed_up_time(true), T500, 0.01);           // a ramp of dv = 500 mm/s lasts T(500)
  EXPECT_NEAR(speed_up_time(false), 0.5 * T1000, 0.01);  // constant acceleration 1000 / T(1000)
}

TEST(Controller, PeakBetweenFinePointsIsATruncatedRampAndItsMirror) {
  const RobotModel r = abb();
  ControllerProfile prof = ControllerProfile::for_robot(r);
  prof.log_clock_factor = 1.0;
  prof.ramp_by_speed_change = true;
  prof.brake_only_to_stop = true;
  prof.rest_ramp_extra_s = 0.0;
  // Three 80 mm legs through intermediate fine points at v1000: never at the programmed speed.
  const Program p = line_program(r, home(), {{0, 80, 0}, {0, 80, 0}, {0, 80, 0}}, abb_speed("v1000"), abb_zone("fine"));
  auto peak_shape = [&](bool truncation, double& peak, double& accel_before_peak, double& rise, double& fall) {
    ControllerProfile q = prof;
    q.ramp_truncation = truncation;
    const Controller ctl(r, r.tool("paint_gun").flange_T_tcp, q);
    const EmulationResult res = ctl.run(p, kinematic());
    // The middle leg: between the two fine passes (speed minima near 80 and 160 mm).
    std::vector<double> s(res.t.size(), 0.0);
    for (std::size_t k = 1; k < s.size(); ++k) s[k] = s[k - 1] + (res.tcp_position.row(k) - res.tcp_position.row(k - 1)).norm();
    std::size_t a = 0, b = 0, m = 0;
    for (std::size_t k = 0; k < s.size(); ++k) {
      if (s[k] < 80.0) a = k;
      if (s[k] < 160.0) b = k;
    }
    peak = 0.0;
    for (std::size_t k = a; k <= b; ++k)
      if (res.tcp_speed_mm_s[k] > peak) {
        peak = res.tcp_speed_mm_s[k];
        m = k;
      }
    double a_max = 0.0;
    for (std::size_t k = a + 1; k <= m; ++k)
      a_max = std::max(a_max, (res.tcp_speed_mm_s[k] - res.tcp_speed_mm_s[k - 1]) / res.sample_period_s);
    accel_before_peak = (res.tcp_speed_mm_s[m - 1] - res.tcp_speed_mm_s[m - 2]) / res.sample_period_s / a_max;
    rise = res.t[m] - res.t[a];
    fall = res.t[b] - res.t[m];
  };
  double peak_t, acc_t, rise_t, fall_t, peak_f, acc_f, rise_f, fall_f;
  peak_shape(true, peak_t, acc_t, rise_t, fall_t);
  peak_shape(false, peak_f, acc_f, rise_f, fall_f);
  // Truncated: still accelerating hard just before the peak (a complete sin^2 ramp has zero
  // acceleration at its end); symmetric (the braking mirrors the rise) in both cases.
  EXPECT_GT(acc_t, 0.5);  // fraction of the ramp's largest acceleration, ~6 ms before the peak
  EXPECT_LT(std::abs(acc_f), 0.3);
  EXPECT_NEAR(rise_t, fall_t, 2.5 * 0.004);
  EXPECT_NEAR(rise_f, fall_f, 2.5 * 0.004);
  EXPECT_LT(peak_t, 1000.0);
  EXPECT_LT(peak_f, 1000.0);
}

TEST(Controller, RampsFromRestLastLongerByTheProfileExtra) {
  const RobotModel r = abb();
  ControllerProfile prof = ControllerProfile::for_robot(r);
  prof.log_clock_factor = 1.0;
  prof.ramp_by_speed_change = true;
  prof.max_mean_acceleration_mm_s2 = 1e6;  // no cap: the law alone
  const Program p = line_program(r, home(), {{0, 700, 0}}, abb_speed("v1000"), abb_zone("fine"));
  auto start_ramp = [&](double extra) {
    ControllerProfile q = prof;
    q.rest_ramp_extra_s = extra;
    const Controller ctl(r, r.tool("paint_gun").flange_T_tcp, q);
    const EmulationResult res = ctl.run(p, kinematic());
    return (crossing_time(res, 990.0) - crossing_time(res, 10.0)) / 0.87241;  // sin^2 from 1 % to 99 %
  };
  const double T1000 = prof.ramp_time_s + prof.ramp_time_per_speed_s * 1.0;
  EXPECT_NEAR(start_ramp(0.0), T1000, 0.01);
  EXPECT_NEAR(start_ramp(0.05), T1000 + 0.05, 0.01);
}

TEST(Controller, SmallZonesCapTheCornerSpeedByTheCornerTime) {
  // Collinear MoveL at v1500: a z1 corner (2.04 mm of corner path) may not be passed in less than
  // corner_min_time_s, a z10 corner is long enough not to slow down.
  const RobotModel r = abb();
  ControllerProfile prof = ControllerProfile::for_robot(r);
  prof.log_clock_factor = 1.0;
  prof.corner_min_time_s = 0.0026;
  const Controller ctl(r, r.tool("paint_gun").flange_T_tcp, prof);
  auto slowest_mid_path = [&](const char* zone) {
    const Program p = line_program(r, home(), {{0, 400, 0}, {0, 400, 0}}, abb_speed("v1500"), abb_zone(zone));
    const EmulationResult res = ctl.run(p, kinematic());
    const Eigen::Vector3d w = res.tcp_position.row(0).transpose() + Eigen::Vector3d(0, 400, 0);
    double v = 1e9;
    for (Eigen::Index k = 0; k < res.tcp_position.rows(); ++k)
      if ((res.tcp_position.row(k).transpose() - w).norm() < 30.0) v = std::min(v, res.tcp_speed_mm_s[k]);
    return v;
  };
  const double cap = 2.0 * 1.02 * 1.0 / 0.0026;  // 785 mm/s
  EXPECT_NEAR(slowest_mid_path("z1"), cap, 0.03 * cap);
  EXPECT_GT(slowest_mid_path("z10"), 1450.0);
  prof.corner_min_time_s = 0.0;
  const Controller free(r, r.tool("paint_gun").flange_T_tcp, prof);
  const Program p = line_program(r, home(), {{0, 400, 0}, {0, 400, 0}}, abb_speed("v1500"), abb_zone("z1"));
  const EmulationResult res = free.run(p, kinematic());
    double v = 1e9;
  for (std::size_t k = res.tcp_speed_mm_s.size() / 3; k < 2 * res.tcp_speed_mm_s.size() / 3; ++k) v = std::min(v, res.tcp_speed_mm_s[k]);
  EXPECT_GT(v, 1450.0);  // without the corner time the collinear corner is not slowed
  prof.corner_min_time_s = -1.0;
  EXPECT_THROW(prof.check(), InvalidInputError);
}

namespace {
// The ABB profile with the corner speed left to the turn budget: no shortest corner time, joint
// acceleration and normal acceleration limits raised out of the way, the log clock at 1.
// Each value of `bad` in `field` makes check() throw a message that names `name`.
void expect_check_names(ControllerProfile prof, double ControllerProfile::*field, std::initializer_list<double> bad,
                        const char* name) {
  for (double v : bad) {
    prof.*field = v;
    EXPECT_CONTAINS(curvetrack::testing::message_of<InvalidInputError>([&] { prof.check(); }), name);
  }
}

ControllerProfile turn_budget_only_profile(const RobotModel& r) {
  ControllerProfile prof = ControllerProfile::for_robot(r);
  prof.log_clock_factor = 1.0;
  prof.corner_min_time_s = 0.0;
  prof.joint_acceleration_scale = 50.0;
  prof.max_normal_acceleration_mm_s2 = 1e9;
  return prof;
}
}  // namespace

TEST(Controller, CornerTurnBudgetSetsTheDipByTurnAngleAndCornerLength) {
  // Two MoveL legs turning by theta at v1500: the slowest speed in the corner is the turn budget
  // 300 mm/s (L / 10 mm)^0.3 / (2 sin(theta / 2)) for a corner path of length L ~ 2 x 1.02 x zone,
  // wherever the joint limits allow more (their scale is raised here so that only the budget binds).
  const RobotModel r = abb();
  ControllerProfile prof = turn_budget_only_profile(r);
  prof.corner_turn_speed_mm_s = 300.0;
  prof.corner_turn_exponent = 0.3;
  prof.corner_turn_angle_exponent = 1.0;
  auto slowest_corner_speed = [&](const ControllerProfile& pr, double theta_deg, const char* zone) {
    const double th = theta_deg * M_PI / 180.0;
    const Eigen::Vector3d leg2 = 400.0 * Eigen::Vector3d(std::sin(th), std::cos(th), 0.0);
    const Program p = line_program(r, home(), {{0, 400, 0}, leg2}, abb_speed("v1500"), abb_zone(zone));
    const EmulationResult res = Controller(r, r.tool("paint_gun").flange_T_tcp, pr).run(p, kinematic());
    const Eigen::Vector3d w = res.tcp_position.row(0).transpose() + Eigen::Vector3d(0, 400, 0);
    double v = 1e9;
    for (Eigen::Index k = 0; k < res.tcp_position.rows(); ++k)
      if ((res.tcp_position.row(k).transpose() - w).norm() < 60.0) v = std::min(v, res.tcp_speed_mm_s[k]);
    return v;
  };
  auto budget = [](double theta_deg, double zone_mm) {
    return 300.0 * std::pow(2.04 * zone_mm / 10.0, 0.3) / (2.0 * std::sin(0.5 * theta_deg * M_PI / 180.0));
  };
  // The corner path is shorter than 2.04 zone, the more so the sharper the turn (it cuts the corner):
  // within 2 % at 30 degrees, 4 % at 60.
  EXPECT_NEAR(slowest_corner_speed(prof, 30.0, "z20"), budget(30.0, 20.0), 0.02 * budget(30.0, 20.0));
  EXPECT_NEAR(slowest_corner_speed(prof, 30.0, "z50"), budget(30.0, 50.0), 0.02 * budget(30.0, 50.0));
  EXPECT_NEAR(slowest_corner_speed(prof, 60.0, "z50"), budget(60.0, 50.0), 0.04 * budget(60.0, 50.0));
  // v ~ L^0.3, not the curvature limit's L^0.5: z50 against z20 at the same turn.
  EXPECT_NEAR(slowest_corner_speed(prof, 30.0, "z50") / slowest_corner_speed(prof, 30.0, "z20"), std::pow(2.5, 0.3), 0.03);
  // A gentle turn is not slowed; without the budget the 30-degree z50 corner is not either.
  EXPECT_GT(slowest_corner_speed(prof, 2.0, "z20"), 1450.0);
  ControllerProfile off = prof;
  off.corner_turn_speed_mm_s = 0.0;
  EXPECT_GT(slowest_corner_speed(off, 30.0, "z50"), 1450.0);
  // With the ABB's angle exponent 0.5 the speed goes as (2 sin(theta / 2))^-0.5: a 15 degree corner
  // passes sqrt(sin 15 / sin 7.5) = 1.41 x faster than a 30 degree one, not 1.98 x.
  ControllerProfile half = prof;
  half.corner_turn_angle_exponent = 0.5;
  const double ratio = slowest_corner_speed(half, 15.0, "z20") / slowest_corner_speed(half, 30.0, "z20");
  EXPECT_NEAR(ratio, std::sqrt(std::sin(15.0 * M_PI / 180.0) / std::sin(7.5 * M_PI / 180.0)), 0.04);
  // (z10: at z20 the exponent-1 law lets the 15 degree corner through at the programmed speed.)
  EXPECT_NEAR(slowest_corner_speed(prof, 15.0, "z10") / slowest_corner_speed(prof, 30.0, "z10"),
              std::sin(15.0 * M_PI / 180.0) / std::sin(7.5 * M_PI / 180.0), 0.06);
  prof.corner_turn_speed_mm_s = -1.0;
  EXPECT_THROW(prof.check(), InvalidInputError);
  prof.corner_turn_speed_mm_s = 300.0;
  prof.corner_turn_exponent = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(prof.check(), InvalidInputError);
  prof.corner_turn_exponent = 0.3;
  expect_check_names(prof, &ControllerProfile::corner_turn_angle_exponent, {0.0, -0.5, std::numeric_limits<double>::quiet_NaN()},
                     "corner_turn_angle_exponent");
}

TEST(Controller, OrientationTurnBudgetSlowsJunctionsWhereTheRotationRateJumps) {
  // Two collinear 400 mm MoveL legs at v1500: the tool turns 10 deg about base x along the first and
  // 10 deg about base z along the second, so the position path is straight and the rotation rate
  // (0.025 deg/mm) turns by 90 deg at the junction: dk = 0.025 sqrt(2) deg/mm.  In the middle of the
  // corner the speed is at most (20 + 0.88 w) deg/s / dk, w = 1.02 x pzone_ori (15 mm at z10, 30 at z20).
  const RobotModel r = abb();
  ControllerProfile prof = turn_budget_only_profile(r);
  prof.orientation_turn_rate_deg_s = 20.0;
  prof.orientation_turn_rate_per_mm_deg_s = 0.88;
  Kinematics kin(r, "paint_gun");
  const Pose T0 = kin.fk(home());
  auto turned = [&](const Eigen::Vector3d& d, const Eigen::Matrix3d& R) {
    Pose T = shifted(T0, d);
    T.linear() = R * T0.linear();
    return T;
  };
  const double a = 10.0 * M_PI / 180.0;
  const Eigen::Matrix3d R1 = Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Matrix3d R2 = Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix() * R1;
  auto slowest_junction_speed = [&](const ControllerProfile& pr, const char* zone) {
    Program p;
    p.robot = r.name();
    p.tool = "paint_gun";
    p.start_joints_rad = home();
    p.primitives.push_back(Primitive::move_l(Target::from_pose(turned({0, 400, 0}, R1)), abb_speed("v1500"), abb_zone(zone)));
    p.primitives.push_back(Primitive::move_l(Target::from_pose(turned({0, 800, 0}, R2)), abb_speed("v1500"), abb_zone("fine")));
    const EmulationResult res = Controller(r, r.tool("paint_gun").flange_T_tcp, pr).run(p, kinematic());
    const Eigen::Vector3d w = T0.translation() + Eigen::Vector3d(0, 400, 0);
    double v = 1e9;
    for (Eigen::Index k = 0; k < res.tcp_position.rows(); ++k)
      if ((res.tcp_position.row(k).transpose() - w).norm() < 60.0) v = std::min(v, res.tcp_speed_mm_s[k]);
    return v;
  };
  const double dk = 0.025 * std::sqrt(2.0);
  const double v10 = (20.0 + 0.88 * 1.02 * 15.0) / dk, v20 = (20.0 + 0.88 * 1.02 * 30.0) / dk;  // 947, 1326 mm/s
  EXPECT_NEAR(slowest_junction_speed(prof, "z10"), v10, 0.03 * v10);
  EXPECT_NEAR(slowest_junction_speed(prof, "z20"), v20, 0.03 * v20);
  // Off (the FANUC profile, the default), the straight junction is not slowed.
  ControllerProfile off = prof;
  off.orientation_turn_rate_deg_s = 0.0;
  EXPECT_GT(slowest_junction_speed(off, "z10"), 1450.0);
  expect_check_names(prof, &ControllerProfile::orientation_turn_rate_deg_s, {-1.0, std::numeric_limits<double>::quiet_NaN()},
                     "orientation_turn_rate_deg_s");
  expect_check_names(prof, &ControllerProfile::orientation_turn_rate_per_mm_deg_s, {-0.1}, "orientation_turn_rate_per_mm_deg_s");
}

TEST(Controller, ShallowCornerDipsRampOverTheDipFloorOfTheirTopSpeed) {
  // A 30 degree z20 corner at v1000 whose only limit is the turn budget (~885 mm/s): a dip of ~12 %.
  // The ramp law alone plans it as a change of half the top speed and brakes in ~0.02 s; the floor
  // stretches both ramps to dip_ramp_time_per_speed_s x 1 m/s, as the ABB logs show (~0.1 s).
  const RobotModel r = abb();
  ControllerProfile prof = turn_budget_only_profile(r);
  const double th = 30.0 * M_PI / 180.0;
  const Program p = line_program(r, home(), {{0, 400, 0}, 400.0 * Eigen::Vector3d(std::sin(th), std::cos(th), 0.0)}, abb_speed("v1000"),
                                 abb_zone("z20"));
  struct Dip {
    double v_min, down_s, up_s;
  };
  auto dip = [&](const ControllerProfile& pr) {
    const EmulationResult res = Controller(r, r.tool("paint_gun").flange_T_tcp, pr).run(p, kinematic());
    const std::vector<double>& v = res.tcp_speed_mm_s;
    const long n = static_cast<long>(v.size());
    long k_min = n / 4;
    for (long k = n / 4; k < 3 * n / 4; ++k)
      if (v[k] < v[k_min]) k_min = k;
    const double top = *std::max_element(v.begin(), v.begin() + k_min);  // the plateau before the corner
    const double dv = top - v[k_min];
    // 1 % .. 99 % of the change on each side: 0.8724 of a sin^2 ramp's duration.
    auto time_at = [&](double level, long from, int dir) {
      for (long k = from; k > 0 && k + 1 < n; k += dir)
        if ((v[k] - level) * (v[k + dir] - level) <= 0) return res.t[static_cast<std::size_t>(k)];
      return std::nan("");
    };
    const double hi = top - 0.01 * dv, lo = v[k_min] + 0.01 * dv;
    return Dip{v[k_min], (time_at(lo, k_min, -1) - time_at(hi, k_min, -1)) / 0.8724,
               (time_at(hi, k_min, +1) - time_at(lo, k_min, +1)) / 0.8724};
  };
  ControllerProfile off = prof;
  off.dip_ramp_time_per_speed_s = 0.0;
  prof.dip_ramp_time_per_speed_s = 0.1;
  const Dip a = dip(off), b = dip(prof);
  EXPECT_LT(a.v_min, 0.92 * 1000.0);
  EXPECT_NEAR(b.v_min, a.v_min, 0.005 * a.v_min);  // the same corner speed, reached more gently
  EXPECT_LT(a.down_s, 0.04);
  EXPECT_NEAR(b.down_s, 0.1, 0.004);
  EXPECT_NEAR(b.up_s, 0.1, 0.004);
  // Ramps from rest are not floored: the start is the same.
  const EmulationResult ra = Controller(r, r.tool("paint_gun").flange_T_tcp, off).run(p, kinematic());
  const EmulationResult rb = Controller(r, r.tool("paint_gun").flange_T_tcp, prof).run(p, kinematic());
  EXPECT_NEAR(crossing_time(ra, 900.0), crossing_time(rb, 900.0), 1e-9);
  expect_check_names(prof, &ControllerProfile::dip_ramp_time_per_speed_s, {-0.1, std::numeric_limits<double>::quiet_NaN()}, "dip_ramp_time_per_speed_s");
  // The top speed the floor counts is capped: at 500 mm/s the ramps take 0.1 s/(m/s) x 0.5 m/s (still
  // longer than the ramp law's own), at or above the top speed nothing changes.
  ControllerProfile capped = prof;
  capped.dip_ramp_speed_cap_mm_s = 500.0;
  const Dip c = dip(capped);
  EXPECT_NEAR(c.v_min, a.v_min, 0.005 * a.v_min);
  EXPECT_NEAR(c.down_s, 0.05, 0.004);
  EXPECT_NEAR(c.up_s, 0.05, 0.004);
  for (const double cap : {1000.0, 2000.0}) {
    capped.dip_ramp_speed_cap_mm_s = cap;
    const Dip d = dip(capped);
    EXPECT_EQ(d.down_s, b.down_s) << cap;
    EXPECT_EQ(d.up_s, b.up_s) << cap;
  }
  expect_check_names(prof, &ControllerProfile::dip_ramp_speed_cap_mm_s, {-1.0, std::numeric_limits<double>::quiet_NaN()}, "dip_ramp_speed_cap_mm_s");
}

TEST(Controller, RampJointLimitLengthensRampsThatLoadAJointBeyondIt) {
  // A 900 mm MoveL at v1500, kinematic: every ramp's path-acceleration part |q'_j| s'' stays within
  // ramp_joint_acceleration_scale x the joint's acceleration limit, the ramps keep their S shape and
  // last longer; a scale that never binds changes nothing.
  const RobotModel r = abb();
  ControllerProfile prof = ControllerProfile::for_robot(r);
  prof.log_clock_factor = 1.0;
  const Program p = line_program(r, home(), {{0, 900, 0}}, abb_speed("v1500"), abb_zone("fine"));
  auto run = [&](const ControllerProfile& pr) { return Controller(r, r.tool("paint_gun").flange_T_tcp, pr).run(p, kinematic()); };
  // Peak over the run of max_j |q'_j s''| / alpha_j(q), from the samples (q' s' = dq/dt).
  auto peak_load = [&](const EmulationResult& res) {
    const Eigen::Index n = res.q.rows();
    const double dt = res.sample_period_s;
    double peak = 0.0;
    for (Eigen::Index k = 1; k + 1 < n; ++k) {
      const double v = res.tcp_speed_mm_s[k];
      if (v < 50.0) continue;  // q' = q_dot / v is noisy near rest, where the load is small anyway
      const double sdd = (res.tcp_speed_mm_s[k + 1] - res.tcp_speed_mm_s[k - 1]) / (2.0 * dt);
      const Vector6d qd = (res.q.row(k + 1) - res.q.row(k - 1)).transpose() / (2.0 * dt);
      const Vector6d alpha = r.acceleration_limits().at(res.q.row(k).transpose());
      for (int j = 0; j < 6; ++j) peak = std::max(peak, std::abs(qd[j] / v * sdd) / alpha[j]);
    }
    return peak;
  };
  ControllerProfile off = prof;
  off.ramp_joint_acceleration_scale = 0.0;
  const EmulationResult free_run = run(off);
  const double free_load = peak_load(free_run);
  ASSERT_GT(free_load, 0.5);
  prof.ramp_joint_acceleration_scale = 0.5 * free_load;
  const EmulationResult held = run(prof);
  EXPECT_LT(peak_load(held), 1.03 * prof.ramp_joint_acceleration_scale);
  EXPECT_GT(peak_load(held), 0.85 * prof.ramp_joint_acceleration_scale);  // it binds, at the sin^2 peak
  // Half the acceleration: both ramps take about twice as long, the plateau speed is the same.
  const double t_free = free_run.t.back(), t_held = held.t.back();
  EXPECT_GT(t_held, t_free + 0.15);
  EXPECT_NEAR(*std::max_element(held.tcp_speed_mm_s.begin(), held.tcp_speed_mm_s.end()),
              *std::max_element(free_run.tcp_speed_mm_s.begin(), free_run.tcp_speed_mm_s.end()), 1.0);
  prof.ramp_joint_acceleration_scale = 100.0;
  const EmulationResult loose = run(prof);
  ASSERT_EQ(loose.q.rows(), free_run.q.rows());
  EXPECT_EQ((loose.q - free_run.q).cwiseAbs().maxCoeff(), 0.0);
  expect_check_names(prof, &ControllerProfile::ramp_joint_acceleration_scale, {-1.0, std::numeric_limits<double>::quiet_NaN()}, "ramp_joint_acceleration_scale");
}

TEST(Controller, TangentialComplianceDeflectsOnlyWhereThePathSpeedChanges) {
  const RobotModel r = abb();
  ControllerProfile prof = deflection_profile(r, 0.0);  // unfiltered: the deflection is C a sample by sample
  const Program p = line_program(r, home(), {{0, 800, 0}}, abb_speed("v500"), abb_zone("fine"));
  EmulationOptions o;
  o.tcp = true;
  auto run = [&](const ControllerProfile& pr) { return Controller(r, r.tool("paint_gun").flange_T_tcp, pr).run(p, o); };
  const EmulationResult one = run(prof);
  // The same compliance for both parts is the single-compliance model.
  prof.servo_tangential_compliance_s2 = prof.servo_compliance_s2;
  const EmulationResult same = run(prof);
  ASSERT_EQ(one.q.rows(), same.q.rows());
  EXPECT_LT((one.q - same.q).cwiseAbs().maxCoeff(), 1e-12);
  // Only the tangential part: no deflection on the plateau (constant speed), some in the ramps.
  const Vector6d c = prof.servo_compliance_s2;
  prof.servo_compliance_s2.setZero();
  prof.servo_tangential_compliance_s2 = c;
  const EmulationResult tang = run(prof);
  double plateau = 0.0, ramps = 0.0;
  for (Eigen::Index k = 0; k < tang.q.rows(); ++k) {
    const double d = (tang.q.row(k) - tang.q_reference.row(k)).cwiseAbs().maxCoeff();
    const bool middle = 4 * k > tang.q.rows() && 4 * k < 3 * tang.q.rows();  // 1.6 s at v500, ramps ~0.15 s
    double& slot = middle ? plateau : ramps;
    slot = std::max(slot, d);
  }
  EXPECT_LT(plateau, 1e-4 * ramps);
  EXPECT_GT(ramps, 1e-5);
  // Only the curvature part: the plateau bows as with the single compliance.
  prof.servo_compliance_s2 = c;
  prof.servo_tangential_compliance_s2 = Vector6d::Zero();
  const EmulationResult curv = run(prof);
  const Eigen::Index mid = curv.q.rows() / 2;
  const Vector6d bow = (one.q.row(mid) - one.q_reference.row(mid)).transpose();
  const Vector6d bow_curv = (curv.q.row(mid) - curv.q_reference.row(mid)).transpose();
  EXPECT_GT(bow.cwiseAbs().maxCoeff(), 1e-8);
  EXPECT_LT((bow_curv - bow).cwiseAbs().maxCoeff(), 0.01 * bow.cwiseAbs().maxCoeff());
  // Bad values and inputs are named.
  prof.servo_tangential_compliance_s2 = Vector6d::Constant(-1e-4);
  EXPECT_CONTAINS(curvetrack::testing::message_of<InvalidInputError>([&] { prof.check(); }), "tangential_compliance_s2");
  ServoResponse sv = ServoResponse::of(deflection_profile(r, 0.0));
  sv.tangential_compliance_s2 = Vector6d::Zero();
  long offset = 0;
  EXPECT_THROW(track_reference(std::vector<Vector6d>(5, home()), {}, 0.004, sv, 1e-6, offset), InvalidInputError);
}

TEST(Controller, TangentialSofteningDividesThePathAccelerationPartByAPowerOfTheSpeed) {
  // A joint path q(s) = q0 + e s + b s^2 (s in mm) run at the constant path acceleration a = 10 m/s^2
  // from rest up to 2.5 m/s, unfiltered: the path-acceleration part deflects by C_t e' a / (1 + beta (v
  // / 1 m/s)^p) sample by sample (e' = dq/ds there), the curvature part as before.
  const double dt = 0.004, a_mm_s2 = 1e4, beta = 0.3;
  Vector6d e, b;
  e << 1e-4, -2e-4, 3e-4, 5e-4, -4e-4, 6e-4;  // rad/mm
  b << 2e-8, 1e-8, -3e-8, 0, 4e-8, -1e-8;     // rad/mm^2
  std::vector<Vector6d> ref;
  std::vector<double> s_mm;
  for (int k = 0; k <= 62; ++k) {
    const double s = 0.5 * a_mm_s2 * (k * dt) * (k * dt);
    s_mm.push_back(s);
    ref.push_back(home() + e * s + b * s * s);
  }
  // The deflection at every interior reference sample.
  auto deflection = [&](const ServoResponse& response) {
    long offset = 0;
    const std::vector<Vector6d> out = track_reference(ref, s_mm, dt, response, 1e-9, offset);
    std::vector<Vector6d> d;
    for (std::size_t k = 1; k + 1 < ref.size(); ++k) d.push_back(out[k + offset] - ref[k]);
    return d;
  };
  auto softened = [&](ServoResponse sv, double p) {
    sv.tangential_speed_softening = beta;
    sv.tangential_softening_exponent = p;
    return sv;
  };
  ServoResponse tangential = ServoResponse::of(deflection_profile(abb(), 0.0));
  tangential.compliance_s2.setZero();
  tangential.tangential_compliance_s2 = Vector6d::Constant(4e-4);
  const std::vector<Vector6d> plain = deflection(tangential);
  for (const double p : {2.0, 3.0}) {
    const std::vector<Vector6d> soft = deflection(softened(tangential, p));
    ASSERT_EQ(soft.size(), plain.size());
    double worst = 0.0, largest = 0.0;
    for (std::size_t i = 0; i < plain.size(); ++i) {
      const std::size_t k = i + 1;
      const double v_m_s = (s_mm[k + 1] - s_mm[k - 1]) / (2.0 * dt) * 1e-3;
      worst = std::max(worst, (soft[i] - plain[i] / (1.0 + beta * std::pow(v_m_s, p))).cwiseAbs().maxCoeff());
      largest = std::max(largest, plain[i].cwiseAbs().maxCoeff());
    }
    EXPECT_GT(largest, 1e-4);  // C_t e a at 10 m/s^2: 4e-4 x 6e-4 x 1e4 = 2.4 mrad on J6
    EXPECT_LT(worst, 1e-9 * largest) << "exponent " << p;
    // At 2.5 m/s the path-acceleration part is less than half of the unsoftened one.
    EXPECT_LT(soft.back().cwiseAbs().maxCoeff(), 0.5 * plain.back().cwiseAbs().maxCoeff());
  }
  // With a window the speed is the highest within +- the window: here, speeding up all along, the one
  // five samples (20 ms) later, up to the last interior sample.
  {
    ServoResponse sv = softened(tangential, 3.0);
    sv.tangential_softening_window_s = 0.02;
    const std::vector<Vector6d> soft = deflection(sv), own = deflection(softened(tangential, 3.0));
    double worst = 0.0, lower = 0.0;
    for (std::size_t i = 0; i < plain.size(); ++i) {
      const std::size_t k = i + 1, m = std::min(k + 5, s_mm.size() - 2);
      const double v_m_s = (s_mm[m + 1] - s_mm[m - 1]) / (2.0 * dt) * 1e-3;
      worst = std::max(worst, (soft[i] - plain[i] / (1.0 + beta * std::pow(v_m_s, 3.0))).cwiseAbs().maxCoeff());
      lower = std::max(lower, (own[i] - soft[i]).cwiseAbs().maxCoeff());
    }
    EXPECT_LT(worst, 1e-9 * plain.back().cwiseAbs().maxCoeff());
    EXPECT_GT(lower, 1e-6);  // softer than with the sample's own speed
  }
  // The curvature part (C only) does not soften.
  ServoResponse curvature = tangential;
  curvature.compliance_s2.setConstant(3e-4);
  curvature.tangential_compliance_s2 = Vector6d::Zero();
  const std::vector<Vector6d> curv = deflection(curvature), curv_soft = deflection(softened(curvature, 2.0));
  double curv_largest = 0.0, curv_diff = 0.0;
  for (std::size_t i = 0; i < curv.size(); ++i) {
    curv_largest = std::max(curv_largest, curv[i].cwiseAbs().maxCoeff());
    curv_diff = std::max(curv_diff, (curv[i] - curv_soft[i]).cwiseAbs().maxCoeff());
  }
  EXPECT_GT(curv_largest, 1e-6);
  EXPECT_EQ(curv_diff, 0.0);
  // Bad values are named.
  const ControllerProfile prof = deflection_profile(abb(), 0.0);
  expect_check_names(prof, &ControllerProfile::servo_tangential_speed_softening, {-0.1, 101.0, std::numeric_limits<double>::quiet_NaN()},
                     "servo.tangential_speed_softening");
  expect_check_names(prof, &ControllerProfile::servo_tangential_softening_exponent, {0.0, 7.0, std::numeric_limits<double>::quiet_NaN()},
                     "servo.tangential_softening_exponent");
  expect_check_names(prof, &ControllerProfile::servo_tangential_softening_window_s, {-0.01, 2.0, std::numeric_limits<double>::quiet_NaN()},
                     "servo.tangential_softening_window_s");
}

TEST(Controller, SwingInertiaRateAddsTheCoriolisPartOfJ1sTorque) {
  // J1's torque d/dt(I1 q1') with I1 ~ r^2 + const (r: the wrist centre's distance from J1's axis) has
  // the part I1' q1': J1 deflects by a further C1 (r^2)' q1' / R^2.  r from the IRB 6640's geometry
  // (rsdata README): r = 320 + 1075 sin q2 + 200 sin(q2 + q3) + 1142.5 cos(q2 + q3) mm.
  const RobotModel r = abb();
  ControllerProfile prof = deflection_profile(r, 0.0);  // unfiltered: the deflection is C a sample by sample
  const double R = 2000.0;
  ControllerProfile swing = prof;
  swing.servo_swing_inertia_radius_mm = R;
  auto run = [&](const ControllerProfile& pr, const Program& p) {
    return Controller(r, r.tool("paint_gun").flange_T_tcp, pr).run(p, EmulationOptions{});
  };
  // Outward and sideways: J1 turns while the reach changes.
  const Program p = line_program(r, home(), {{300, 300, 0}}, abb_speed("v1000"), abb_zone("fine"));
  const EmulationResult a = run(prof, p), b = run(swing, p);
  ASSERT_EQ(a.q.rows(), b.q.rows());
  const double dt = prof.sample_period_s * prof.log_clock_factor;
  auto r2 = [](const Eigen::RowVectorXd& q) {
    const double x = 320 + 1075 * std::sin(q[1]) + 200 * std::sin(q[1] + q[2]) + 1142.5 * std::cos(q[1] + q[2]);
    return x * x;
  };
  double worst = 0.0, largest = 0.0, others = 0.0;
  for (Eigen::Index k = 1; k + 1 < a.q.rows(); ++k) {
    const double q1_dot = (b.q_reference(k + 1, 0) - b.q_reference(k - 1, 0)) / (2.0 * dt);
    const double r2_dot = (r2(b.q_reference.row(k + 1)) - r2(b.q_reference.row(k - 1))) / (2.0 * dt);
    const double expected = prof.servo_compliance_s2[0] * r2_dot * q1_dot / (R * R);
    worst = std::max(worst, std::abs((b.q(k, 0) - a.q(k, 0)) - expected));
    largest = std::max(largest, std::abs(expected));
    for (int j = 1; j < 6; ++j) others = std::max(others, std::abs(b.q(k, j) - a.q(k, j)));
  }
  EXPECT_GT(largest, 1e-6);  // about 0.01 mrad at 1 m/s here
  EXPECT_LT(worst, 1e-3 * largest);
  EXPECT_EQ(others, 0.0);
  // J1 alone (a joint move at constant reach): no inertia rate, the same output bit for bit.
  Program j1 = line_program(r, home(), {{0, 300, 0}}, abb_speed("v1000"), abb_zone("fine"));
  Vector6d q_end = home();
  q_end[0] += 0.4;
  j1.primitives = {Primitive::move_j(q_end, abb_speed("v1000"), abb_zone("fine"))};
  const EmulationResult c = run(prof, j1), d = run(swing, j1);
  ASSERT_EQ(c.q.rows(), d.q.rows());
  EXPECT_LT((c.q - d.q).cwiseAbs().maxCoeff(), 1e-15);
  // Bad values and inputs are named.
  swing.servo_swing_inertia_radius_mm = -1.0;
  EXPECT_CONTAINS(curvetrack::testing::message_of<InvalidInputError>([&] { swing.check(); }), "swing_inertia_radius_mm");
  ServoResponse sv = ServoResponse::of(prof);
  sv.swing_inertia_radius_mm = R;
  long offset = 0;
  EXPECT_THROW(track_reference(std::vector<Vector6d>(5, home()), {}, 0.004, sv, 1e-6, offset, {1.0, 2.0}), InvalidInputError);
}

TEST(Controller, CoupledComplianceDeflectsEachJointWithTheOthersAccelerations) {
  const RobotModel r = abb();
  ControllerProfile prof = deflection_profile(r, 0.0);  // unfiltered: the deflection is C a sample by sample
  const Program p = line_program(r, home(), {{0, 300, 0}, {0, 200, -150}}, abb_speed("v1000"), abb_zone("z20"));
  EmulationOptions o;
  o.tcp = true;
  auto run = [&](const ControllerProfile& pr) { return Controller(r, r.tool("paint_gun").flange_T_tcp, pr).run(p, o); };
  // The diagonal matrix is the per-joint model, with and without the tangential split, with one filter
  // for all joints and with filters of their own (each joint's read-ahead differs).
  for (int variant = 0; variant < 3; ++variant) {
    const bool split = variant > 0;
    ControllerProfile per_joint = prof;
    if (split) per_joint.servo_tangential_compliance_s2 = Vector6d::Constant(2e-4);
    if (variant == 2) per_joint.servo_natural_frequency_rad_s << 150, 150, 150, 120, 100, 120;
    ControllerProfile diag = per_joint;
    diag.servo_compliance_matrix_s2 = Matrix6d(per_joint.servo_compliance_s2.asDiagonal());
    diag.servo_compliance_s2.setConstant(1e-2);  // ignored when the matrix is set
    const EmulationResult a = run(per_joint), b = run(diag);
    ASSERT_EQ(a.q.rows(), b.q.rows());
    EXPECT_LT((a.q - b.q).cwiseAbs().maxCoeff(), 1e-12) << "variant " << variant;
  }
  // A coupling J1 <-> J3 only: joint 3 deflects by c a_1 and joint 1 by c a_3, the others not at all.
  const double c = 3e-4;
  Matrix6d C = Matrix6d::Zero();
  C(0, 2) = C(2, 0) = c;
  prof.servo_compliance_matrix_s2 = C;
  const EmulationResult res = run(prof);
  const double dt = prof.sample_period_s * prof.log_clock_factor;
  double worst = 0.0, largest = 0.0, others = 0.0;
  for (Eigen::Index k = 1; k + 1 < res.q.rows(); ++k) {
    const Vector6d rdd = (res.q_reference.row(k + 1) - 2.0 * res.q_reference.row(k) + res.q_reference.row(k - 1)).transpose() / (dt * dt);
    const Vector6d d = (res.q.row(k) - res.q_reference.row(k)).transpose();
    worst = std::max({worst, std::abs(d[2] - c * rdd[0]), std::abs(d[0] - c * rdd[2])});
    largest = std::max(largest, std::abs(d[2]));
    others = std::max({others, std::abs(d[1]), std::abs(d[3]), std::abs(d[4]), std::abs(d[5])});
  }
  EXPECT_LT(worst, 1e-9);
  EXPECT_GT(largest, 1e-6);  // the coupling is really there
  EXPECT_EQ(others, 0.0);
  EXPECT_LT((res.q.bottomRows<1>() - res.q_reference.bottomRows<1>()).cwiseAbs().maxCoeff(), 1e-6);
  // Filtered, it still settles on the target.
  prof.servo_natural_frequency_rad_s.setConstant(150.0);
  const EmulationResult filtered = run(prof);
  EXPECT_TRUE(filtered.q.allFinite());
  EXPECT_LT((filtered.q.bottomRows<1>() - filtered.q_reference.bottomRows<1>()).cwiseAbs().maxCoeff(), 1e-6);
  // An asymmetric or non-finite matrix is refused, naming the entry.
  auto refused = [&](const Matrix6d& m, const std::string& what) {
    ControllerProfile bad = prof;
    bad.servo_compliance_matrix_s2 = m;
    try {
      bad.check();
      ADD_FAILURE() << "passed the check: " << what;
    } catch (const InvalidInputError& e) {
      EXPECT_NE(std::string(e.what()).find("compliance_matrix_s2"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  Matrix6d asym = C;
  asym(3, 4) = 1e-4;
  refused(asym, "row 4, column 5");
  Matrix6d nan = C;
  nan(5, 5) = std::nan("");
  refused(nan, "row 6, column 6");
  Matrix6d huge = C;
  huge(1, 1) = 0.5;
  refused(huge, "row 2, column 2");
}

TEST(Controller, ArmComplianceDeflectsTheArmByItsConfiguration) {
  // Unfiltered, no delay: the arm term adds, sample by sample, J1: j1(q2, q3) a1, J2/J3: j23(q3) [a2, a3],
  // J4-J6: wrist a_j (a the reference's centred second differences, q the reference joints).
  const RobotModel r = abb();
  const ControllerProfile prof = deflection_profile(r, 0.0);
  const Program p = line_program(r, home(), {{0, 300, 0}, {0, 200, -150}}, abb_speed("v1000"), abb_zone("z20"));
  auto run = [&](const ControllerProfile& pr) { return Controller(r, r.tool("paint_gun").flange_T_tcp, pr).run(p, EmulationOptions{}); };
  ArmCompliance arm;
  arm.j1 = {1e-5, -2e-5, 0.0, 0.0, 3e-5};
  arm.j23 << 0.0, 3e-5, 1e-5, 0.0;
  arm.j23_cos_q3 << 2e-5, 0.0, 0.0, 0.0;
  arm.j23_sin_q3 << 0.0, 0.0, 0.0, -1e-5;
  arm.wrist = 2e-5;
  ControllerProfile with = prof;
  with.servo_arm_compliance = arm;
  const EmulationResult a = run(prof), b = run(with);
  ASSERT_EQ(a.q.rows(), b.q.rows());
  const double dt = prof.sample_period_s * prof.log_clock_factor;
  double worst = 0.0, largest = 0.0, coupled = 0.0;
  for (Eigen::Index k = 1; k + 1 < b.q.rows(); ++k) {
    const Eigen::RowVectorXd q = b.q_reference.row(k);
    const Vector6d rdd = (b.q_reference.row(k + 1) - 2.0 * q + b.q_reference.row(k - 1)).transpose() / (dt * dt);
    Vector6d expected;
    expected[0] = arm.j1_at(q[1], q[2]) * rdd[0];
    expected.segment<2>(1) = arm.j23_at(q[2]) * rdd.segment<2>(1);
    expected.tail<3>() = arm.wrist * rdd.tail<3>();
    const Vector6d d = (b.q.row(k) - a.q.row(k)).transpose();
    worst = std::max(worst, (d - expected).cwiseAbs().maxCoeff());
    largest = std::max(largest, expected.cwiseAbs().maxCoeff());
    coupled = std::max(coupled, std::abs(3e-5 * rdd[2]));  // J2's share of J3's acceleration
  }
  EXPECT_GT(largest, 1e-6);
  EXPECT_GT(coupled, 1e-7);
  EXPECT_LT(worst, 1e-9 * std::max(1.0, largest / 1e-6));
  // The coefficients hold q2, q3 within their ranges: a trigonometric fit is not extrapolated.
  ArmCompliance held = arm;
  held.q2_range_rad = {0.3, 0.5};
  held.q3_range_rad = {0.2, 0.2};
  EXPECT_EQ(held.j1_at(1.5, -1.0), arm.j1_at(0.5, 0.2));
  EXPECT_EQ(held.j1_at(0.4, 0.9), arm.j1_at(0.4, 0.2));
  EXPECT_TRUE(held.j23_at(-2.0).isApprox(arm.j23_at(0.2)));
  EXPECT_NE(arm.j1_at(1.5, -1.0), arm.j1_at(0.5, 0.2));
  // Filtered, it still settles on the target.
  with.servo_natural_frequency_rad_s.setConstant(150.0);
  const EmulationResult filtered = run(with);
  EXPECT_TRUE(filtered.q.allFinite());
  EXPECT_LT((filtered.q.bottomRows<1>() - filtered.q_reference.bottomRows<1>()).cwiseAbs().maxCoeff(), 1e-6);
  // Bad values are named.
  auto refused = [&](const ArmCompliance& bad, const std::string& what) {
    ControllerProfile pr = prof;
    pr.servo_arm_compliance = bad;
    EXPECT_CONTAINS(curvetrack::testing::message_of<InvalidInputError>([&] { pr.check(); }), what);
  };
  ArmCompliance nan = arm;
  nan.j23_sin_q3(1, 0) = std::nan("");
  refused(nan, "servo.arm_compliance_s2.j23_sin_q3 (row 2, column 1)");
  ArmCompliance huge = arm;
  huge.wrist = 0.5;
  refused(huge, "servo.arm_compliance_s2.wrist");
  ArmCompliance j1 = arm;
  j1.j1[3] = -1.0;
  refused(j1, "servo.arm_compliance_s2.j1 (entry 4)");
  ArmCompliance range = arm;
  range.q3_range_rad = {0.5, 0.1};
  refused(range, "servo.arm_compliance_s2.q3_range_rad");
}

TEST(Controller, CouplingWindowGivesTheMatrixTheSlowCurvaturePartOnly) {
  const RobotModel r = abb();
  ControllerProfile prof = deflection_profile(r, 0.0);  // unfiltered: the deflection is C a sample by sample
  prof.servo_tangential_compliance_s2 = prof.servo_compliance_s2;
  const Program p = line_program(r, home(), {{0, 700, 0}, {0, 0, -300}}, abb_speed("v1000"), abb_zone("z20"));
  EmulationOptions o;
  o.tcp = true;
  auto run = [&](const ControllerProfile& pr) { return Controller(r, r.tool("paint_gun").flange_T_tcp, pr).run(p, o); };
  const EmulationResult per_joint = run(prof);
  // Slow and fast parts add up: the same compliance for both is the per-joint model.
  ControllerProfile both = prof;
  both.servo_compliance_matrix_s2 = Matrix6d(prof.servo_compliance_s2.asDiagonal());
  both.servo_coupling_window_s = 0.1;
  const EmulationResult same = run(both);
  // (Rounding may end the settling one sample apart; the last sample is snapped onto the target.)
  const Eigen::Index rows = std::min(per_joint.q.rows(), same.q.rows()) - 1;
  EXPECT_LE(std::abs(per_joint.q.rows() - same.q.rows()), 1);
  EXPECT_LT((per_joint.q.topRows(rows) - same.q.topRows(rows)).cwiseAbs().maxCoeff(), 1e-12);
  // The matrix alone (per-joint compliance 0, no tangential part): the middle of the long plateau bows
  // as with the per-joint model (a moving average of a slowly varying load is that load), nothing moves
  // before the reference does, and the corner keeps only part of its deflection.
  ControllerProfile slow_only = both;
  slow_only.servo_compliance_s2.setZero();
  slow_only.servo_tangential_compliance_s2 = Vector6d::Zero();
  ControllerProfile curv_only = prof;
  curv_only.servo_tangential_compliance_s2 = Vector6d::Zero();
  const EmulationResult slow = run(slow_only), curv = run(curv_only);
  auto deflection = [](const EmulationResult& e, Eigen::Index k) {
    return Vector6d((e.q.row(k) - e.q_reference.row(k)).transpose());
  };
  // The plateau: 150..450 mm along the first leg.
  const Eigen::Vector3d start = slow.tcp_position.row(0).transpose();
  Eigen::Index mid = 0;
  while ((slow.tcp_position.row(mid).transpose() - start).norm() < 300.0) ++mid;
  const Vector6d bow = deflection(curv, mid);
  EXPECT_GT(bow.cwiseAbs().maxCoeff(), 1e-7);
  EXPECT_LT((deflection(slow, mid) - bow).cwiseAbs().maxCoeff(), 0.02 * bow.cwiseAbs().maxCoeff());
  EXPECT_EQ(deflection(slow, 0).cwiseAbs().maxCoeff(), 0.0);
  double corner_slow = 0.0, corner_curv = 0.0;
  for (Eigen::Index k = 0; k < slow.q.rows(); ++k) {
    corner_slow = std::max(corner_slow, deflection(slow, k).cwiseAbs().maxCoeff());
    corner_curv = std::max(corner_curv, deflection(curv, k).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(corner_slow, 0.8 * corner_curv);
  EXPECT_LT((slow.q.bottomRows<1>() - slow.q_reference.bottomRows<1>()).cwiseAbs().maxCoeff(), 1e-6);
  // Out of range: named.
  slow_only.servo_coupling_window_s = -0.1;
  EXPECT_CONTAINS(curvetrack::testing::message_of<InvalidInputError>([&] { slow_only.check(); }), "coupling_window_s");
}

TEST(Controller, CurvatureSmoothingAveragesTheJointPathsCurvatureOverAGaussianWindow) {
  // A joint path whose curvature q''(s) steps from b1 to b2 at s_c, run at a constant 1.2 m/s after
  // 10 samples at rest, unfiltered, the whole acceleration in the curvature part (C_t = 0 with the
  // split): the deflection is C times the Gaussian-weighted mean of q'' v^2 over the window (the speed
  // is constant while moving), the plateaus on either side keep C b v^2, the step spreads to both sides
  // of s_c, and nothing moves while the reference rests.
  const double dt = 0.004, v = 1200.0, sigma_s = 0.012, s_c = 62 * v * dt;  // the step on a sample
  Vector6d e, b1, b2;
  e << 1e-4, -2e-4, 3e-4, 5e-4, -4e-4, 6e-4;  // rad/mm
  b1 << 2e-8, 1e-8, -3e-8, 0, 4e-8, -1e-8;    // rad/mm^2
  b2 << -3e-8, 2e-8, 1e-8, 2e-8, -2e-8, 3e-8;
  auto q_of = [&](double s) {
    const double past = std::max(0.0, s - s_c);
    return Vector6d(home() + e * s + 0.5 * b1 * s * s + 0.5 * (b2 - b1) * past * past);
  };
  std::vector<Vector6d> ref;
  std::vector<double> s_mm;
  constexpr int kRest = 10, kMoving = 150;
  for (int k = 0; k < kRest + kMoving; ++k) {
    const double s = k < kRest ? 0.0 : v * (k - kRest) * dt;
    s_mm.push_back(s);
    ref.push_back(q_of(s));
  }
  ServoResponse sv = ServoResponse::of(deflection_profile(abb(), 0.0));
  sv.tangential_compliance_s2 = Vector6d::Zero();
  // The deflection at each reference sample the output covers (it starts at its last sample at rest).
  long offset = 0;
  auto deflection = [&](const ServoResponse& response) {
    const std::vector<Vector6d> out = track_reference(ref, s_mm, dt, response, 1e-12, offset);
    std::vector<Vector6d> d(ref.size(), Vector6d::Zero());
    for (long k = std::max(0L, -offset); k < static_cast<long>(ref.size()); ++k) d[k] = out[k + offset] - ref[k];
    return d;
  };
  const std::vector<Vector6d> plain = deflection(sv);
  sv.curvature_smoothing_s = sigma_s;
  const std::vector<Vector6d> smooth = deflection(sv);
  // Nothing moves while the reference rests, though the window reaches into the motion: the output
  // starts at the reference's last sample at rest.
  EXPECT_EQ(offset, -(kRest - 1));
  // The curvature part of each moving sample, as the servo sees it (centred differences, q' s'' = 0).
  std::vector<Vector6d> u(ref.size(), Vector6d::Zero());
  for (std::size_t k = kRest + 1; k + 1 < ref.size(); ++k) u[k] = (ref[k + 1] - 2.0 * ref[k] + ref[k - 1]) / (dt * dt);
  const double sig = sigma_s / dt;
  const int h = static_cast<int>(std::ceil(3.5 * sig));
  double worst = 0.0, largest = 0.0;
  for (int k = kRest + 1 + h; k + 1 + h < static_cast<int>(ref.size()); ++k) {
    Vector6d mean = Vector6d::Zero();
    double weights = 0.0;
    for (int m = -h; m <= h; ++m) {
      const double g = std::exp(-0.5 * m * m / (sig * sig));
      mean += g * u[k + m];
      weights += g;
    }
    const Vector6d expected = sv.compliance_s2.cwiseProduct(mean / weights);
    worst = std::max(worst, (smooth[k] - expected).cwiseAbs().maxCoeff());
    largest = std::max(largest, expected.cwiseAbs().maxCoeff());
  }
  EXPECT_GT(largest, 1e-6);
  EXPECT_LT(worst, 1e-9 * largest);
  // Plateaus: C b v^2 as without the smoothing; the step's sample sits halfway, and the rise starts a
  // sigma (3 samples) before it, where the unsmoothed deflection still holds C b1 v^2.
  const int k_c = kRest + static_cast<int>(std::lround(s_c / (v * dt)));
  for (const int k : {k_c - 3 * h, k_c + 3 * h})
    EXPECT_LT((smooth[k] - plain[k]).cwiseAbs().maxCoeff(), 1e-6 * plain[k].cwiseAbs().maxCoeff()) << k;
  const Vector6d before = sv.compliance_s2.cwiseProduct(b1) * v * v, after = sv.compliance_s2.cwiseProduct(b2) * v * v;
  EXPECT_LT((smooth[k_c] - 0.5 * (before + after)).cwiseAbs().maxCoeff(), 0.1 * (after - before).cwiseAbs().maxCoeff());
  EXPECT_GT((smooth[k_c - 3] - before).cwiseAbs().maxCoeff(), 0.05 * (after - before).cwiseAbs().maxCoeff());
  EXPECT_LT((plain[k_c - 3] - before).cwiseAbs().maxCoeff(), 1e-6 * before.cwiseAbs().maxCoeff());
  EXPECT_EQ(smooth[kRest - 1].cwiseAbs().maxCoeff(), 0.0);
  // Needs the arc lengths and the split (the profile check names the missing tangential compliance);
  // bad values are named.
  ServoResponse alone = ServoResponse::of(deflection_profile(abb(), 0.0));
  alone.tangential_compliance_s2 = Vector6d::Zero();
  alone.curvature_smoothing_s = sigma_s;
  EXPECT_THROW(track_reference(std::vector<Vector6d>(5, home()), {}, dt, alone, 1e-6, offset), InvalidInputError);
  expect_check_names(deflection_profile(abb(), 0.0), &ControllerProfile::servo_curvature_smoothing_s,
                     {-0.001, 0.2, std::numeric_limits<double>::quiet_NaN()}, "servo.curvature_smoothing_s");
  ControllerProfile unsplit = deflection_profile(abb(), 0.0);
  unsplit.servo_curvature_smoothing_s = sigma_s;
  try {
    unsplit.check();
    ADD_FAILURE() << "a curvature smoothing without a tangential compliance passed the check";
  } catch (const InvalidInputError& err) {
    EXPECT_NE(std::string(err.what()).find("needs servo.tangential_compliance_s2"), std::string::npos) << err.what();
  }
}

namespace {
// One MoveC (radius 150 mm) between two MoveL at `speed`, run with `base` and `with`: the shift of the
// TCP toward the centre mid-arc and the speed there, and the largest shift on the lines.
struct ArcShift {
  double mid_shift = 0.0, mid_out_of_plane = 0.0, mid_speed = 0.0, line_shift = 0.0;
  bool same_timing = false;
};
ArcShift arc_shift(const RobotModel& r, const ControllerProfile& base, const ControllerProfile& with, const char* speed) {
  Kinematics kin(r, "paint_gun");
  const Controller c0(r, r.tool("paint_gun").flange_T_tcp, base), c1(r, r.tool("paint_gun").flange_T_tcp, with);
  const Pose T0 = kin.fk(home());
  Program p;
  p.robot = r.name();
  p.tool = "paint_gun";
  p.start_joints_rad = home();
  const Pose a = shifted(T0, {0, 200, 0});
  const Pose via = shifted(a, {0, 150, 150}), b = shifted(a, {0, 300, 0});
  const Pose e = shifted(b, {0, 200, 0});
  p.primitives.push_back(Primitive::move_l(Target::from_pose(a), abb_speed(speed), abb_zone("z10")));
  p.primitives.push_back(Primitive::move_c(Target::from_pose(via), Target::from_pose(b), abb_speed(speed), abb_zone("z10")));
  p.primitives.push_back(Primitive::move_l(Target::from_pose(e), abb_speed(speed), abb_zone("fine")));
  EmulationOptions o;
  o.tcp = true;
  const EmulationResult r0 = c0.run(p, o), r1 = c1.run(p, o);
  ArcShift out;
  out.same_timing = r0.t.size() == r1.t.size();
  if (!out.same_timing) return out;
  const Eigen::Vector3d centre = a.translation() + Eigen::Vector3d(0, 150, 0);
  for (Eigen::Index k = 0; k < r0.tcp_position.rows(); ++k) {
    const Eigen::Vector3d p0 = r0.tcp_position.row(k).transpose(), p1 = r1.tcp_position.row(k).transpose();
    const double along_y = p0.y() - a.translation().y();
    if (r0.primitive[k] == 1 && std::abs(along_y - 150.0) < 5.0) {
      out.mid_shift = (p1 - p0).dot((centre - p0).normalized());
      // The arc runs from a over the top to b in the y-z plane: n x t = (0, 0, -1) x (0, 1, 0) = +x.
      out.mid_out_of_plane = p1.x() - p0.x();
      out.mid_speed = r0.tcp_speed_mm_s[k];
    }
    if ((r0.primitive[k] == 0 && along_y < -30.0) || (r0.primitive[k] == 2 && along_y > 330.0))
      out.line_shift = std::max(out.line_shift, (p1 - p0).norm());
  }
  return out;
}
}  // namespace

TEST(Controller, ArcComplianceBowsCircleInteriorsTowardTheCentreOnly) {
  // At v1000 with the v^2 law: mid-arc the TCP moves toward the centre by K v^2 / R; the lines before
  // and after the arc do not move, and the timing is the reference's.
  const RobotModel r = abb();
  ControllerProfile base = ControllerProfile::for_robot(r);
  base.servo_arc_compliance_s2 = 0.0;
  base.servo_arc_speed_exponent = 2.0;
  ControllerProfile with = base;
  const double K = 2e-4;
  with.servo_arc_compliance_s2 = K;
  const ArcShift a = arc_shift(r, base, with, "v1000");
  ASSERT_TRUE(a.same_timing);
  const double expected = K * a.mid_speed * a.mid_speed / 150.0;
  ASSERT_GT(expected, 0.5);  // the arc runs near 1000 mm/s: about 1.3 mm
  EXPECT_NEAR(a.mid_shift, expected, 0.1 * expected);
  EXPECT_LT(a.line_shift, 1e-9);
  // Out of range: named.
  ControllerProfile bad = base;
  bad.servo_arc_compliance_s2 = -1e-4;
  const std::string msg = curvetrack::testing::message_of<InvalidInputError>([&] { bad.check(); });
  EXPECT_CONTAINS(msg, "servo.arc_compliance_s2");
}

TEST(Controller, ArcBinormalComplianceShiftsCircleInteriorsOutOfTheirPlane) {
  // At v1000: mid-arc the TCP moves along n x t (n toward the centre, t the direction of motion) by
  // K_b v^2 / R, the other way with a negative K_b; it does not move toward the centre, the lines do not
  // move, and the timing is the reference's.
  const RobotModel r = abb();
  ControllerProfile base = ControllerProfile::for_robot(r);
  base.servo_arc_compliance_s2 = 0.0;
  base.servo_arc_binormal_compliance_s2 = 0.0;
  const double K = 1e-4;
  for (const double sign : {1.0, -1.0}) {
    ControllerProfile with = base;
    with.servo_arc_binormal_compliance_s2 = sign * K;
    const ArcShift a = arc_shift(r, base, with, "v1000");
    ASSERT_TRUE(a.same_timing);
    const double expected = K * a.mid_speed * a.mid_speed / 150.0;
    ASSERT_GT(expected, 0.3);  // about 0.65 mm
    EXPECT_NEAR(a.mid_out_of_plane, sign * expected, 0.1 * expected) << sign;
    EXPECT_LT(std::abs(a.mid_shift), 0.05 * expected) << sign;
    EXPECT_LT(a.line_shift, 1e-9) << sign;
  }
  expect_check_names(base, &ControllerProfile::servo_arc_binormal_compliance_s2,
                     {0.02, -0.02, std::numeric_limits<double>::quiet_NaN()}, "servo.arc_binormal_compliance_s2");
}

TEST(Controller, ArcBowGrowsWithTheSpeedToItsExponent) {
  // The bow is K (1000 mm/s)^2 (v / 1000 mm/s)^g / R: with g = 1.25 an arc at v500 bows 2^0.75 = 1.68x
  // as much as with the v^2 law, one at v1000 as much.
  const RobotModel r = abb();
  ControllerProfile base = ControllerProfile::for_robot(r);
  base.servo_arc_compliance_s2 = 0.0;
  const double K = 2e-4;
  ControllerProfile square = base, slower = base;
  square.servo_arc_compliance_s2 = slower.servo_arc_compliance_s2 = K;
  square.servo_arc_speed_exponent = 2.0;
  slower.servo_arc_speed_exponent = 1.25;
  for (const char* speed : {"v500", "v1000"}) {
    const ArcShift a = arc_shift(r, base, square, speed), b = arc_shift(r, base, slower, speed);
    ASSERT_TRUE(a.same_timing && b.same_timing) << speed;
    const double v = a.mid_speed / 1000.0;
    EXPECT_NEAR(b.mid_speed, a.mid_speed, 1e-9) << speed;
    EXPECT_NEAR(b.mid_shift / a.mid_shift, std::pow(v, 1.25 - 2.0), 0.03 * std::pow(v, -0.75)) << speed;
    EXPECT_LT(b.line_shift, 1e-9) << speed;
  }
  expect_check_names(base, &ControllerProfile::servo_arc_speed_exponent, {-0.5, 4.5, std::numeric_limits<double>::quiet_NaN()}, "servo.arc_speed_exponent");
}

// The analytic IK tracks the path to the joints Newton converges to: whole runs agree to 1e-6 rad on
// lines with corners, a joint move and a circle, at both vendors, near the wrist singularity.  (Newton
// stops after a step below 1e-4 rad, ~1e-7 rad short of the exact joints the closed form gives.)
TEST(Controller, ClosedFormIkTracksTheJointsNewtonConvergesTo) {
  const RobotModel r = abb(), f = RobotModel::load("fanuc_m710ic_70", kSearch);
  std::vector<std::pair<const RobotModel*, Program>> cases;
  cases.push_back({&r, line_program(r, home(), {{0, 200, 0}, {0, 100, -100}, {50, 0, 50}}, abb_speed("v1000"), abb_zone("z20"))});
  {
    Pose T1;
    Program p = joint_move_and_circle(r, abb_zone("z10"), &T1);
    p.primitives.push_back(Primitive::move_l(Target::from_pose(shifted(T1, {0, 200, -150})), abb_speed("v500"), abb_zone("fine")));
    cases.push_back({&r, p});
  }
  Vector6d near_singular = home();
  near_singular[4] = 0.01;
  cases.push_back({&r, line_program(r, near_singular, {{0, 0, 20}, {0, 30, 0}}, abb_speed("v100"), abb_zone("z5"))});
  Vector6d qf;
  qf << 0.0, 0.2, 0.1, 0.0, 0.7, 0.0;
  {
    Kinematics kf(f, "paint_gun");
    const Pose T0 = kf.fk(qf), A = shifted(T0, {0, 300, 0}), B = shifted(A, {0, 0, -300});
    Program p;
    p.robot = f.name();
    p.tool = "paint_gun";
    p.start_joints_rad = qf;
    p.primitives.push_back(Primitive::move_l(Target::from_pose(A), fanuc_speed(800), fanuc_cnt(50)));
    p.primitives.push_back(Primitive::move_l(Target::from_pose(B), fanuc_speed(800), fanuc_fine()));
    cases.push_back({&f, p});
  }
  for (std::size_t c = 0; c < cases.size(); ++c) {
    const Controller ctl(*cases[c].first, "paint_gun");
    EmulationOptions newton;
    newton.closed_form_ik = false;
    const EmulationResult a = ctl.run(cases[c].second), b = ctl.run(cases[c].second, newton);
    ASSERT_EQ(a.q.rows(), b.q.rows()) << "case " << c;
    EXPECT_EQ(a.primitive, b.primitive) << "case " << c;
    EXPECT_EQ(a.warnings.size(), b.warnings.size()) << "case " << c;
    EXPECT_LT((a.q - b.q).cwiseAbs().maxCoeff(), 1e-6) << "case " << c;
    EXPECT_LT((a.q_reference - b.q_reference).cwiseAbs().maxCoeff(), 1e-6) << "case " << c;
    EXPECT_GT((a.q - b.q).cwiseAbs().maxCoeff(), 0.0) << "case " << c << ": the options must take different routes";
  }
}

// A speed peak between two fine points passed on the way (equal accelerations up and down: the peak
// can land exactly on a planning node) is one truncated ramp whether rounding puts the peak a hair
// before or after the node: the same cycle time for both IK routes and for start joints 1e-9 rad
// apart, over segment lengths that move the peak through the node grid.
TEST(Controller, PeakBetweenFinePointsDoesNotHangOnRounding) {
  const RobotModel r = abb();
  const Controller ctl(r, "paint_gun");
  EmulationOptions newton;
  newton.closed_form_ik = false;
  for (double L = 80.0; L <= 120.0; L += 2.0) {
    const Program p = line_program(r, home(), {{0, L, 0}, {0, L, 0}, {0, L, 0}}, abb_speed("v1000"), abb_zone("fine"));
    const EmulationResult a = ctl.run(p), b = ctl.run(p, newton);
    EXPECT_EQ(a.q.rows(), b.q.rows()) << L << " mm";
    EXPECT_LT((a.q_reference - b.q_reference).cwiseAbs().maxCoeff(), 1e-6) << L << " mm";
    for (double dq : {1e-9, -1e-9}) {
      EmulationOptions o;
      o.start_joints = home();
      (*o.start_joints)[0] += dq;
      EXPECT_EQ(ctl.run(p, o).q.rows(), a.q.rows()) << L << " mm, start " << dq << " rad off";
    }
  }
}

TEST(Controller, RetimeAlongPathMovesSamplesAlongTheirOwnCoordinate) {
  // Joints moving linearly with the sample index; sigma = the index (mm), so a target is a sample index.
  std::vector<Vector6d> q;
  std::vector<double> sigma;
  for (int i = 0; i < 11; ++i) {
    q.push_back(Vector6d::Constant(0.1 * i));
    sigma.push_back(i);
  }
  // Targets on the coordinate itself: the samples unchanged.
  const std::vector<Vector6d> same = retime_along_path(q, sigma, sigma);
  for (int i = 0; i < 11; ++i) EXPECT_LT((same[i] - q[i]).cwiseAbs().maxCoeff(), 1e-15);
  // Half a sample behind: interpolated between samples; the last one is kept.
  std::vector<double> behind(11);
  for (int i = 0; i < 11; ++i) behind[i] = i - 0.5;
  const std::vector<Vector6d> late = retime_along_path(q, sigma, behind);
  EXPECT_LT((late[0] - q[0]).cwiseAbs().maxCoeff(), 1e-15);  // before the first: the first
  for (int i = 1; i < 10; ++i) EXPECT_NEAR(late[i][2], 0.1 * (i - 0.5), 1e-12);
  EXPECT_LT((late[10] - q[10]).cwiseAbs().maxCoeff(), 1e-15);
  // A coordinate that falls back is made non-decreasing, and a target that falls back holds the sample.
  std::vector<double> wobbly = sigma;
  wobbly[5] = 3.0;  // below sample 4
  std::vector<double> back = sigma;
  back[6] = 2.0;
  const std::vector<Vector6d> held = retime_along_path(q, wobbly, back);
  for (int i = 1; i < 11; ++i) EXPECT_GE(held[i][0], held[i - 1][0] - 1e-15) << "went back at " << i;
  EXPECT_NEAR(held[6][0], held[5][0], 1e-15);
  // Bad input is named.
  EXPECT_CONTAINS(curvetrack::testing::message_of<InvalidInputError>([&] { retime_along_path(q, {0.0, 1.0}, sigma); }),
                  "11 samples but 2 along-path coordinates");
  std::vector<double> nan_target = sigma;
  nan_target[3] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_CONTAINS(curvetrack::testing::message_of<InvalidInputError>([&] { retime_along_path(q, sigma, nan_target); }),
                  "sample 3");
  EXPECT_TRUE(retime_along_path({}, {}, {}).empty());
}

TEST(Controller, AlongPathLeadShareKeepsThePathAndSlowsTheFinePass) {
  // Two 90 mm legs through an intermediate fine point at v1000: the deflection's along-path part
  // swings from behind the reference (braking) to ahead of it (accelerating) within the pass.
  const RobotModel r = abb();
  ControllerProfile base = deflection_profile(r, 160.0);
  base.servo_tangential_compliance_s2 = base.servo_compliance_s2;
  const Program p = line_program(r, home(), {{0, 90, 0}, {0, 80, 40}}, abb_speed("v1000"), abb_zone("fine"));
  EmulationOptions o;
  o.tcp = true;
  auto run = [&](double share) {
    ControllerProfile q = base;
    q.servo_along_path_lead_share = share;
    return Controller(r, r.tool("paint_gun").flange_T_tcp, q).run(p, o);
  };
  const EmulationResult whole = run(1.0), none = run(0.0), part = run(0.6);
  const EmulationResult kin = Controller(r, r.tool("paint_gun").flange_T_tcp, base).run(p, kinematic());
  // The slowest TCP speed around the fine point (between 60 and 120 mm of path).
  auto slowest_in_pass = [](const EmulationResult& res) {
    double s = 0.0, v = 1e9;
    for (Eigen::Index k = 1; k < res.tcp_position.rows(); ++k) {
      s += (res.tcp_position.row(k) - res.tcp_position.row(k - 1)).norm();
      if (s > 60.0 && s < 120.0) v = std::min(v, res.tcp_speed_mm_s[k]);
    }
    return v;
  };
  const double v_whole = slowest_in_pass(whole), v_none = slowest_in_pass(none), v_part = slowest_in_pass(part);
  const double v_ref = slowest_in_pass(kin);
  EXPECT_GT(v_whole, v_ref + 20.0);  // the lead after the point swings the TCP through it
  EXPECT_LT(v_none, v_whole - 10.0);
  EXPECT_LT(v_part, v_whole);
  EXPECT_GT(v_part, v_none);
  // The path keeps its shape: every sample of one lies on the other's polyline (within a chord's sag).
  auto farthest = [](const EmulationResult& a, const EmulationResult& b) {
    double worst = 0.0;
    for (Eigen::Index k = 0; k < a.tcp_position.rows(); ++k) {
      double d = 1e9;
      for (Eigen::Index m = 1; m < b.tcp_position.rows(); ++m)
        d = std::min(d, distance_to_segment(a.tcp_position.row(k).transpose(), b.tcp_position.row(m - 1).transpose(),
                                            b.tcp_position.row(m).transpose()));
      worst = std::max(worst, d);
    }
    return worst;
  };
  EXPECT_LT(farthest(none, whole), 0.01);
  EXPECT_LT(farthest(part, whole), 0.01);
  // A lag shows whole: the stop, and so the cycle time, are those of the deflected joints.
  EXPECT_NEAR(none.cycle_time_s, whole.cycle_time_s, 0.0041);
  EXPECT_LT((none.q.bottomRows<1>() - whole.q.bottomRows<1>()).cwiseAbs().maxCoeff(), 1e-12);
  // 1 is the joints as deflected, bit for bit.
  const EmulationResult again = run(1.0);
  EXPECT_EQ((again.q - whole.q).cwiseAbs().maxCoeff(), 0.0);
  // Joint moves too (their path parameter is not the TCP's arc length): finite, ending on the target.
  {
    Pose T1;
    const Program jc = joint_move_and_circle(r, abb_zone("fine"), &T1);
    ControllerProfile q = base;
    q.servo_along_path_lead_share = 0.0;
    const EmulationResult res = Controller(r, r.tool("paint_gun").flange_T_tcp, q).run(jc, o);
    EXPECT_TRUE(res.q.allFinite());
    EXPECT_LT((res.tcp_position.bottomRows<1>().transpose() - shifted(T1, {0, 200, 0}).translation()).norm(), 1e-3);
  }
  // The profile names a share outside [0, 1].
  expect_check_names(base, &ControllerProfile::servo_along_path_lead_share, {-0.1, 1.5, std::numeric_limits<double>::quiet_NaN()},
                     "servo.along_path_lead_share");
}
