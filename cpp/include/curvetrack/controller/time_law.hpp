// The controller's time law along the path: s(t) from the speed limits along the path (programmed
// speed, joint velocity and acceleration limits, reorientation speed, corner curvature) and the
// stops, with S-shaped (sin^2) speed ramps of the profile's durations.
//
// Method: a forward/backward pass over path nodes gives the fastest profile with constant-
// acceleration ramps of acceleration v/T(v) (the ramp of duration T(v) covers the same distance in the
// same time); every maximal ramp run is then reshaped in time into v_a + (v_b - v_a) sin^2(pi t / 2T),
// which keeps its duration and distance, so the reshaping leaves the cycle time unchanged.
#pragma once

#include <vector>

#include "curvetrack/controller/path.hpp"
#include "curvetrack/controller/profile.hpp"
#include "curvetrack/robot.hpp"

namespace curvetrack::controller {

class TimeLaw {
 public:
  /// Samples the path (reference joints at every node, joint-limit checks naming the primitive) and
  /// plans the speed.  Throws InvalidInputError (joint limits) / UnreachableError (singular: the
  /// speed would have to drop to zero).
  TimeLaw(const Path& path, const RobotModel& robot, const ControllerProfile& profile, const Vector6d& start,
          std::vector<EmulationWarning>& warnings);

  /// Total duration (s, controller time).
  double duration() const { return duration_; }
  /// Arc length s(t) and speed ds/dt (mm, mm/s) at controller time t (clamped to [0, duration]).
  void evaluate(double t, double& s, double& v) const;

  /// Reference joints at arc length s: cubic Hermite interpolation of the nodes' IK solutions (nodes
  /// <= 4 mm apart, denser in corners; the error is far below 1e-6 rad), and the primitive there.
  /// Non-decreasing s is O(1).
  Vector6d reference(double s, int* primitive = nullptr) const;

  /// The planning nodes: arc length, speed limit and planned speed (for inspection and tests).
  const std::vector<double>& node_s() const { return s_; }
  const std::vector<double>& node_limit() const { return vlim_; }
  const std::vector<double>& node_speed() const { return v_; }

 private:
  struct Segment {
    double t0 = 0, t1 = 0, s0 = 0, v0 = 0, a = 0;  // constant acceleration: s0 + v0 tau + a tau^2 / 2
    bool sine = false;  // sin^2 ramp v0 -> v1: part of a full ramp v_lo -> v_top of duration T_full
    double v1 = 0;
    bool decreasing = false;  // braking: the mirror image (time runs from the high-speed end)
    double v_lo = 0, v_top = 0, T_full = 0;
    double dist_te = 0;  // distance of the full ramp's first t1 - t0 seconds (braking: mirrored)
  };
  std::vector<Segment> segs_;
  std::vector<double> s_, vlim_, v_;
  std::vector<Vector6d> q_, dq_left_, dq_right_;  // joints and d/ds on each side of every node
  std::vector<int> prim_;
  mutable int node_cursor_ = 0;
  double duration_ = 0.0;
  mutable int cursor_ = 0;
};

/// Duration of a speed ramp 0 -> v (s, controller time) of a profile: acceleration or braking.
double ramp_duration(const ControllerProfile& profile, double v_mm_s, bool braking);

}  // namespace curvetrack::controller
