#pragma once

// Shared by the binding sources of the `ampc` Python module (not installed).

#include <string>

#include <pybind11/pybind11.h>
#include <Eigen/Dense>
#include <Eigen/SparseCore>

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

// --- Array arguments (array_args.cc) -------------------------------------------------
// Every array a binding takes goes through these: numpy arrays or anything
// numpy.asarray takes (lists), real numbers only (float, int), of the expected shape,
// finite. A wrong type (None, text, complex, object arrays) raises TypeError, a wrong
// shape or value ValueError; each message begins with the argument's name ("P: ...").

/// Which values an array argument may hold.
enum class Values {
  kFinite,  ///< Finite numbers only.
  kNoNan,   ///< Finite or ±inf (bounds: l, u); never NaN.
  kAny,     ///< Any number, NaN included (data whose NaN is an answer, not an error).
};

/// A shape not checked (any number of rows or columns).
inline constexpr Eigen::Index kAnySize = -1;

/// `value` as a matrix (2-D; a 1-D array is one column) of `rows` × `cols` (kAnySize:
/// any). @throws TypeError / ValueError naming `name`.
Eigen::MatrixXd ArgMatrix(const py::handle& value, const std::string& name,
                          Eigen::Index rows = kAnySize, Eigen::Index cols = kAnySize,
                          Values values = Values::kFinite);

/// `value` as a vector (1-D, or 2-D with one row or one column) of `size` entries
/// (kAnySize: any). @throws TypeError / ValueError naming `name`.
Eigen::VectorXd ArgVector(const py::handle& value, const std::string& name,
                          Eigen::Index size = kAnySize, Values values = Values::kFinite);

/// Whether `value` is a scipy.sparse matrix (it has tocsc()).
bool ArgIsSparse(const py::handle& value);

/// A scipy.sparse `value` as CSC of `rows` × `cols` (declared shape checked first, then
/// the stored values). @throws TypeError / ValueError naming `name`.
Eigen::SparseMatrix<double> ArgSparse(const py::handle& value, const std::string& name,
                                      Eigen::Index rows = kAnySize,
                                      Eigen::Index cols = kAnySize);

/// `value` itself when finite. @throws ValueError naming `name`.
double ArgFinite(double value, const std::string& name);

/// A thread count of a Python function (`threads`) in 1 … kMaxThreads, refused before
/// any work. @throws ValueError naming `threads`.
int ArgThreads(long long threads);

}  // namespace ampc::python
