#include "curvetrack/fitting/greedy_fitting.hpp"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>

#include "curvetrack/configuration.hpp"
#include "curvetrack/error.hpp"

namespace curvetrack::fitting {
namespace {

bool is_fanuc(const RobotModel& robot) {
  std::string v = robot.vendor();
  std::transform(v.begin(), v.end(), v.begin(), [](unsigned char c) { return std::toupper(c); });
  return v == "FANUC";
}

Target make_target(const PathFitter& F, const PathState& st, bool fanuc) {
  Target t = Target::from_pose(st.pose(), st.joints_rad);
  if (const InverseKinematics* ik = F.ik()) {
    if (fanuc) t.fanuc_config = fanuc_config(*ik, st.joints_rad).to_string();
    else t.confdata = abb_confdata(*ik, st.joints_rad);
  }
  return t;
}

// A MoveL from `start` (or the resolved state at b) to the resolved state at e: the fallback when no
// candidate meets the thresholds, so that the fitting always advances.
PrimitiveFit forced_line(const PathFitter& F, Eigen::Index b, Eigen::Index e, const PathState* start) {
  PrimitiveFit f = F.line_through(b, e);
  if (start) {
    f.start = *start;
    f.length_mm = (f.finish.position_mm - f.start.position_mm).norm();
    f.valid = f.length_mm > 1e-9;
  }
  if (!f.valid) f = F.fit(MotionType::MoveL, b, e, start);
  return f;
}

// Waypoint joints: the IK solution of the fitted pose nearest the resolved joints there.
void refine_joints(const PathFitter& F, PrimitiveFit& f, bool first) {
  if (f.type == MotionType::MoveJ) return;
  f.finish.joints_rad = F.joints_for(f.finish.pose(), f.finish.joints_rad);
  if (f.type == MotionType::MoveC) f.via.joints_rad = F.joints_for(f.via.pose(), f.via.joints_rad);
  if (first) f.start.joints_rad = F.joints_for(f.start.pose(), f.start.joints_rad);
}

bool within(const PrimitiveFit& f, const FitThresholds& t) {
  return f.max_position_error_mm <= t.max_position_error_mm && f.max_normal_error_rad <= t.max_normal_error_rad &&
         f.orientation_rate_deviation_rad_mm <= t.max_orientation_rate_deviation_rad_mm;
}

// The fit of `type` over [b, e] from `start` (nullptr: unconstrained), measured and with refined joints;
// invalid when the type cannot fit there (or is a MoveC shorter than the minimum).
PrimitiveFit measured_fit(const PathFitter& F, MotionType type, Eigen::Index b, Eigen::Index e, const PathState* start,
                          const GreedyOptions& o) {
  PrimitiveFit f = F.fit(type, b, e, start);
  if (f.valid && type == MotionType::MoveC && f.length_mm < o.min_movec_length_mm) {
    f.valid = false;
    f.reason = "MoveC shorter than min_movec_length_mm";
  }
  if (!f.valid) return f;
  F.measure(f);
  refine_joints(F, f, start == nullptr);
  return f;
}

// Of the enabled types, the fit over [b, e] with the smallest max position error (invalid if none fits).
PrimitiveFit best_fit(const PathFitter& F, const std::vector<MotionType>& types, Eigen::Index b, Eigen::Index e,
                      const PathState* start, const GreedyOptions& o) {
  PrimitiveFit best;
  for (MotionType t : types) {
    PrimitiveFit f = measured_fit(F, t, b, e, start, o);
    if (f.valid && (!best.valid || f.max_position_error_mm < best.max_position_error_mm)) best = f;
  }
  return best;
}

// After the end of segment from - 1 moved: refits segments from.. on their point ranges from the new
// previous end (each keeps its type when that still fits, else the best enabled type, else a forced
// MoveL), since every constrained fit depends on its start.
void refit_chain(const PathFitter& F, std::vector<PrimitiveFit>& fits, std::vector<bool>& forced, std::size_t from,
                 const std::vector<MotionType>& types, const GreedyOptions& o) {
  for (std::size_t k = from; k < fits.size(); ++k) {
    const PathState& st = fits[k - 1].finish;
    PrimitiveFit f = measured_fit(F, fits[k].type, fits[k].begin, fits[k].end, &st, o);
    if (!f.valid) f = best_fit(F, types, fits[k].begin, fits[k].end, &st, o);
    if (!f.valid) {
      f = forced_line(F, fits[k].begin, fits[k].end, &st);
      if (!f.valid)
        throw InvalidInputError("fit_greedy: merging short segments left segment " + std::to_string(k) +
                                " without a fit (" + f.reason + ")");
      F.measure(f);
      refine_joints(F, f, false);
    }
    forced[k] = !within(f, o.thresholds);
    fits[k] = f;
  }
}

// The published method's merge_bp2: while a segment is shorter than min_segment_length_mm, it is merged
// with the neighbour whose union fits best (the union refitted with the best enabled type from the
// earlier one's start), and the segments after it are refitted from the new end.
void merge_short_segments(const PathFitter& F, std::vector<PrimitiveFit>& fits, std::vector<bool>& forced,
                          const std::vector<MotionType>& types, const GreedyOptions& o) {
  while (fits.size() > 1) {
    std::size_t k = 0;
    for (std::size_t i = 1; i < fits.size(); ++i)
      if (fits[i].length_mm < fits[k].length_mm) k = i;
    if (!(fits[k].length_mm < o.min_segment_length_mm)) return;
    PrimitiveFit merged;
    std::size_t j = 0;  // merged = segments j and j + 1
    for (std::size_t cand : {k > 0 ? k - 1 : k, k + 1 < fits.size() ? k : k - 1}) {
      const PathState* st = cand > 0 ? &fits[cand - 1].finish : nullptr;
      PrimitiveFit f = best_fit(F, types, fits[cand].begin, fits[cand + 1].end, st, o);
      if (f.valid && (!merged.valid || f.max_position_error_mm < merged.max_position_error_mm)) {
        merged = f;
        j = cand;
      }
    }
    if (!merged.valid) return;  // nothing fits the union: keep the short segment
    fits[j] = merged;
    forced[j] = !within(merged, o.thresholds);
    fits.erase(fits.begin() + static_cast<std::ptrdiff_t>(j + 1));
    forced.erase(forced.begin() + static_cast<std::ptrdiff_t>(j + 1));
    refit_chain(F, fits, forced, j + 1, types, o);
  }
}

}  // namespace

void GreedyOptions::validate() const {
  thresholds.validate();
  if (!use_movel && !use_movec && !use_movej)
    throw InvalidInputError("GreedyOptions: at least one of use_movel, use_movec, use_movej must be true");
  if (!(std::isfinite(min_segment_length_mm) && min_segment_length_mm >= 0))
    throw InvalidInputError("GreedyOptions.min_segment_length_mm must be finite and >= 0, got " +
                            std::to_string(min_segment_length_mm));
  if (!(std::isfinite(min_movec_length_mm) && min_movec_length_mm >= 0))
    throw InvalidInputError("GreedyOptions.min_movec_length_mm must be finite and >= 0, got " +
                            std::to_string(min_movec_length_mm));
  program.validate();
}

void ProgramOptions::validate() const {
  if (speed) speed->check("ProgramOptions.speed");
  if (zone) zone->check("ProgramOptions.zone");
  if (!(std::isfinite(orientation_zone_fraction) && orientation_zone_fraction > 0 && orientation_zone_fraction <= 0.5))
    throw InvalidInputError("ProgramOptions.orientation_zone_fraction must be in (0, 0.5], got " +
                            std::to_string(orientation_zone_fraction));
}

FitResult fit_greedy(const PathFitter& F, const GreedyOptions& o) {
  o.validate();
  const auto t0 = std::chrono::steady_clock::now();
  const Eigen::Index N = F.size();
  std::vector<PrimitiveFit> fits;
  std::vector<bool> forced;
  std::vector<MotionType> types;
  if (o.use_movel) types.push_back(MotionType::MoveL);
  if (o.use_movec) types.push_back(MotionType::MoveC);
  if (o.use_movej) types.push_back(MotionType::MoveJ);

  std::optional<PathState> state;
  Eigen::Index a = 0;
  Eigen::Index guess = std::max<Eigen::Index>(1, (N - 1) / 25);  // the published initial step
  long evaluations = 0;
  while (a < N - 1) {
    const PathState* st = state ? &*state : nullptr;
    auto feasible = [&](MotionType type, Eigen::Index e, PrimitiveFit& out) {
      out = F.fit(type, a, e, st);
      if (!out.valid) return false;
      ++evaluations;
      return F.measure(out, &o.thresholds);
    };
    PrimitiveFit best;
    bool have = false;
    Eigen::Index reach = a;
    for (MotionType type : types) {
      // A circle needs 3 points.
      const Eigen::Index first = std::max(have ? reach + 1 : a + 1, type == MotionType::MoveC ? a + 2 : a + 1);
      if (first > N - 1) continue;
      PrimitiveFit cand, good;
      if (!feasible(type, first, cand)) continue;
      good = cand;
      Eigen::Index lo = first, hi = -1, step = guess;
      while (lo < N - 1) {  // gallop
        const Eigen::Index e = std::min(N - 1, lo + step);
        if (feasible(type, e, cand)) {
          lo = e;
          good = cand;
          step *= 2;
        } else {
          hi = e;
          break;
        }
      }
      if (hi >= 0) {
        while (hi - lo > 1) {  // bisection: lo feasible, hi not
          const Eigen::Index mid = lo + (hi - lo) / 2;
          if (feasible(type, mid, cand)) {
            lo = mid;
            good = cand;
          } else {
            hi = mid;
          }
        }
      }
      if (type == MotionType::MoveC && good.length_mm < o.min_movec_length_mm) continue;
      if (!have || lo > reach) {
        best = good;
        reach = lo;
        have = true;
      }
    }
    bool was_forced = false;
    if (!have) {
      best = forced_line(F, a, a + 1, st);
      if (!best.valid)
        throw InvalidInputError("fit_greedy: no primitive can continue the path at point " + std::to_string(a) +
                                " (" + best.reason + ")");
      F.measure(best);
      reach = a + 1;
      was_forced = true;
    }
    refine_joints(F, best, st == nullptr);
    fits.push_back(best);
    forced.push_back(was_forced);
    state = best.finish;
    guess = std::max<Eigen::Index>(1, reach - a);
    a = reach;
  }
  if (o.min_segment_length_mm > 0) merge_short_segments(F, fits, forced, types, o);
  FitResult res = assemble(F, std::move(fits), o.program, forced);
  res.report.candidate_evaluations = evaluations;
  res.report.fit_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  res.program.metadata["generator"] = "curvetrack.fitting.greedy";
  res.program.metadata["max_position_error_mm"] = std::to_string(o.thresholds.max_position_error_mm);
  res.program.metadata["max_normal_error_rad"] = std::to_string(o.thresholds.max_normal_error_rad);
  return res;
}

FitResult assemble(const PathFitter& F, std::vector<PrimitiveFit> fits, const ProgramOptions& po,
                   const std::vector<bool>& forced) {
  if (fits.empty()) throw InvalidInputError("assemble: no fitted primitives");
  po.validate();
  if (!forced.empty() && forced.size() != fits.size())
    throw InvalidInputError("assemble: `forced` must be empty or have one entry per fit");
  const Eigen::Index N = F.size();
  FitResult res;
  FitReport& rep = res.report;
  rep.position_error_mm = Eigen::VectorXd::Constant(N, NAN);
  rep.normal_error_rad = Eigen::VectorXd::Constant(N, NAN);
  Eigen::VectorXd pe(N), ne(N);
  for (std::size_t k = 0; k < fits.size(); ++k) {
    PrimitiveFit& f = fits[k];
    if (!f.valid) throw InvalidInputError("assemble: fit " + std::to_string(k) + " is invalid (" + f.reason + ")");
    if (k > 0 && f.begin != fits[k - 1].end)
      throw InvalidInputError("assemble: fit " + std::to_string(k) + " starts at point " + std::to_string(f.begin) +
                              ", the previous one ends at " + std::to_string(fits[k - 1].end));
    F.measure(f, nullptr, &pe, &ne);
    const Eigen::Index from = k == 0 ? f.begin : f.begin + 1;
    rep.position_error_mm.segment(from, f.end - from + 1) = pe.segment(from, f.end - from + 1);
    rep.normal_error_rad.segment(from, f.end - from + 1) = ne.segment(from, f.end - from + 1);
    SegmentReport s;
    s.type = f.type;
    s.begin = f.begin;
    s.end = f.end;
    s.length_mm = f.length_mm;
    s.max_position_error_mm = f.max_position_error_mm;
    s.max_normal_error_rad = f.max_normal_error_rad;
    s.mean_position_error_mm = f.mean_position_error_mm;
    s.within_thresholds = forced.empty() ? true : !forced[k];
    rep.segments.push_back(s);
    if (f.type == MotionType::MoveL) ++rep.movel_count;
    else if (f.type == MotionType::MoveC) ++rep.movec_count;
    else ++rep.movej_count;
  }
  const Eigen::Index b0 = fits.front().begin, e1 = fits.back().end;
  const Eigen::Index covered = e1 - b0 + 1;
  rep.max_position_error_mm = rep.position_error_mm.segment(b0, covered).maxCoeff(&rep.worst_point);
  rep.worst_point += b0;
  rep.mean_position_error_mm = rep.position_error_mm.segment(b0, covered).mean();
  rep.max_normal_error_rad = rep.normal_error_rad.segment(b0, covered).maxCoeff();
  rep.mean_normal_error_rad = rep.normal_error_rad.segment(b0, covered).mean();

  // ---- the program -----------------------------------------------------------------------------
  const RobotModel& robot = F.robot();
  const bool fanuc = is_fanuc(robot);
  const Speed speed = po.speed ? *po.speed : (fanuc ? fanuc_speed(500.0) : abb_speed("v500"));
  const Zone zone = po.zone ? *po.zone : (fanuc ? fanuc_cnt(50) : abb_zone("z10"));
  const Zone fine = fanuc ? fanuc_fine() : abb_zone("fine");
  // Orientation rates, their jumps at the waypoints and (ABB blended waypoints) the widened
  // orientation zones (ProgramOptions::smooth_orientation).
  std::vector<Zone> zones(fits.size(), zone);
  zones.back() = fine;
  for (std::size_t k = 0; k < fits.size(); ++k) {
    const Eigen::Vector3d wk = PathFitter::orientation_rate(fits[k]);
    rep.segments[k].orientation_rate_rad_mm = fits[k].type == MotionType::MoveJ ? 0.0 : wk.norm();
    if (k + 1 == fits.size()) break;
    const PrimitiveFit& a = fits[k];
    const PrimitiveFit& b = fits[k + 1];
    const bool slerped = a.type != MotionType::MoveJ && b.type != MotionType::MoveJ;
    const Eigen::Vector3d wn = PathFitter::orientation_rate(b);
    const double jump = slerped ? (wn - wk).norm() : 0.0;
    rep.segments[k].orientation_rate_jump_rad_mm = jump;
    rep.max_orientation_rate_jump_rad_mm = std::max(rep.max_orientation_rate_jump_rad_mm, jump);
    if (!po.smooth_orientation || fanuc || zone.is_fine() || !slerped || !(jump > 0)) continue;
    const double h = po.orientation_zone_fraction * std::min(a.length_mm, b.length_mm);
    // The controller's orientation window: min(max(pzone_ori, pzone_tcp), zone_ori / rate) (RAPID
    // zonedata); zone_ori is widened too so that it does not shorten the window.
    const double rate_deg = std::max(wk.norm(), wn.norm()) * 180.0 / M_PI;
    const double window = std::min(std::max(zone.pzone_ori_mm, zone.pzone_tcp_mm), zone.zone_ori_deg / rate_deg);
    if (!(h > window)) continue;
    zones[k] = abb_custom_zone(zone.pzone_tcp_mm, std::max(h, zone.pzone_ori_mm), zone.pzone_eax_mm,
                               std::max(zone.zone_ori_deg, 1.01 * h * rate_deg), zone.zone_leax_mm, zone.zone_reax_deg);
    rep.segments[k].orientation_zone_mm = h;
    rep.segments[k].orientation_blend_deviation_rad = 0.25 * h * jump;
  }
  Program& prog = res.program;
  prog.robot = robot.name();
  prog.tool = po.tool_name.empty() ? std::string("fitted_tcp") : po.tool_name;
  prog.tool_frame = TcpPose::from_pose(F.flange_T_tcp());
  {
    Primitive p0 = Primitive::move_j(fits.front().start.joints_rad, speed, fine);
    p0.target = make_target(F, fits.front().start, fanuc);
    p0.metadata["role"] = "start";
    prog.primitives.push_back(p0);
  }
  for (std::size_t k = 0; k < fits.size(); ++k) {
    const PrimitiveFit& f = fits[k];
    const Zone& z = zones[k];
    Primitive p;
    if (f.type == MotionType::MoveL) {
      p = Primitive::move_l(make_target(F, f.finish, fanuc), speed, z);
    } else if (f.type == MotionType::MoveC) {
      p = Primitive::move_c(make_target(F, f.via, fanuc), make_target(F, f.finish, fanuc), speed, z);
    } else {
      p = Primitive::move_j(f.finish.joints_rad, speed, z);
      p.target = make_target(F, f.finish, fanuc);
    }
    p.metadata["curve_begin"] = std::to_string(f.begin);
    p.metadata["curve_end"] = std::to_string(f.end);
    prog.primitives.push_back(p);
  }
  prog.validate();
  res.fits = std::move(fits);
  return res;
}

}  // namespace curvetrack::fitting
