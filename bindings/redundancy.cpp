// Bindings of the redundancy resolution (tool roll), path-speed limits and placement evaluation,
// in the submodule curvetrack._core.redundancy.  Thin: argument conversion and GIL release only.
#include <optional>
#include "bindings.hpp"

#include "curvetrack/error.hpp"
#include "curvetrack/poe_kinematics.hpp"
#include "curvetrack/redundancy/box_qp.hpp"
#include "curvetrack/redundancy/orientation_turn.hpp"
#include "curvetrack/redundancy/placement.hpp"
#include "curvetrack/redundancy/speed_limits.hpp"
#include "curvetrack/redundancy/tool_roll.hpp"

namespace curvetrack::py_bindings {
namespace {

using namespace curvetrack::redundancy;

Pose tool_frame(const RobotModel& robot, const py::object& tool) {
  if (py::isinstance<py::str>(tool)) return robot.tool(tool.cast<std::string>()).flange_T_tcp;
  return to_pose(tool.cast<Eigen::Matrix4d>(), "tool frame (flange_T_tcp)");
}

IkBranch branch_arg(const py::object& b) {
  if (py::isinstance<IkBranch>(b)) return b.cast<IkBranch>();
  const int i = b.cast<int>();
  if (i < 0 || i > 7) throw InvalidInputError("IK branch index must be 0..7, got " + std::to_string(i));
  return IkBranch{(i & 4) == 0, (i & 2) == 0, (i & 1) != 0};
}

std::optional<Eigen::VectorXd> bias_arg(const py::object& b) {
  if (b.is_none()) return std::nullopt;
  return b.cast<Eigen::VectorXd>();
}

}  // namespace

void init_redundancy(py::module_& parent) {
  py::module_ m = parent.def_submodule(
      "redundancy", "Tool-roll resolution, path-speed limits and placement evaluation (mm, rad, s)");

  m.def("solve_box_qp", [](const Matrix6d& H, const Vector6d& f, const Vector6d& lower, const Vector6d& upper) {
    const BoxQpResult r = solve_box_qp(H, f, lower, upper);
    return py::make_tuple(r.x, Eigen::Matrix<int, 6, 1>(r.active), r.converged);
  }, py::arg("H"), py::arg("f"), py::arg("lower"), py::arg("upper"),
     "Exact min 1/2 x'Hx + f'x s.t. lower <= x <= upper (6 variables): (x, active (-1/0/+1), converged)");

  py::class_<ToolRollOptions>(m, "ToolRollOptions", "Options of the tool-roll resolution")
      .def(py::init<>())
      .def_readwrite("position_tolerance_mm", &ToolRollOptions::position_tolerance_mm)
      .def_readwrite("normal_tolerance_rad", &ToolRollOptions::normal_tolerance_rad)
      .def_readwrite("joint_regularization", &ToolRollOptions::joint_regularization)
      .def_readwrite("normal_weight_mm", &ToolRollOptions::normal_weight_mm)
      .def_readwrite("joint_weights", &ToolRollOptions::joint_weights)
      .def_readwrite("roll_bias_rad_per_mm", &ToolRollOptions::roll_bias_rad_per_mm)
      .def_readwrite("max_iterations", &ToolRollOptions::max_iterations)
      .def_readwrite("max_backtracks", &ToolRollOptions::max_backtracks)
      .def_readwrite("limit_margin_rad", &ToolRollOptions::limit_margin_rad)
      .def_readwrite("max_joint_step_rad", &ToolRollOptions::max_joint_step_rad)
      .def_readwrite("singular_value_threshold", &ToolRollOptions::singular_value_threshold);

  py::class_<ToolRollResult>(m, "ToolRollResult", "Joint path, or the point and reason of a failure")
      .def_readonly("success", &ToolRollResult::success)
      .def_readonly("joints", &ToolRollResult::joints)
      .def_readonly("position_error_mm", &ToolRollResult::position_error_mm)
      .def_readonly("normal_error_rad", &ToolRollResult::normal_error_rad)
      .def_readonly("failed_point", &ToolRollResult::failed_point)
      .def_property_readonly("reason", [](const ToolRollResult& r) { return std::string(to_string(r.reason)); })
      .def_readonly("message", &ToolRollResult::message)
      .def_readonly("iterations", &ToolRollResult::iterations)
      .def_readonly("max_position_error_mm", &ToolRollResult::max_position_error_mm)
      .def_readonly("max_normal_error_rad", &ToolRollResult::max_normal_error_rad)
      .def_readonly("min_limit_distance_rad", &ToolRollResult::min_limit_distance_rad)
      .def("__repr__", [](const ToolRollResult& r) {
        return r.success ? "<ToolRollResult success, " + std::to_string(r.joints.rows()) + " points>"
                         : "<ToolRollResult failed: " + r.message + ">";
      });

  m.def("tool_pose_at", [](const Eigen::Vector3d& p, const Eigen::Vector3d& n, const Eigen::Vector3d& t, double roll) {
    return to_matrix(tool_pose_at(p, n, t, roll));
  }, py::arg("position"), py::arg("normal"), py::arg("tangent"), py::arg("roll"),
     "4x4 tool pose: z along the normal, x along the tangent rotated by roll about z");

  py::class_<ToolRollSolver>(m, "ToolRollSolver", "Tool-roll resolution for one robot and TCP (thread-safe)")
      .def(py::init([](const RobotModel& robot, const py::object& tool, const ToolRollOptions& o) {
             return ToolRollSolver(robot, tool_frame(robot, tool), o);
           }),
           py::arg("robot"), py::arg("tool") = py::str("tool0"), py::arg("options") = ToolRollOptions())
      .def_property_readonly("options", &ToolRollSolver::options)
      .def("solve", [](const ToolRollSolver& s, const Points3& P, const Points3& N, const Vector6d& q0,
                       const py::object& roll_bias) {
        const std::optional<Eigen::VectorXd> bias = bias_arg(roll_bias);
        py::gil_scoped_release release;
        return s.solve(P, N, q0, bias ? &*bias : nullptr);
      }, py::arg("positions"), py::arg("normals"), py::arg("q0"), py::arg("roll_bias") = py::none(),
         "Track positions/normals (N x 3, base frame) starting from joints q0 (roll_bias: rad/mm knots, "
         "default the options')")
      .def("initial_joints", [](const ToolRollSolver& s, const Points3& P, const Points3& N, double roll,
                                const py::object& branch) {
        return s.initial_joints(P, N, roll, branch_arg(branch));
      }, py::arg("positions"), py::arg("normals"), py::arg("roll"), py::arg("branch"))
      .def("resolve", [](const ToolRollSolver& s, const Points3& P, const Points3& N, double roll,
                         const py::object& branch, const py::object& roll_bias) {
        const IkBranch b = branch_arg(branch);
        const std::optional<Eigen::VectorXd> bias = bias_arg(roll_bias);
        py::gil_scoped_release release;
        return s.resolve(P, N, roll, b, bias ? &*bias : nullptr);
      }, py::arg("positions"), py::arg("normals"), py::arg("roll"), py::arg("branch"), py::arg("roll_bias") = py::none(),
         "IK at the first point (roll, branch) then tracking (roll_bias: rad/mm knots, default the options')");

  py::class_<SpeedLimitProfile>(m, "SpeedLimitProfile", "Path-speed limits along a joint path (mm/s)")
      .def_readonly("s_mm", &SpeedLimitProfile::s_mm)
      .def_readonly("velocity_limit_mm_s", &SpeedLimitProfile::velocity_limit_mm_s)
      .def_readonly("max_velocity_curve_mm_s", &SpeedLimitProfile::max_velocity_curve_mm_s)
      .def_readonly("controllable_mm_s", &SpeedLimitProfile::controllable_mm_s)
      .def_readonly("speed_limit_mm_s", &SpeedLimitProfile::speed_limit_mm_s)
      .def_readonly("min_speed_limit_mm_s", &SpeedLimitProfile::min_speed_limit_mm_s)
      .def_readonly("min_index", &SpeedLimitProfile::min_index)
      .def_readonly("uniform_speed_mm_s", &SpeedLimitProfile::uniform_speed_mm_s)
      .def_readonly("uniform_index", &SpeedLimitProfile::uniform_index)
      .def_readonly("uniform_joint", &SpeedLimitProfile::uniform_joint)
      .def_readonly("uniform_by_acceleration", &SpeedLimitProfile::uniform_by_acceleration)
      .def_readonly("orientation_turn_limit_mm_s", &SpeedLimitProfile::orientation_turn_limit_mm_s);

  py::class_<OrientationTurnBudget>(m, "OrientationTurnBudget",
                                    "The controller's orientation turn budget for moves of one length (inactive by default)")
      .def(py::init([](double a, double b, double L, double w) {
             OrientationTurnBudget o{a, b, L, w};
             o.validate();
             return o;
           }),
           py::arg("rate_deg_s") = 0.0, py::arg("rate_per_mm_deg_s") = 0.0, py::arg("segment_length_mm") = 0.0,
           py::arg("window_mm") = 0.0)
      .def_readwrite("rate_deg_s", &OrientationTurnBudget::rate_deg_s)
      .def_readwrite("rate_per_mm_deg_s", &OrientationTurnBudget::rate_per_mm_deg_s)
      .def_readwrite("segment_length_mm", &OrientationTurnBudget::segment_length_mm)
      .def_readwrite("window_mm", &OrientationTurnBudget::window_mm)
      .def_property_readonly("active", &OrientationTurnBudget::active)
      .def("validate", &OrientationTurnBudget::validate)
      .def("__repr__", [](const OrientationTurnBudget& o) {
        return "OrientationTurnBudget(rate_deg_s=" + std::to_string(o.rate_deg_s) + ", rate_per_mm_deg_s=" +
               std::to_string(o.rate_per_mm_deg_s) + ", segment_length_mm=" + std::to_string(o.segment_length_mm) +
               ", window_mm=" + std::to_string(o.window_mm) + ")";
      });
  m.def("orientation_turn_speed_limits", [](const RobotModel& robot, const JointArray& Q, const Eigen::VectorXd& s,
                                            const OrientationTurnBudget& budget) {
    const PoeKinematics kin(robot, Pose::Identity());
    py::gil_scoped_release release;
    return orientation_turn_speed_limits(kin, Q, s, budget);
  }, py::arg("robot"), py::arg("joints"), py::arg("s"), py::arg("budget"),
     "Per point (mm/s): the speed at which moves of budget.segment_length_mm turn the tool within the budget");
  m.def("cap_speed_limits", [](SpeedLimitProfile profile, const Eigen::VectorXd& cap) {
    cap_speed_limits(profile, cap);
    return profile;
  }, py::arg("profile"), py::arg("cap"), "A copy of `profile` with its speed limit lowered to `cap` (mm/s per point)");

  m.def("arc_length", [](const Points3& P) { return arc_length(P); }, py::arg("positions"));
  m.def("path_derivatives", [](const JointArray& Q, const Eigen::VectorXd& s) {
    JointArray d, dd;
    path_derivatives(Q, s, d, dd);
    return py::make_tuple(d, dd);
  }, py::arg("joints"), py::arg("s"), "(dq/ds, d2q/ds2) by 3-point differences");
  m.def("path_speed_limits", [](const RobotModel& robot, const JointArray& Q, const Eigen::VectorXd& s,
                                std::optional<JointArray> dQ, std::optional<JointArray> ddQ) {
    if (dQ.has_value() != ddQ.has_value())
      throw InvalidInputError("path_speed_limits: give both dq_ds and d2q_ds2, or neither");
    py::gil_scoped_release release;
    if (dQ) return path_speed_limits(robot, Q, *dQ, *ddQ, s);
    return path_speed_limits(robot, Q, s);
  }, py::arg("robot"), py::arg("joints"), py::arg("s"), py::arg("dq_ds") = std::nullopt,
     py::arg("d2q_ds2") = std::nullopt);

  py::class_<PlacementOptions>(m, "PlacementOptions")
      .def(py::init<>())
      .def_readwrite("tool_roll", &PlacementOptions::tool_roll)
      .def_readwrite("limit_margin_rad", &PlacementOptions::limit_margin_rad)
      .def_readwrite("wrist_margin_rad", &PlacementOptions::wrist_margin_rad)
      .def_readwrite("floor_z_mm", &PlacementOptions::floor_z_mm)
      .def_readwrite("roll_bias_knots", &PlacementOptions::roll_bias_knots)
      .def_readwrite("roll_bias_bound_rad_per_mm", &PlacementOptions::roll_bias_bound_rad_per_mm)
      .def_readwrite("orientation_turn", &PlacementOptions::orientation_turn);

  py::class_<SearchBox>(m, "SearchBox", "Bounds of [rx, ry, rz, tx, ty, tz, theta, roll bias knots...]")
      .def(py::init([](const Eigen::VectorXd& lo, const Eigen::VectorXd& hi) {
             if (lo.size() != hi.size() || lo.size() < 7)
               throw InvalidInputError("SearchBox: lower and upper must have the same size, at least 7, got " +
                                       std::to_string(lo.size()) + " and " + std::to_string(hi.size()));
             return SearchBox{lo, hi};
           }),
           py::arg("lower"), py::arg("upper"))
      .def_readwrite("lower", &SearchBox::lower)
      .def_readwrite("upper", &SearchBox::upper);

  py::class_<CandidateResult>(m, "CandidateResult")
      .def_readonly("objective", &CandidateResult::objective)
      .def_readonly("feasible", &CandidateResult::feasible)
      .def_readonly("min_speed_mm_s", &CandidateResult::min_speed_mm_s)
      .def_readonly("uniform_speed_mm_s", &CandidateResult::uniform_speed_mm_s)
      .def_readonly("failed_point", &CandidateResult::failed_point)
      .def_property_readonly("reason", [](const CandidateResult& r) { return std::string(to_string(r.reason)); })
      .def_readonly("limit_distance_rad", &CandidateResult::limit_distance_rad)
      .def_readonly("wrist_angle_rad", &CandidateResult::wrist_angle_rad)
      .def_readonly("message", &CandidateResult::message);

  py::class_<CandidateDetail>(m, "CandidateDetail")
      .def_readonly("result", &CandidateDetail::result)
      .def_property_readonly("part_pose", [](const CandidateDetail& d) { return to_matrix(d.part_pose); })
      .def_readonly("positions", &CandidateDetail::positions)
      .def_readonly("normals", &CandidateDetail::normals)
      .def_readonly("tool_roll", &CandidateDetail::tool_roll)
      .def_readonly("speed", &CandidateDetail::speed);

  py::class_<RefineResult>(m, "RefineResult")
      .def_readonly("x", &RefineResult::x)
      .def_readonly("objective", &RefineResult::objective)
      .def_readonly("evaluations", &RefineResult::evaluations)
      .def_readonly("stop_reason", &RefineResult::stop_reason);

  py::class_<PlacementProblem>(m, "PlacementProblem",
                               "Candidate evaluation of curve placements [rx, ry, rz, tx, ty, tz, theta] + IK branch")
      .def(py::init([](const RobotModel& robot, const py::object& tool, const Points3& P, const Points3& N,
                       const PlacementOptions& o) { return PlacementProblem(robot, tool_frame(robot, tool), P, N, o); }),
           py::arg("robot"), py::arg("tool"), py::arg("positions"), py::arg("normals"),
           py::arg("options") = PlacementOptions())
      .def_property_readonly("options", &PlacementProblem::options)
      .def_property_readonly("centroid", &PlacementProblem::centroid)
      .def_property_readonly("size", &PlacementProblem::size)
      .def_property_readonly("decision_size", &PlacementProblem::decision_size)
      .def_property_readonly("solver", &PlacementProblem::solver, py::return_value_policy::reference_internal)
      .def("search_box", &PlacementProblem::search_box)
      .def("part_pose", [](const PlacementProblem& p, const Eigen::VectorXd& x) {
        return to_matrix(p.part_pose(x));
      }, py::arg("x"))
      .def("decision_of", [](const PlacementProblem& p, const Eigen::Matrix4d& pose, double theta) {
        return p.decision_of(to_pose(pose, "decision_of: part pose"), theta);
      }, py::arg("part_pose"), py::arg("theta"))
      .def("evaluate", [](const PlacementProblem& p, const Eigen::VectorXd& x, const py::object& b) {
        const IkBranch br = branch_arg(b);
        py::gil_scoped_release release;
        return p.evaluate(x, br);
      }, py::arg("x"), py::arg("branch"))
      .def("evaluate_detail", [](const PlacementProblem& p, const Eigen::VectorXd& x, const py::object& b) {
        const IkBranch br = branch_arg(b);
        py::gil_scoped_release release;
        return p.evaluate_detail(x, br);
      }, py::arg("x"), py::arg("branch"))
      .def("evaluate_population", [](const PlacementProblem& p, const DecisionArray& X, const std::vector<int>& branches,
                                     int threads) {
        std::vector<CandidateResult> r;
        {
          py::gil_scoped_release release;
          r = p.evaluate_population(X, branches, threads);
        }
        const py::ssize_t m = static_cast<py::ssize_t>(r.size());
        py::array_t<double> obj(m), vmin(m), vuni(m);
        py::array_t<bool> feas(m);
        for (py::ssize_t i = 0; i < m; ++i) {
          obj.mutable_at(i) = r[i].objective;
          vmin.mutable_at(i) = r[i].min_speed_mm_s;
          vuni.mutable_at(i) = r[i].uniform_speed_mm_s;
          feas.mutable_at(i) = r[i].feasible;
        }
        py::dict d;
        d["objective"] = obj;
        d["min_speed_mm_s"] = vmin;
        d["uniform_speed_mm_s"] = vuni;
        d["feasible"] = feas;
        return d;
      }, py::arg("X"), py::arg("branches"), py::arg("threads") = 0,
         "Evaluate M candidates (M x decision_size, branch index per row) in parallel threads, GIL released: "
         "dict of arrays")
      .def("refine", [](const PlacementProblem& p, const Eigen::VectorXd& x0, const py::object& b, const SearchBox& box,
                        int max_evaluations, const std::string& algorithm, const Eigen::VectorXd& step) {
        const IkBranch br = branch_arg(b);
        py::gil_scoped_release release;
        return p.refine(x0, br, box, max_evaluations, algorithm, step);
      }, py::arg("x0"), py::arg("branch"), py::arg("box"), py::arg("max_evaluations") = 300,
         py::arg("algorithm") = "bobyqa", py::arg("initial_step"),
         "NLopt local refinement with the branch fixed; returns the best point seen");
}

}  // namespace curvetrack::py_bindings
