// Joint acceleration limits: constants, or for some joints a table over (q2, q3) as measured on the
// controller (the arm's inertia seen by J1-J3 depends mostly on the shoulder and elbow angles).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "curvetrack/types.hpp"

namespace curvetrack {

/// Acceleration limits of J1..J3 on a rectangular (q2, q3) grid, rad/s^2, per direction.
/// Lookup is bilinear and clamped at the grid edge.
struct AccelerationTable {
  std::vector<double> q2_grid_rad;  ///< strictly increasing
  std::vector<double> q3_grid_rad;  ///< strictly increasing
  /// values[k][i * q3_grid.size() + j] for k = 2*joint + direction (direction 0: positive acceleration,
  /// 1: negative acceleration, magnitude), joint 0..2.  A table without direction repeats each value.
  std::array<std::vector<double>, 6> values;
  std::string source;  ///< file it was read from

  /// Reads `q2_rad,q3_rad,j1_acc,j2_acc_pos,j2_acc_neg,j3_acc_pos,j3_acc_neg` (directional) or
  /// `q2_rad,q3_rad,j1_acc,j2_acc,j3_acc` (one value per joint) with a header line.
  static AccelerationTable read_csv(const std::string& path);

  /// Bilinear value of slot k (2*joint + direction) at (q2, q3), clamped at the grid edge.
  double lookup(int slot, double q2_rad, double q3_rad) const;
  /// All six slots at (q2, q3): the grid cell is located once (the hot loops need every slot).
  std::array<double, 6> lookup_all(double q2_rad, double q3_rad) const;
};

/// Acceleration limits of all six joints.
class AccelerationLimits {
 public:
  AccelerationLimits() = default;
  /// Constant limits (rad/s^2); all must be positive.
  explicit AccelerationLimits(const Vector6d& constant_rad_s2);
  /// Table for J1..J3 (table_joints must be {0, 1, 2}), constants for the others.
  AccelerationLimits(const Vector6d& constant_rad_s2, AccelerationTable table);

  bool has_table() const { return has_table_; }
  const AccelerationTable& table() const { return table_; }
  const Vector6d& constants() const { return constant_; }

  /// Direction-independent limits at q: the smaller of the two directions (rad/s^2).
  Vector6d at(const Vector6d& q) const;
  /// Limits at q for the acceleration direction of each joint (sign of `acceleration`; 0 counts as
  /// positive), rad/s^2.
  Vector6d at(const Vector6d& q, const Vector6d& acceleration) const;

 private:
  Vector6d constant_ = Vector6d::Zero();
  AccelerationTable table_;
  bool has_table_ = false;
};

}  // namespace curvetrack
