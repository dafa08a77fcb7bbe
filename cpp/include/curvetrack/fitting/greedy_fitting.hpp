// Greedy motion-primitive fitting of a resolved path (the published method's greedy fitting, with exact
// point-to-primitive errors): from the first point, for each enabled primitive type, find the furthest
// end index whose fit stays within the thresholds (galloping then bisection on the end index; the
// errors are assumed to grow with the covered length, as they do for smooth paths), keep the type that
// reaches furthest (ties: MoveL, then MoveC, then MoveJ), and start the next primitive at its end.  The
// first primitive is unconstrained, each later one starts at the previous fitted end (C0 continuity).
// With a finite FitThresholds::max_orientation_rate_deviation_rad_mm a candidate must also keep its
// orientation rate near the path's at both ends, which bounds the rate jumps at the waypoints (the
// controller slows for those; the feasible lengths then still form one interval from the shortest).
// A type is only searched beyond the reach of the types before it (it cannot win otherwise), which
// keeps the search near one type's cost.
//
// Optionally (GreedyOptions::min_segment_length_mm), segments shorter than a length are then merged with
// a neighbour (the published merge_bp2).
//
// The result is a Program (a MoveJ to the start, then the fitted primitives; the waypoint joints are the
// IK solution of the fitted pose nearest the resolved joints at the segment's end index, with their ABB
// confdata or FANUC configuration; ABB blended waypoints with orientation zones widened over the
// neighbouring segments, ProgramOptions::smooth_orientation) and a FitReport.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "curvetrack/fitting/primitive_fit.hpp"
#include "curvetrack/motion_data.hpp"
#include "curvetrack/program.hpp"

namespace curvetrack::fitting {

/// How fitted segments become a Program.
struct ProgramOptions {
  /// Speed and zone of the fitted primitives; empty: ABB v500 / z10, FANUC 500mm/sec / CNT50 by the
  /// robot's vendor.  The start MoveJ and the last primitive stop fine.
  std::optional<Speed> speed;
  std::optional<Zone> zone;
  std::string tool_name = "";  ///< Program.tool; the TCP is always written as tool_frame
  /// ABB blended waypoints: widen the orientation part of the zone (pzone_ori, zone_ori; the position
  /// zone pzone_tcp and the rest stay as programmed) so that the controller changes the orientation
  /// rate across `orientation_zone_fraction` of the shorter adjacent segment on either side of the
  /// waypoint.  Why: each primitive slerps its orientation, so the orientation rate (rad/mm) jumps at
  /// every waypoint (by about the path's orientation acceleration times the segment length), and small
  /// predefined zones blend that jump over a fraction of a millimetre (z1: zone_ori 0.1 deg, i.e.
  /// +-0.2 mm at 0.5 deg/mm): the reference then has a wrist joint-velocity step there, which any servo
  /// answers with a transient that the tool lever turns into TCP position error (curve 1 at v50 / z1:
  /// 0.6 mm against a fitted 0.02 mm).  Spread over the segments, the rate changes as gradually as the
  /// path's own orientation does.  The blended orientation departs from the slerps only near the
  /// waypoint, by about 0.2 x half-width x rate jump (below the mid-segment slerp error for a smooth
  /// orientation): see SegmentReport::orientation_blend_deviation_rad.  FANUC CNT has no separate
  /// orientation zone: no effect there.  Intermediate fine points are never changed.
  bool smooth_orientation = true;
  double orientation_zone_fraction = 0.5;  ///< (0, 0.5]; the controller clips zones to half a segment
  void validate() const;  ///< InvalidInputError naming a bad field
};

struct GreedyOptions {
  FitThresholds thresholds;
  bool use_movel = true, use_movec = true, use_movej = true;
  /// A MoveC whose arc is shorter than this (mm) is not used (MoveL covers such stretches; very short
  /// circles make the controller's circle point ill-conditioned).  The published method uses 50 mm.
  double min_movec_length_mm = 10.0;
  /// After the greedy pass, segments shorter than this (mm) are merged with a neighbour (the published
  /// method's merge_bp2 with min_length = 8 mm): the union is refitted with the best enabled type and
  /// the segments after it are refitted from its end; merged or refitted segments may exceed the
  /// thresholds (SegmentReport::within_thresholds says so).  0 = off (default).
  double min_segment_length_mm = 0.0;
  ProgramOptions program;
  void validate() const;
};

/// A fitted segment in the report.
struct SegmentReport {
  MotionType type = MotionType::MoveL;
  Eigen::Index begin = 0, end = 0;  ///< covered dense points
  double length_mm = 0.0;
  double max_position_error_mm = 0.0, max_normal_error_rad = 0.0;
  double mean_position_error_mm = 0.0;
  /// False when even the shortest candidate exceeded the thresholds (then a 1-step MoveL was forced), or
  /// when merging short segments (GreedyOptions::min_segment_length_mm) left it above them.
  bool within_thresholds = true;
  /// Orientation rate of the slerp (rad/mm, base frame; MoveJ: 0 = not slerped) and, at the waypoint
  /// ending this segment, the jump to the next segment's rate (rad/mm), the orientation zone written
  /// there (mm; 0 when not widened) and the bound 0.25 x zone x jump (rad) on how far the blended
  /// orientation departs from the slerps there (0 when not widened).
  double orientation_rate_rad_mm = 0.0, orientation_rate_jump_rad_mm = 0.0;
  double orientation_zone_mm = 0.0, orientation_blend_deviation_rad = 0.0;
};

struct FitReport {
  std::vector<SegmentReport> segments;
  int movel_count = 0, movec_count = 0, movej_count = 0;
  /// Over all dense points (each point counted once, by the first segment covering it).
  double max_position_error_mm = 0.0, mean_position_error_mm = 0.0;
  double max_normal_error_rad = 0.0, mean_normal_error_rad = 0.0;
  Eigen::Index worst_point = -1;
  Eigen::VectorXd position_error_mm, normal_error_rad;  ///< per dense point
  long candidate_evaluations = 0;  ///< fits measured during the search
  double fit_time_s = 0.0;
  double max_orientation_rate_jump_rad_mm = 0.0;  ///< over the waypoints between segments
  std::size_t size() const { return segments.size(); }
};

struct FitResult {
  Program program;
  FitReport report;
  std::vector<PrimitiveFit> fits;  ///< the accepted fits (waypoint joints refined by IK), in order
};

/// Greedy fitting of the whole path.
FitResult fit_greedy(const PathFitter& fitter, const GreedyOptions& options = {});

/// The Program (and report) of a chain of fits (fits[k+1].start == fits[k].finish): used by the greedy
/// fitting and the baselines.  `forced` marks segments that exceeded the thresholds (may be empty).
FitResult assemble(const PathFitter& fitter, std::vector<PrimitiveFit> fits, const ProgramOptions& options,
                   const std::vector<bool>& forced = {});

}  // namespace curvetrack::fitting
