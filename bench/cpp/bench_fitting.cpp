// Greedy primitive fitting vs the equally spaced MoveL baseline, and the fitting time (one core).
// Curve 1 (50,000 points) is placed in front of the IRB 6640 with the paint gun: the baseline-like pose
// (centroid near (2/3 x0, y0, z0/2) of the home TCP, curve normal along base +x) and a placement
// optimised from it by PlacementProblem::refine (local, 500-point stage, BOBYQA); the path is resolved
// by the tool-roll solver.  The blade is the RobotStudio recording's resolved path (rsdata/blade).
// Target: fitting curve 1 at 0.02 mm in <= 1 s.
//   usage: bench_fitting [shared_dir]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "curvetrack/curve_library.hpp"
#include "curvetrack/error.hpp"
#include "curvetrack/fitting/equal_spacing.hpp"
#include "curvetrack/fitting/greedy_fitting.hpp"
#include "curvetrack/kinematics.hpp"
#include "curvetrack/redundancy/placement.hpp"
#include "curvetrack/redundancy/tool_roll.hpp"

#include "test_paths.hpp"

using namespace curvetrack;
using namespace curvetrack::fitting;

namespace {

double cpu_s() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

IkBranch branch(int b) { return curvetrack::testing::branch_of_index(b); }

void compare(const char* name, const PathFitter& F) {
  std::printf("\n== %s: %ld points, %.1f mm\n", name, static_cast<long>(F.size()), F.arc_length_mm()[F.size() - 1]);
  std::printf("  threshold |  greedy: segs (L/C/J)  max err    time |  equal MoveL same N: max err | equal N for greedy max\n");
  for (double thr : {0.02, 0.05, 0.1, 0.3}) {
    GreedyOptions o;
    o.thresholds.max_position_error_mm = thr;
    const double c0 = cpu_s();
    const auto t0 = std::chrono::steady_clock::now();
    const FitResult g = fit_greedy(F, o);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double cpu = cpu_s() - c0;
    const auto n = static_cast<Eigen::Index>(g.fits.size());
    const FitResult eq = fit_equal_spacing(F, n);
    FitThresholds same;
    same.max_position_error_mm = g.report.max_position_error_mm;
    same.max_normal_error_rad = M_PI;
    Eigen::Index need = -1;
    try {
      need = static_cast<Eigen::Index>(fit_equal_spacing_for(F, same, 5000).fits.size());
    } catch (const UnreachableError&) {
    }
    std::printf("  %6.3f mm | %5ld (%ld/%ld/%ld) %8.4f mm %5.3f s (cpu %5.3f s) | %8.4f mm | %ld\n", thr, static_cast<long>(n),
                static_cast<long>(g.report.movel_count), static_cast<long>(g.report.movec_count),
                static_cast<long>(g.report.movej_count), g.report.max_position_error_mm, wall, cpu,
                eq.report.max_position_error_mm, static_cast<long>(need));
  }
  // The published illustration: 30 equally spaced MoveL vs greedy with about 17 segments.
  const FitResult eq30 = fit_equal_spacing(F, 30);
  std::printf("  30 equal MoveL: max %.3f mm (mean %.3f mm)\n", eq30.report.max_position_error_mm,
              eq30.report.mean_position_error_mm);
  for (double thr : {0.1, 0.2, 0.3, 0.5}) {
    GreedyOptions o;
    o.thresholds.max_position_error_mm = thr;
    const FitResult g = fit_greedy(F, o);
    std::printf("  greedy at %.2f mm: %zu segments, max %.3f mm; %zu equal MoveL leave %.3f mm\n", thr, g.fits.size(),
                g.report.max_position_error_mm, g.fits.size(),
                fit_equal_spacing(F, static_cast<Eigen::Index>(g.fits.size())).report.max_position_error_mm);
  }
  // The published merge of segments shorter than 8 mm (GreedyOptions::min_segment_length_mm).
  for (double thr : {0.02, 0.1}) {
    GreedyOptions o;
    o.thresholds.max_position_error_mm = thr;
    const FitResult g = fit_greedy(F, o);
    o.min_segment_length_mm = 8.0;
    const double c0 = cpu_s();
    const FitResult m = fit_greedy(F, o);
    const double cpu = cpu_s() - c0;
    double shortest = INFINITY, shortest_m = INFINITY;
    for (const auto& f : g.fits) shortest = std::min(shortest, f.length_mm);
    for (const auto& f : m.fits) shortest_m = std::min(shortest_m, f.length_mm);
    std::printf("  merge < 8 mm at %.2f mm: %zu -> %zu segments (shortest %.1f -> %.1f mm), max %.4f -> %.4f mm, cpu %.3f s\n",
                thr, g.fits.size(), m.fits.size(), shortest, shortest_m, g.report.max_position_error_mm,
                m.report.max_position_error_mm, cpu);
  }
}

}  // namespace

