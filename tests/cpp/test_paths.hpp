// Resolved paths shared by the C++ tests (fitting, waypoint adjustment) and benches (bench_fitting).
#pragma once

#include <stdexcept>

#include "curvetrack/curve_library.hpp"
#include "curvetrack/fitting/primitive_fit.hpp"
#include "curvetrack/kinematics.hpp"
#include "curvetrack/redundancy/tool_roll.hpp"

namespace curvetrack::testing {

// Curve 1 placed baseline-like for `robot` with TCP `tcp` (curve x along base y, its normal -z along
// base +x, centroid near (2/3 x0, y0, z0/2) of the home TCP, moved along base x in 50 mm steps until the
// path is trackable: the exact baseline centre puts the IRB 6640's J3 just beyond its limit at the first
// point) and resolved by the tool-roll solver on the first IK branch that tracks it (roll 0).  The
// placement and the branch used come back through `part_pose` and `branch` when given.
inline IkBranch branch_of_index(int b) { return IkBranch{(b & 4) == 0, (b & 2) == 0, (b & 1) != 0}; }

inline fitting::ResolvedPath curve1_baseline_like(const RobotModel& robot, const Pose& tcp, int points,
                                                  Pose* part_pose = nullptr, int* branch = nullptr) {
  const Curve c = builtin_curve("curve1", {{"points", static_cast<double>(points)}});
  Kinematics k(robot, tcp);
  const Eigen::Vector3d h = k.fk(Vector6d::Zero()).translation();
  Pose T = Pose::Identity();
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d::UnitY();
  R.col(2) = -Eigen::Vector3d::UnitX();
  R.col(1) = R.col(2).cross(R.col(0));
  T.linear() = R;
  const redundancy::ToolRollSolver solver(robot, tcp);
  for (double dx : {0.0, 50.0, -50.0, 100.0, -100.0, 150.0, 200.0}) {
    const Eigen::Vector3d centre(2.0 / 3.0 * h.x() + dx, h.y(), h.z() / 2.0);
    T.translation() = centre - R * c.positions().colwise().mean().transpose();
    const Curve placed = c.transformed(T);
    for (int b = 0; b < 8; ++b) {
      const redundancy::ToolRollResult res = solver.resolve(placed.positions(), placed.normals(), 0.0, branch_of_index(b));
      if (!res.success) continue;
      if (part_pose) *part_pose = T;
      if (branch) *branch = b;
      return fitting::ResolvedPath{placed.positions(), placed.normals(), res.joints};
    }
  }
  throw std::runtime_error("curve1 cannot be resolved near the baseline placement");
}

}  // namespace curvetrack::testing
