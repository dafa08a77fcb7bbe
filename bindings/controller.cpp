#include "bindings.hpp"

#include "curvetrack/controller/controller.hpp"
#include "curvetrack/controller/profile.hpp"
#include "curvetrack/error.hpp"

namespace curvetrack::py_bindings {

void init_controller(py::module_& m) {
  using namespace curvetrack::controller;
  py::enum_<ControllerVendor>(m, "ControllerVendor").value("ABB", ControllerVendor::Abb).value("FANUC", ControllerVendor::Fanuc);

  py::enum_<ServoModel>(m, "ServoModel").value("LowPass", ServoModel::LowPass).value("Deflection", ServoModel::Deflection);

  py::class_<ArmCompliance>(m, "ArmCompliance",
                            "The arm's configuration-dependent compliance (s^2): J1 from its acceleration by j1 . [1, cos q2, sin q2, "
                            "cos(q2+q3), sin(q2+q3)], J2/J3 from J2/J3's by j23 + j23_cos_q3 cos q3 + j23_sin_q3 sin q3, J4-J6 by wrist")
      .def(py::init<>())
      .def_readwrite("j1", &ArmCompliance::j1)
      .def_readwrite("j23", &ArmCompliance::j23)
      .def_readwrite("j23_cos_q3", &ArmCompliance::j23_cos_q3)
      .def_readwrite("j23_sin_q3", &ArmCompliance::j23_sin_q3)
      .def_readwrite("wrist", &ArmCompliance::wrist)
      .def_readwrite("q2_range_rad", &ArmCompliance::q2_range_rad)
      .def_readwrite("q3_range_rad", &ArmCompliance::q3_range_rad)
      .def("j1_at", &ArmCompliance::j1_at, py::arg("q2"), py::arg("q3"))
      .def("j23_at", &ArmCompliance::j23_at, py::arg("q3"));

  py::class_<ControllerProfile>(m, "ControllerProfile",
                                "Controller profile parameters (robots/<robot>/controller.yaml); times in controller time")
      .def(py::init([](ControllerVendor v) { return ControllerProfile::defaults(v); }), py::arg("vendor") = ControllerVendor::Abb)
      .def_static("load", &ControllerProfile::load, py::arg("path"))
      .def_static("for_robot", &ControllerProfile::for_robot, py::arg("robot"))
      .def("check", &ControllerProfile::check)
      .def_readwrite("vendor", &ControllerProfile::vendor)
      .def_readwrite("name", &ControllerProfile::name)
      .def_readonly("source", &ControllerProfile::source)
      .def_readwrite("sample_period_s", &ControllerProfile::sample_period_s)
      .def_readwrite("log_clock_factor", &ControllerProfile::log_clock_factor)
      .def_readwrite("ramp_time_s", &ControllerProfile::ramp_time_s)
      .def_readwrite("ramp_time_per_speed_s", &ControllerProfile::ramp_time_per_speed_s)
      .def_readwrite("brake_time_factor", &ControllerProfile::brake_time_factor)
      .def_readwrite("ramp_by_speed_change", &ControllerProfile::ramp_by_speed_change)
      .def_readwrite("brake_only_to_stop", &ControllerProfile::brake_only_to_stop)
      .def_readwrite("ramp_truncation", &ControllerProfile::ramp_truncation)
      .def_readwrite("rest_ramp_extra_s", &ControllerProfile::rest_ramp_extra_s)
      .def_readwrite("dip_ramp_time_per_speed_s", &ControllerProfile::dip_ramp_time_per_speed_s)
      .def_readwrite("dip_ramp_speed_cap_mm_s", &ControllerProfile::dip_ramp_speed_cap_mm_s)
      .def_readwrite("ramp_joint_acceleration_scale", &ControllerProfile::ramp_joint_acceleration_scale)
      .def_readwrite("max_mean_acceleration_mm_s2", &ControllerProfile::max_mean_acceleration_mm_s2)
      .def_readwrite("max_normal_acceleration_mm_s2", &ControllerProfile::max_normal_acceleration_mm_s2)
      .def_readwrite("corner_min_time_s", &ControllerProfile::corner_min_time_s)
      .def_readwrite("corner_turn_speed_mm_s", &ControllerProfile::corner_turn_speed_mm_s)
      .def_readwrite("corner_turn_exponent", &ControllerProfile::corner_turn_exponent)
      .def_readwrite("corner_turn_angle_exponent", &ControllerProfile::corner_turn_angle_exponent)
      .def_readwrite("orientation_turn_rate_deg_s", &ControllerProfile::orientation_turn_rate_deg_s)
      .def_readwrite("orientation_turn_rate_per_mm_deg_s", &ControllerProfile::orientation_turn_rate_per_mm_deg_s)
      .def_readwrite("fine_pass_speed_fraction", &ControllerProfile::fine_pass_speed_fraction)
      .def_readwrite("fine_pass_speed_min_mm_s", &ControllerProfile::fine_pass_speed_min_mm_s)
      .def_readwrite("joint_velocity_scale", &ControllerProfile::joint_velocity_scale)
      .def_readwrite("joint_acceleration_scale", &ControllerProfile::joint_acceleration_scale)
      .def_readwrite("blend_start_factor", &ControllerProfile::blend_start_factor)
      .def_readwrite("blend_linear_weight", &ControllerProfile::blend_linear_weight)
      .def_readwrite("zone_segment_fraction", &ControllerProfile::zone_segment_fraction)
      .def_readwrite("circle_path_frame", &ControllerProfile::circle_path_frame)
      .def_readwrite("cnt_blend_time_s", &ControllerProfile::cnt_blend_time_s)
      .def_readwrite("cnt_speed_exponent", &ControllerProfile::cnt_speed_exponent)
      .def_readwrite("servo_model", &ControllerProfile::servo_model)
      .def_readwrite("servo_compliance_s2", &ControllerProfile::servo_compliance_s2)
      .def_readwrite("servo_tangential_compliance_s2", &ControllerProfile::servo_tangential_compliance_s2,
                     "None: one compliance for the whole joint acceleration")
      .def_readwrite("servo_compliance_matrix_s2", &ControllerProfile::servo_compliance_matrix_s2,
                     "symmetric 6x6 (s^2) for the curvature part (its slow part with a coupling window); None: per-joint")
      .def_readwrite("servo_coupling_window_s", &ControllerProfile::servo_coupling_window_s)
      .def_readwrite("servo_arc_compliance_s2", &ControllerProfile::servo_arc_compliance_s2)
      .def_readwrite("servo_tangential_speed_softening", &ControllerProfile::servo_tangential_speed_softening)
      .def_readwrite("servo_tangential_softening_exponent", &ControllerProfile::servo_tangential_softening_exponent)
      .def_readwrite("servo_arc_speed_exponent", &ControllerProfile::servo_arc_speed_exponent)
      .def_readwrite("servo_arc_binormal_compliance_s2", &ControllerProfile::servo_arc_binormal_compliance_s2)
      .def_readwrite("servo_curvature_smoothing_s", &ControllerProfile::servo_curvature_smoothing_s)
      .def_readwrite("servo_along_path_lead_share", &ControllerProfile::servo_along_path_lead_share)
      .def_readwrite("servo_tangential_softening_window_s", &ControllerProfile::servo_tangential_softening_window_s)
      .def_readwrite("servo_swing_inertia_radius_mm", &ControllerProfile::servo_swing_inertia_radius_mm)
      .def_readwrite("servo_arm_compliance", &ControllerProfile::servo_arm_compliance,
                     "the arm's configuration-dependent compliance (ArmCompliance) or None")
      .def_readwrite("servo_delay_s", &ControllerProfile::servo_delay_s)
      .def_readwrite("servo_natural_frequency_rad_s", &ControllerProfile::servo_natural_frequency_rad_s)
      .def_readwrite("servo_damping", &ControllerProfile::servo_damping)
      .def_readwrite("fitted_note", &ControllerProfile::fitted_note);

  py::class_<EmulationWarning>(m, "EmulationWarning", "A non-fatal problem of an emulation, naming the primitive")
      .def_readonly("primitive", &EmulationWarning::primitive)
      .def_readonly("code", &EmulationWarning::code)
      .def_readonly("message", &EmulationWarning::message)
      .def("__repr__", [](const EmulationWarning& w) { return "<EmulationWarning " + w.code + ": " + w.message + ">"; });

  py::class_<EmulationResult>(m, "EmulationResult", "Emulated controller log (t s, q rad, TCP mm)")
      .def_readonly("sample_period_s", &EmulationResult::sample_period_s)
      .def_property_readonly("t", [](const EmulationResult& r) { return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(r.t.data(), r.t.size())); })
      .def_readonly("q", &EmulationResult::q)
      .def_readonly("q_reference", &EmulationResult::q_reference)
      .def_property_readonly("primitive", [](const EmulationResult& r) {
        return Eigen::VectorXi(Eigen::Map<const Eigen::VectorXi>(r.primitive.data(), r.primitive.size()));
      })
      .def_readonly("tcp_position", &EmulationResult::tcp_position)
      .def_property_readonly("tcp_rotation", [](const EmulationResult& r) {
        py::array_t<double> out({static_cast<py::ssize_t>(r.tcp_rotation.rows()), py::ssize_t(3), py::ssize_t(3)});
        std::copy(r.tcp_rotation.data(), r.tcp_rotation.data() + r.tcp_rotation.size(), out.mutable_data());
        return out;
      })
      .def_property_readonly("tcp_speed_mm_s", [](const EmulationResult& r) {
        return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(r.tcp_speed_mm_s.data(), r.tcp_speed_mm_s.size()));
      })
      .def_readonly("warnings", &EmulationResult::warnings)
      .def_readonly("path_length_mm", &EmulationResult::path_length_mm)
      .def_readonly("reference_duration_s", &EmulationResult::reference_duration_s)
      .def_readonly("cycle_time_s", &EmulationResult::cycle_time_s);

  py::class_<Controller>(m, "Controller",
                         "Controller emulator: the joint trajectory a vendor controller produces for a program")
      .def(py::init<const RobotModel&, const std::string&>(), py::arg("robot"), py::arg("tool") = "tool0")
      .def(py::init([](const RobotModel& r, const Eigen::Matrix4d& flange_T_tcp, std::optional<ControllerProfile> profile) {
             return Controller(r, to_pose(flange_T_tcp, "Controller flange_T_tcp"),
                               profile ? *profile : ControllerProfile::for_robot(r));
           }),
           py::arg("robot"), py::arg("flange_T_tcp"), py::arg("profile") = py::none())
      .def_property_readonly("profile", &Controller::profile)
      .def_property_readonly("flange_T_tcp", [](const Controller& c) { return to_matrix(c.flange_T_tcp()); })
      .def("run",
           [](const Controller& c, const Program& p, std::optional<Vector6d> start, bool tcp, bool dynamics,
              bool closed_form_ik) {
             EmulationOptions o;
             o.start_joints = start;
             o.tcp = tcp;
             o.dynamics = dynamics;
             o.closed_form_ik = closed_form_ik;
             py::gil_scoped_release release;
             return c.run(p, o);
           },
           py::arg("program"), py::arg("start_joints") = py::none(), py::arg("tcp") = false, py::arg("dynamics") = true,
           py::arg("closed_form_ik") = true,
           "Emulates a program from start_joints (default: the program's); tcp=True fills the TCP pose/speed; "
           "closed_form_ik=False tracks the path by Newton iterations only");
  m.def("program_tool", [](const RobotModel& r, const Program& p) { return to_matrix(curvetrack::controller::program_tool(r, p)); },
        py::arg("robot"), py::arg("program"), "flange_T_tcp (4x4) a program runs with");
}

}  // namespace curvetrack::py_bindings