int main(int argc, char** argv) {
  const std::string shared = argc > 1 ? argv[1] : CURVETRACK_SOURCE_DIR "/../shared";
  const RobotModel robot = RobotModel::load("abb_irb6640_180_255", {CURVETRACK_SOURCE_DIR "/robots"});
  const Pose tcp = robot.tool("paint_gun").flange_T_tcp;
  const Curve c1 = builtin_curve("curve1", {{"points", 50000}});

  Pose T;
  int br = -1;
  ResolvedPath base_path;
  try {
    base_path = curvetrack::testing::curve1_baseline_like(robot, tcp, 50000, &T, &br);
  } catch (const std::exception& e) {
    std::printf("%s\n", e.what());
    return 1;
  }
  compare("curve1, baseline-like placement", PathFitter(robot, tcp, base_path));

  // Optimised placement: local refinement of the baseline decision on the 500-point stage.
  const Curve c500 = c1.subsampled(500);
  const redundancy::PlacementProblem prob(robot, tcp, c500.positions(), c500.normals());
  // The problem places p_base = exp([r]x)(p - c) + t with c its own centroid: convert the pose.
  const redundancy::Decision x0 = prob.decision_of(T, 0.0);
  redundancy::Decision step(7);
  step << 0.1, 0.1, 0.1, 100, 100, 100, 0.3;
  const auto t0 = std::chrono::steady_clock::now();
  const redundancy::RefineResult rr = prob.refine(x0, branch(br), prob.search_box(), 400, "bobyqa", step);
  std::printf("\nplacement refine: objective %.1f -> %.1f (min speed limit mm/s = -objective), %d evaluations, %.1f s\n",
              prob.evaluate(x0, branch(br)).objective, rr.objective, rr.evaluations,
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  const Pose Topt = prob.part_pose(rr.x);
  const Curve placed = c1.transformed(Topt);
  const redundancy::ToolRollSolver solver(robot, tcp);
  const auto res = solver.resolve(placed.positions(), placed.normals(), rr.x[6], branch(br));
  if (res.success) {
    compare("curve1, optimised placement", PathFitter(robot, tcp, ResolvedPath{placed.positions(), placed.normals(), res.joints}));
  } else {
    std::printf("optimised placement does not resolve at 50,000 points: %s\n", res.message.c_str());
  }

  const std::string blade = shared + "/rsdata/blade";
  if (std::filesystem::exists(blade + "/curve_js.csv")) {
    const ResolvedPath rp = ResolvedPath::read(blade);
    const Pose gun = pose_from_quaternion(Eigen::Vector3d(75, 0, 493.30127019), Eigen::Vector4d(0.9659258, 0, 0.2588190, 0));
    compare("blade (RobotStudio recording, resolved path)", PathFitter(robot, gun, rp));
  } else {
    std::printf("\n(blade recording not found under %s)\n", blade.c_str());
  }
  return 0;
}
