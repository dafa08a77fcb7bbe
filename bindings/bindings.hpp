// Shared declarations of the pybind11 module: one init function per concept.
#pragma once

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "curvetrack/types.hpp"

namespace curvetrack::py_bindings {

namespace py = pybind11;

/// 4x4 homogeneous matrix <-> Pose (mm).
Eigen::Matrix4d to_matrix(const Pose& p);
Pose to_pose(const Eigen::Matrix4d& m, const char* what);
/// Checks a numpy array's shape, raising InvalidInputError naming the argument.
void check_columns(const py::array& a, int cols, const char* what);

void init_errors(py::module_& m);
void init_robot(py::module_& m);
void init_kinematics(py::module_& m);
void init_curve(py::module_& m);
void init_program(py::module_& m);
void init_metrics(py::module_& m);
void init_controller(py::module_& m);
void init_redundancy(py::module_& m);
void init_fitting(py::module_& m);
void init_adjustment(py::module_& m);

}  // namespace curvetrack::py_bindings
