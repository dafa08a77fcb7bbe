#include "bindings.hpp"

#include "curvetrack/adjustment/error_compensation.hpp"
#include "curvetrack/adjustment/speed_search.hpp"

namespace curvetrack::py_bindings {

void init_adjustment(py::module_& parent) {
  using namespace curvetrack::adjustment;
  py::module_ m = parent.def_submodule(
      "adjustment", "Waypoint adjustment on the controller emulator: error-direction and multi-peak gradient stages (mm, rad)");

  py::class_<CompensationOptions>(m, "CompensationOptions", "Gains and rules of one error-direction step")
      .def(py::init<>())
      .def_readwrite("position_gain", &CompensationOptions::position_gain)
      .def_readwrite("orientation_gain", &CompensationOptions::orientation_gain)
      .def_readwrite("endpoint_gain_factor", &CompensationOptions::endpoint_gain_factor)
      .def_readwrite("breakpoint_gate_mm", &CompensationOptions::breakpoint_gate_mm)
      .def_readwrite("adjust_via", &CompensationOptions::adjust_via)
      .def_readwrite("update_smoothing_mm", &CompensationOptions::update_smoothing_mm)
      .def("check", &CompensationOptions::check);

  py::class_<GradientOptions>(m, "GradientOptions", "The multi-peak gradient stage (differences through the emulator)")
      .def(py::init<>())
      .def_readwrite("max_peaks", &GradientOptions::max_peaks)
      .def_readwrite("peak_fraction", &GradientOptions::peak_fraction)
      .def_readwrite("breakpoints_per_peak", &GradientOptions::breakpoints_per_peak)
      .def_readwrite("perturbation_mm", &GradientOptions::perturbation_mm)
      .def_readwrite("step", &GradientOptions::step)
      .def_readwrite("damping", &GradientOptions::damping)
      .def_readwrite("breakpoint_gate_mm", &GradientOptions::breakpoint_gate_mm)
      .def_readwrite("residual_window_mm", &GradientOptions::residual_window_mm)
      .def_readwrite("residual_spacing_mm", &GradientOptions::residual_spacing_mm)
      .def("check", &GradientOptions::check);

  py::class_<AdjustmentOptions>(m, "AdjustmentOptions", "The adjustment loop's settings")
      .def(py::init<>())
      .def_readwrite("compensation", &AdjustmentOptions::compensation)
      .def_readwrite("gradient", &AdjustmentOptions::gradient)
      .def_readwrite("use_gradient", &AdjustmentOptions::use_gradient)
      .def_readwrite("max_iterations", &AdjustmentOptions::max_iterations)
      .def_readwrite("patience", &AdjustmentOptions::patience)
      .def_readwrite("stage1_min_improvement", &AdjustmentOptions::stage1_min_improvement)
      .def_readwrite("target_position_error_mm", &AdjustmentOptions::target_position_error_mm)
      .def_readwrite("target_needs_spec", &AdjustmentOptions::target_needs_spec)
      .def_property(
          "dynamics", [](const AdjustmentOptions& o) { return o.emulation.dynamics; },
          [](AdjustmentOptions& o, bool d) { o.emulation.dynamics = d; }, "servo model on (default) or the reference path")
      .def("check", &AdjustmentOptions::check);

  py::class_<WaypointUpdate>(m, "WaypointUpdate", "What one step did to one breakpoint")
      .def_readonly("primitive", &WaypointUpdate::primitive)
      .def_readonly("via", &WaypointUpdate::via)
      .def_readonly("sample", &WaypointUpdate::sample)
      .def_readonly("s_mm", &WaypointUpdate::s_mm)
      .def_readonly("position_error_mm", &WaypointUpdate::position_error_mm)
      .def_readonly("normal_error_rad", &WaypointUpdate::normal_error_rad)
      .def_readonly("delta_position_mm", &WaypointUpdate::delta_position_mm)
      .def_readonly("delta_rotation_rad", &WaypointUpdate::delta_rotation_rad);

  py::class_<AdjustmentIteration>(m, "AdjustmentIteration", "One execution of the loop")
      .def_readonly("iteration", &AdjustmentIteration::iteration)
      .def_readonly("stage", &AdjustmentIteration::stage)
      .def_readonly("executions", &AdjustmentIteration::executions)
      .def_readonly("from_iteration", &AdjustmentIteration::from_iteration)
      .def_readonly("max_position_error_mm", &AdjustmentIteration::max_position_error_mm)
      .def_readonly("mean_position_error_mm", &AdjustmentIteration::mean_position_error_mm)
      .def_readonly("max_normal_error_rad", &AdjustmentIteration::max_normal_error_rad)
      .def_readonly("mean_speed_mm_s", &AdjustmentIteration::mean_speed_mm_s)
      .def_readonly("speed_cv", &AdjustmentIteration::speed_cv)
      .def_readonly("cycle_time_s", &AdjustmentIteration::cycle_time_s)
      .def_readonly("max_waypoint_shift_mm", &AdjustmentIteration::max_waypoint_shift_mm)
      .def_readonly("passed", &AdjustmentIteration::passed);

  py::class_<AdjustmentResult>(m, "AdjustmentResult", "The best program, its execution and tracking, the history")
      .def_readonly("program", &AdjustmentResult::program)
      .def_readonly("execution", &AdjustmentResult::execution)
      .def_readonly("tracking", &AdjustmentResult::tracking)
      .def_readonly("history", &AdjustmentResult::history)
      .def_readonly("best_iteration", &AdjustmentResult::best_iteration)
      .def_readonly("reached_target", &AdjustmentResult::reached_target)
      .def_readonly("last_updates", &AdjustmentResult::last_updates);

  py::class_<WaypointAdjuster>(m, "WaypointAdjuster",
                               "Waypoint adjustment of programs on one controller against one desired curve")
      .def(py::init<const controller::Controller&, const TrackingEvaluator&>(), py::arg("controller"), py::arg("evaluator"),
           py::keep_alive<1, 2>(), py::keep_alive<1, 3>())
      .def("run",
           [](const WaypointAdjuster& a, const Program& p, const AdjustmentOptions& o) {
             py::gil_scoped_release release;
             return a.run(p, o);
           },
           py::arg("program"), py::arg("options") = AdjustmentOptions())
      .def("measure",
           [](const WaypointAdjuster& a, const Program& p, bool dynamics) {
             controller::EmulationOptions eo;
             eo.dynamics = dynamics;
             controller::EmulationResult exe;
             TrackingReport rep;
             {
               py::gil_scoped_release release;
               a.measure(p, eo, exe, rep);
             }
             return py::make_tuple(exe, rep);
           },
           py::arg("program"), py::arg("dynamics") = true, "(execution, tracking report) of one run");

  py::class_<SpeedSearchOptions>(m, "SpeedSearchOptions", "Bisection on the programmed speed (mm/s)")
      .def(py::init<>())
      .def_readwrite("min_mm_s", &SpeedSearchOptions::min_mm_s)
      .def_readwrite("max_mm_s", &SpeedSearchOptions::max_mm_s)
      .def_readwrite("tolerance_mm_s", &SpeedSearchOptions::tolerance_mm_s)
      .def_readwrite("adjust", &SpeedSearchOptions::adjust)
      .def_readwrite("adjustment", &SpeedSearchOptions::adjustment)
      .def("check", &SpeedSearchOptions::check);

  py::class_<SpeedTrial>(m, "SpeedTrial", "One trial speed of the search")
      .def_readonly("speed_mm_s", &SpeedTrial::speed_mm_s)
      .def_readonly("passed", &SpeedTrial::passed)
      .def_readonly("max_position_error_mm", &SpeedTrial::max_position_error_mm)
      .def_readonly("max_normal_error_rad", &SpeedTrial::max_normal_error_rad)
      .def_readonly("speed_cv", &SpeedTrial::speed_cv)
      .def_readonly("mean_speed_mm_s", &SpeedTrial::mean_speed_mm_s)
      .def_readonly("iterations", &SpeedTrial::iterations)
      .def_readonly("executions", &SpeedTrial::executions);

  py::class_<SpeedSearchResult>(m, "SpeedSearchResult", "Highest passing speed, its adjusted program and the trials")
      .def_readonly("speed_mm_s", &SpeedSearchResult::speed_mm_s)
      .def_readonly("found", &SpeedSearchResult::found)
      .def_readonly("best", &SpeedSearchResult::best)
      .def_readonly("trials", &SpeedSearchResult::trials);

  m.def("with_tcp_speed", &with_tcp_speed, py::arg("program"), py::arg("v_mm_s"),
        "The program with programmed speed v (mm/s, its vendor's custom speed) from primitive 1 on");
  m.def("fastest_passing_speed",
        [](const WaypointAdjuster& a, const Program& p, const SpeedSearchOptions& o) {
          py::gil_scoped_release release;
          return fastest_passing_speed(a, p, o);
        },
        py::arg("adjuster"), py::arg("program"), py::arg("options") = SpeedSearchOptions());

  m.def("compensate_errors",
        [](const Program& p, const InverseKinematics& ik, const TrackingReport& rep, const TrackingEvaluator& ev,
           const CompensationOptions& o) {
          std::vector<WaypointUpdate> ups;
          Program out = compensate_errors(p, ik, rep, ev.curve(), o, &ups);
          return py::make_tuple(out, ups);
        },
        py::arg("program"), py::arg("ik"), py::arg("tracking"), py::arg("evaluator"), py::arg("options") = CompensationOptions(),
        "One error-direction step: (program, updates)");
  m.def("breakpoint_primitives",
        [](const Program& p, const TrackingEvaluator& ev, double gate) { return breakpoint_primitives(p, ev.curve(), gate); },
        py::arg("program"), py::arg("evaluator"), py::arg("gate_mm") = 200.0);
}

}  // namespace curvetrack::py_bindings
