// The `ampc` Python module: the toolkit's libraries driven from Python (pybind11).
// Eigen matrices cross as numpy arrays (read-only views of the C++ object where it
// owns them); the toolkit's InputError (bad input), std::invalid_argument and
// std::out_of_range become ValueError with their message.

#include <stdexcept>

#include <pybind11/pybind11.h>

#include "ampc/common/input_error.h"
#include "ampc/version.h"
#include "bindings_internal.h"

PYBIND11_MODULE(_ampc, m) {
  namespace py = pybind11;
  m.doc() = "ampc: adaptive MPC research toolkit (C++ core, pybind11 bindings)";
  m.attr("__version__") = AMPC_VERSION_STRING;

  // Registered first, so tried last: derived types before their bases.
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const ampc::InputError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const std::out_of_range& e) {
      // A value outside its domain (ρ off an LPV grid): bad input, not an index.
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });

  ampc::python::BindQp(m);
  ampc::python::BindCore(m);
  ampc::python::BindModels(m);
  ampc::python::BindStudies(m);
  ampc::python::BindSystems(m);  // after BindStudies: run_study's overload on a dict
  ampc::python::BindExport(m);
}
