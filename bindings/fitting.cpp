// Bindings of motion-primitive fitting (greedy fitting, the equally spaced MoveL baseline, extensions)
// in the submodule curvetrack._core.fitting.  Thin: argument conversion and GIL release only.
#include "bindings.hpp"

#include "curvetrack/error.hpp"
#include "curvetrack/fitting/equal_spacing.hpp"
#include "curvetrack/fitting/extension.hpp"
#include "curvetrack/fitting/greedy_fitting.hpp"
#include "curvetrack/fitting/primitive_fit.hpp"

namespace curvetrack::py_bindings {
namespace {

using namespace curvetrack::fitting;

Pose tcp_of(const RobotModel& robot, const py::object& tool) {
  if (py::isinstance<py::str>(tool)) return robot.tool(tool.cast<std::string>()).flange_T_tcp;
  return to_pose(tool.cast<Eigen::Matrix4d>(), "tool frame (flange_T_tcp)");
}

}  // namespace

void init_fitting(py::module_& parent) {
  py::module_ m = parent.def_submodule(
      "fitting", "Motion-primitive fitting of a resolved path: greedy MoveL/MoveC/MoveJ, equal-spacing baseline, extensions (mm, rad)");

  py::class_<FitThresholds>(m, "FitThresholds",
                                "Fit thresholds: position error (mm), normal error (rad), orientation-rate deviation (rad/mm, inf = none)")
      .def(py::init([](double pos, double normal, double rate) { return FitThresholds{pos, normal, rate}; }),
           py::arg("max_position_error_mm") = 0.02, py::arg("max_normal_error_rad") = 3.0 * M_PI / 180.0,
           py::arg("max_orientation_rate_deviation_rad_mm") = INFINITY)
      .def_readwrite("max_position_error_mm", &FitThresholds::max_position_error_mm)
      .def_readwrite("max_normal_error_rad", &FitThresholds::max_normal_error_rad)
      .def_readwrite("max_orientation_rate_deviation_rad_mm", &FitThresholds::max_orientation_rate_deviation_rad_mm)
      .def("__repr__", [](const FitThresholds& t) {
        return "FitThresholds(max_position_error_mm=" + std::to_string(t.max_position_error_mm) +
               ", max_normal_error_rad=" + std::to_string(t.max_normal_error_rad) +
               ", max_orientation_rate_deviation_rad_mm=" + std::to_string(t.max_orientation_rate_deviation_rad_mm) + ")";
      });

  py::class_<PathState>(m, "PathState", "TCP position (mm), rotation and joints (rad) on the path")
      .def_readonly("position_mm", &PathState::position_mm)
      .def_readonly("rotation", &PathState::rotation)
      .def_readonly("joints_rad", &PathState::joints_rad);

  py::class_<PrimitiveFit>(m, "PrimitiveFit", "One fitted primitive covering dense points [begin, end]")
      .def_readonly("type", &PrimitiveFit::type)
      .def_readonly("begin", &PrimitiveFit::begin)
      .def_readonly("end", &PrimitiveFit::end)
      .def_readonly("valid", &PrimitiveFit::valid)
      .def_readonly("reason", &PrimitiveFit::reason)
      .def_readonly("start", &PrimitiveFit::start)
      .def_readonly("finish", &PrimitiveFit::finish)
      .def_readonly("via", &PrimitiveFit::via)
      .def_readonly("centre_mm", &PrimitiveFit::centre_mm)
      .def_readonly("axis", &PrimitiveFit::axis)
      .def_readonly("radius_mm", &PrimitiveFit::radius_mm)
      .def_readonly("sweep_rad", &PrimitiveFit::sweep_rad)
      .def_readonly("length_mm", &PrimitiveFit::length_mm)
      .def_readonly("max_position_error_mm", &PrimitiveFit::max_position_error_mm)
      .def_readonly("max_normal_error_rad", &PrimitiveFit::max_normal_error_rad)
      .def_readonly("mean_position_error_mm", &PrimitiveFit::mean_position_error_mm)
      .def_readonly("mean_normal_error_rad", &PrimitiveFit::mean_normal_error_rad)
      .def_readonly("orientation_rate_deviation_rad_mm", &PrimitiveFit::orientation_rate_deviation_rad_mm)
      .def_readonly("measured", &PrimitiveFit::measured);

  m.def("read_resolved_path", [](const std::string& folder) {
          const ResolvedPath rp = ResolvedPath::read(folder);
          return py::make_tuple(rp.positions_mm, rp.normals, rp.joints_rad);
        }, py::arg("folder"),
        "(positions mm, normals, joints rad) from a folder with curve.csv and curve_js.csv");

  py::class_<PathFitter>(m, "PathFitter", "Constant fitting model of one resolved path (thread-safe)")
      .def(py::init([](const RobotModel& robot, const py::object& tool, const Points3& positions, const Points3& normals,
                       const JointArray& joints) {
             return PathFitter(robot, tcp_of(robot, tool), ResolvedPath{positions, normals, joints});
           }),
           py::arg("robot"), py::arg("tool"), py::arg("positions"), py::arg("normals"), py::arg("joints"))
      .def_property_readonly("size", &PathFitter::size)
      .def_property_readonly("arc_length_mm", &PathFitter::arc_length_mm)
      .def("fit", [](const PathFitter& f, MotionType type, Eigen::Index begin, Eigen::Index end,
                     const std::optional<PathState>& start) {
             return f.fit(type, begin, end, start ? &*start : nullptr);
           }, py::arg("type"), py::arg("begin"), py::arg("end"), py::arg("start") = std::nullopt)
      .def("measure", [](const PathFitter& f, PrimitiveFit fit) {
             f.measure(fit);
             return fit;
           }, py::arg("fit"), "The fit with its exact errors filled in");

  py::class_<SegmentReport>(m, "SegmentReport", "A fitted segment: type, covered points, length, errors")
      .def_readonly("type", &SegmentReport::type)
      .def_readonly("begin", &SegmentReport::begin)
      .def_readonly("end", &SegmentReport::end)
      .def_readonly("length_mm", &SegmentReport::length_mm)
      .def_readonly("max_position_error_mm", &SegmentReport::max_position_error_mm)
      .def_readonly("max_normal_error_rad", &SegmentReport::max_normal_error_rad)
      .def_readonly("mean_position_error_mm", &SegmentReport::mean_position_error_mm)
      .def_readonly("within_thresholds", &SegmentReport::within_thresholds)
      .def_readonly("orientation_rate_rad_mm", &SegmentReport::orientation_rate_rad_mm)
      .def_readonly("orientation_rate_jump_rad_mm", &SegmentReport::orientation_rate_jump_rad_mm)
      .def_readonly("orientation_zone_mm", &SegmentReport::orientation_zone_mm)
      .def_readonly("orientation_blend_deviation_rad", &SegmentReport::orientation_blend_deviation_rad);

  py::class_<FitReport>(m, "FitReport", "Segments by type, max and mean fit errors, per-point errors")
      .def_readonly("segments", &FitReport::segments)
      .def_readonly("movel_count", &FitReport::movel_count)
      .def_readonly("movec_count", &FitReport::movec_count)
      .def_readonly("movej_count", &FitReport::movej_count)
      .def_readonly("max_position_error_mm", &FitReport::max_position_error_mm)
      .def_readonly("mean_position_error_mm", &FitReport::mean_position_error_mm)
      .def_readonly("max_normal_error_rad", &FitReport::max_normal_error_rad)
      .def_readonly("mean_normal_error_rad", &FitReport::mean_normal_error_rad)
      .def_readonly("worst_point", &FitReport::worst_point)
      .def_readonly("position_error_mm", &FitReport::position_error_mm)
      .def_readonly("normal_error_rad", &FitReport::normal_error_rad)
      .def_readonly("candidate_evaluations", &FitReport::candidate_evaluations)
      .def_readonly("fit_time_s", &FitReport::fit_time_s)
      .def_readonly("max_orientation_rate_jump_rad_mm", &FitReport::max_orientation_rate_jump_rad_mm)
      .def("__len__", &FitReport::size)
      .def("__repr__", [](const FitReport& r) {
        return "FitReport(" + std::to_string(r.size()) + " segments: " + std::to_string(r.movel_count) + " MoveL, " +
               std::to_string(r.movec_count) + " MoveC, " + std::to_string(r.movej_count) +
               " MoveJ; max " + std::to_string(r.max_position_error_mm) + " mm, mean " +
               std::to_string(r.mean_position_error_mm) + " mm)";
      });

  py::class_<FitResult>(m, "FitResult", "program + report + the accepted fits")
      .def_readonly("program", &FitResult::program)
      .def_readonly("report", &FitResult::report)
      .def_readonly("fits", &FitResult::fits);

  auto program_options = [](const std::optional<Speed>& speed, const std::optional<Zone>& zone, const std::string& tool,
                            bool smooth_orientation, double orientation_zone_fraction) {
    ProgramOptions po;
    po.speed = speed;
    po.zone = zone;
    po.tool_name = tool;
    po.smooth_orientation = smooth_orientation;
    po.orientation_zone_fraction = orientation_zone_fraction;
    return po;
  };
  const ProgramOptions po0;

  m.def("fit_greedy",
        [program_options](const PathFitter& f, const FitThresholds& thr, bool movel, bool movec, bool movej,
                          double min_movec, const std::optional<Speed>& speed, const std::optional<Zone>& zone,
                          const std::string& tool_name, bool smooth, double fraction, double min_segment) {
          GreedyOptions o;
          o.min_segment_length_mm = min_segment;
          o.thresholds = thr;
          o.use_movel = movel;
          o.use_movec = movec;
          o.use_movej = movej;
          o.min_movec_length_mm = min_movec;
          o.program = program_options(speed, zone, tool_name, smooth, fraction);
          py::gil_scoped_release release;
          return fit_greedy(f, o);
        },
        py::arg("fitter"), py::arg("thresholds") = FitThresholds(), py::arg("movel") = true, py::arg("movec") = true,
        py::arg("movej") = true, py::arg("min_movec_length_mm") = GreedyOptions().min_movec_length_mm,
        py::arg("speed") = std::nullopt, py::arg("zone") = std::nullopt, py::arg("tool_name") = "",
        py::arg("smooth_orientation") = po0.smooth_orientation,
        py::arg("orientation_zone_fraction") = po0.orientation_zone_fraction,
        py::arg("min_segment_length_mm") = GreedyOptions().min_segment_length_mm,
        "Greedy MoveL/MoveC/MoveJ fitting of the whole path (see greedy_fitting.hpp)");

  m.def("fit_equal_spacing",
        [program_options](const PathFitter& f, Eigen::Index n, const std::optional<Speed>& speed,
                          const std::optional<Zone>& zone, const std::string& tool_name, bool smooth, double fraction) {
          const ProgramOptions po = program_options(speed, zone, tool_name, smooth, fraction);
          py::gil_scoped_release release;
          return fit_equal_spacing(f, n, po);
        },
        py::arg("fitter"), py::arg("segments"), py::arg("speed") = std::nullopt, py::arg("zone") = std::nullopt,
        py::arg("tool_name") = "", py::arg("smooth_orientation") = po0.smooth_orientation,
        py::arg("orientation_zone_fraction") = po0.orientation_zone_fraction, "N equally spaced MoveL between dense points");

  m.def("fit_equal_spacing_for",
        [program_options](const PathFitter& f, const FitThresholds& thr, Eigen::Index max_segments,
                          const std::optional<Speed>& speed, const std::optional<Zone>& zone, const std::string& tool_name,
                          bool smooth, double fraction) {
          const ProgramOptions po = program_options(speed, zone, tool_name, smooth, fraction);
          py::gil_scoped_release release;
          return fit_equal_spacing_for(f, thr, max_segments, po);
        },
        py::arg("fitter"), py::arg("thresholds"), py::arg("max_segments") = 5000, py::arg("speed") = std::nullopt,
        py::arg("zone") = std::nullopt, py::arg("tool_name") = "", py::arg("smooth_orientation") = po0.smooth_orientation,
        py::arg("orientation_zone_fraction") = po0.orientation_zone_fraction,
        "The smallest number of equally spaced MoveL meeting the thresholds");

  m.def("extend_program",
        [](const Program& p, const RobotModel& robot, const py::object& tool, double start_mm, double end_mm) {
          const Pose tcp = tcp_of(robot, tool);
          py::gil_scoped_release release;
          return extend_program(p, robot, tcp, ExtensionOptions{start_mm, end_mm});
        },
        py::arg("program"), py::arg("robot"), py::arg("tool"), py::arg("start_mm") = 100.0, py::arg("end_mm") = 100.0,
        "The program with its first and last primitives extended along themselves (mm)");
}

}  // namespace curvetrack::py_bindings
