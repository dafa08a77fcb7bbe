// Emulator throughput: emulated seconds per wall-clock second (single thread, CPU time) for a
// 100-primitive MoveL program on curve 1 at 500 mm/s (z10), ABB IRB 6640 with the paint gun.
// Target: >= 2,000x real time.  Curve 1 (shared/curves/README.md) is generated from its formula:
// y = 30 sin(0.54 deg/mm * x^2 / 1000), z = 25.4 (50.8^2 - y^2) / 50.8^2, x = 0..1000 mm, normal
// -(0, 2*25.4 y / 50.8^2, 1); placed 1.3 m in front of the robot, 0.9 m high, swept along base y.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <vector>

#include "curvetrack/controller/controller.hpp"
#include "curvetrack/inverse_kinematics.hpp"
#include "curvetrack/program.hpp"
#include "curvetrack/robot.hpp"

using namespace curvetrack;

namespace {

double thread_seconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

// Curve-1 point (mm) and normal in the curve frame at curve x.
void curve1(double x, Eigen::Vector3d& p, Eigen::Vector3d& n) {
  const double k = 0.54 * M_PI / 180.0;
  const double y = 30.0 * std::sin(k * (x / 1000.0) * x);
  const double z = 25.4 * (50.8 * 50.8 - y * y) / (50.8 * 50.8);
  p = {x, y, z};
  n = -Eigen::Vector3d(0.0, 2.0 * 25.4 * y / (50.8 * 50.8), 1.0).normalized();
}

}  // namespace

int main() {
  const RobotModel robot = RobotModel::load("abb_irb6640_180_255", {CURVETRACK_SOURCE_DIR "/robots"});
  const controller::Controller ctl(robot, "paint_gun");
  InverseKinematics ik(robot, "paint_gun");
  // Curve frame -> base: curve x along base y, curve z up, origin at (1300, -500, 900) mm.
  Eigen::Matrix3d Rc;
  Rc = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d origin(1300.0, -500.0, 900.0);
  const int n_prim = 100;
  Program prog;
  prog.robot = robot.name();
  prog.tool = "paint_gun";
  const Speed v500 = abb_speed("v500");
  const Zone z10 = abb_zone("z10");
  Vector6d seed;
  seed << 0.0, 0.4, 0.2, 0.0, 0.9, 0.0;
  for (int i = 0; i <= n_prim; ++i) {
    // Equal steps in x (close to equal arc length on this gentle curve).
    Eigen::Vector3d p, nrm;
    curve1(1000.0 * i / n_prim, p, nrm);
    const Eigen::Vector3d pb = origin + Rc * p, zb = Rc * nrm;
    const Eigen::Vector3d xb = (Eigen::Vector3d::UnitX() - zb * zb.x()).normalized();
    Pose T = Pose::Identity();
    T.linear().col(0) = xb;
    T.linear().col(1) = zb.cross(xb);
    T.linear().col(2) = zb;
    T.translation() = pb;
    const IkSolution sol = ik.nearest(T, seed);
    seed = sol.q;
    if (i == 0) {
      prog.start_joints_rad = sol.q;
      continue;
    }
    prog.primitives.push_back(Primitive::move_l(Target::from_pose(T, sol.q), v500, i == n_prim ? abb_zone("fine") : z10));
  }
  controller::EmulationOptions opt;
  controller::EmulationResult res = ctl.run(prog, opt);  // warm-up, and the emulated duration
  // Blocks of runs: the machine's other load only ever slows a block down, so the best block is the
  // closest to the core's own speed; the median shows the spread.  The Newton-only IK route is timed
  // in alternating blocks, so that both see the same machine.
  const int reps = 20, blocks = 7;
  std::vector<double> rate[2];
  for (int b = 0; b < 2 * blocks; ++b) {
    controller::EmulationOptions o = opt;
    o.closed_form_ik = b % 2 == 0;
    const double t0 = thread_seconds();
    double emulated = 0.0;
    for (int r = 0; r < reps; ++r) emulated += ctl.run(prog, o).cycle_time_s;
    rate[b % 2].push_back(emulated / (thread_seconds() - t0));
  }
  for (auto& r : rate) std::sort(r.begin(), r.end());
  std::printf("emulator: %d primitives on curve 1, v500 z10, path %.1f mm, emulated %.3f s, %zu samples\n", n_prim,
              res.path_length_mm, res.cycle_time_s, res.t.size());
  std::printf("emulator: %.0f emulated s per CPU s, best of %d blocks of %d runs (median %.0f, worst %.0f; target >= 2000), "
              "%.2f ms per run (best)\n",
              rate[0].back(), blocks, reps, rate[0][blocks / 2], rate[0].front(), 1e3 * res.cycle_time_s / rate[0].back());
  std::printf("emulator, Newton IK only (closed_form_ik = false): %.0f emulated s per CPU s (median %.0f)\n",
              rate[1].back(), rate[1][blocks / 2]);
  std::printf("warnings: %zu\n", res.warnings.size());
  return 0;
}
