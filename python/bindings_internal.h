#pragma once

// Shared by the binding sources of the `ampc` Python module (not installed).

#include <pybind11/pybind11.h>

namespace ampc::python {

namespace py = pybind11;

void BindQp(py::module_& m);       // solvers/: QP problem, settings, backends
void BindCore(py::module_& m);     // core/: state space, LPV models, MPC
void BindModels(py::module_& m);   // models/: plant parameters, simulation, linearization
void BindStudies(py::module_& m);  // studies/, identification/: controllers, studies
void BindSystems(
    py::module_& m);  // any plant: the plant table, Python plants, controllers
void BindExport(py::module_& m);  // studies/export/: ampc.export (bind_export.cc)

// Long C++ work runs without the GIL, so that Python threads can run it in parallel.
using ReleaseGil = py::call_guard<py::gil_scoped_release>;

}  // namespace ampc::python
