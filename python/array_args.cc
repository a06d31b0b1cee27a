// The checks of array arguments shared by the bindings (bindings_internal.h): type,
// shape and finiteness, each refusal naming the argument.

#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <string>

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>

#include "ampc/studies/sweeps/job_runner.h"
#include "bindings_internal.h"

namespace ampc::python {
namespace {

using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using Float64Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

std::string ShapeText(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) {
    if (i > 0) s += ", ";
    s += std::to_string(a.shape(i));
  }
  return s + (a.ndim() == 1 ? ",)" : ")");
}

std::string SizeText(Eigen::Index n) {
  return n == kAnySize ? std::string("any") : std::to_string(n);
}

std::string NumberText(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// Refuses a dtype that is not real numbers: complex, object, text, bytes, bool, dates.
void CheckKind(const py::dtype& dtype, const std::string& name) {
  const char kind = dtype.kind();
  if (kind == 'f' || kind == 'i' || kind == 'u') return;
  const std::string type = py::str(dtype.attr("name")).cast<std::string>();
  if (kind == 'c') {
    throw py::type_error(name + ": complex numbers (" + type +
                         "), expected real numbers (float64)");
  }
  throw py::type_error(name + ": an array of " + type +
                       ", expected real numbers (float64)");
}

// `value` as a numpy array of real numbers (not yet float64), or a TypeError/ValueError.
py::array NumberArray(const py::handle& value, const std::string& name,
                      const char* expected) {
  if (value.is_none()) throw py::type_error(name + ": None, expected " + expected);
  if (py::isinstance<py::array>(value)) {
    py::array a = py::reinterpret_borrow<py::array>(value);
    CheckKind(a.dtype(), name);
    return a;
  }
  if (py::isinstance<py::str>(value) || py::isinstance<py::bytes>(value)) {
    throw py::type_error(name + ": text, expected " + expected);
  }
  if (ArgIsSparse(value)) {
    throw py::type_error(name + ": a scipy.sparse matrix, expected " + expected +
                         " (dense: .toarray())");
  }
  py::object a;
  try {
    a = py::module_::import("numpy").attr("asarray")(value);
  } catch (py::error_already_set& e) {
    throw py::value_error(name + ": not an array of numbers (" + std::string(e.what()) +
                          ")");
  }
  py::array array = py::reinterpret_borrow<py::array>(a);
  CheckKind(array.dtype(), name);
  return array;
}

Float64Array AsFloat64(const py::array& a) {
  Float64Array f = Float64Array::ensure(a);
  if (!f) throw py::error_already_set();
  return f;
}

// The first value refused by `values` among data[0 … n), or -1.
py::ssize_t FirstBad(const double* data, py::ssize_t n, Values values) {
  if (values == Values::kAny) return -1;
  for (py::ssize_t i = 0; i < n; ++i) {
    const double v = data[i];
    if (values == Values::kFinite ? !std::isfinite(v) : std::isnan(v)) return i;
  }
  return -1;
}

[[noreturn]] void NotFinite(const std::string& name, double v, const std::string& where,
                            Values values) {
  throw py::value_error(name + ": " + NumberText(v) + " at " + where +
                        (values == Values::kFinite
                             ? ", expected finite numbers"
                             : ", expected numbers or ±inf (no NaN)"));
}

}  // namespace

bool ArgIsSparse(const py::handle& value) {
  return !value.is_none() && !py::isinstance<py::array>(value) &&
         py::hasattr(value, "tocsc");
}

Eigen::MatrixXd ArgMatrix(const py::handle& value, const std::string& name,
                          Eigen::Index rows, Eigen::Index cols, Values values) {
  const py::array a = NumberArray(value, name, "a matrix (2-D array of numbers)");
  if (a.ndim() != 1 && a.ndim() != 2) {
    throw py::value_error(name + ": a " + std::to_string(a.ndim()) +
                          "-D array of shape " + ShapeText(a) +
                          ", expected a matrix (2-D)");
  }
  const Eigen::Index r = a.shape(0);
  const Eigen::Index c = a.ndim() == 2 ? a.shape(1) : 1;
  if ((rows != kAnySize && r != rows) || (cols != kAnySize && c != cols)) {
    throw py::value_error(name + ": shape " + ShapeText(a) + ", expected (" +
                          SizeText(rows) + ", " + SizeText(cols) + ")");
  }
  const Float64Array f = AsFloat64(a);
  const double* data = f.data();
  if (const py::ssize_t bad = FirstBad(data, f.size(), values); bad >= 0) {
    const std::string where = a.ndim() == 2 ? "[" + std::to_string(bad / c) + ", " +
                                                  std::to_string(bad % c) + "]"
                                            : "[" + std::to_string(bad) + "]";
    NotFinite(name, data[bad], where, values);
  }
  return Eigen::Map<const RowMajor>(data, r, c);
}

Eigen::VectorXd ArgVector(const py::handle& value, const std::string& name,
                          Eigen::Index size, Values values) {
  const py::array a = NumberArray(value, name, "a vector (1-D array of numbers)");
  const bool vector =
      a.ndim() == 1 || (a.ndim() == 2 && (a.shape(0) == 1 || a.shape(1) == 1));
  if (!vector) {
    throw py::value_error(name + ": a " + std::to_string(a.ndim()) +
                          "-D array of shape " + ShapeText(a) +
                          ", expected a vector (1-D)");
  }
  if (size != kAnySize && a.size() != size) {
    throw py::value_error(name + ": " + std::to_string(a.size()) + " entries, expected " +
                          std::to_string(size));
  }
  const Float64Array f = AsFloat64(a);
  const double* data = f.data();
  if (const py::ssize_t bad = FirstBad(data, f.size(), values); bad >= 0) {
    NotFinite(name, data[bad], "[" + std::to_string(bad) + "]", values);
  }
  return Eigen::Map<const Eigen::VectorXd>(data, f.size());
}

Eigen::SparseMatrix<double> ArgSparse(const py::handle& value, const std::string& name,
                                      Eigen::Index rows, Eigen::Index cols) {
  // The declared shape and type first: converting a huge empty matrix to CSC allocates
  // its column pointers (8 GB for 10⁹ columns).
  const py::tuple shape = value.attr("shape").cast<py::tuple>();
  if (shape.size() != 2)
    throw py::value_error(name + ": a sparse matrix that is not 2-D");
  const auto r = shape[0].cast<long long>(), c = shape[1].cast<long long>();
  const std::string text = "(" + std::to_string(r) + ", " + std::to_string(c) + ")";
  if ((rows != kAnySize && r != rows) || (cols != kAnySize && c != cols)) {
    throw py::value_error(name + ": shape " + text + ", expected (" + SizeText(rows) +
                          ", " + SizeText(cols) + ")");
  }
  constexpr long long kMaxIndex =
      std::numeric_limits<int>::max() - 1;  // Eigen's int index
  if (r > kMaxIndex || c > kMaxIndex) {
    throw py::value_error(name + ": shape " + text + " exceeds the sparse index range (" +
                          std::to_string(kMaxIndex) + ")");
  }
  CheckKind(py::dtype::from_args(value.attr("dtype")), name);
  const py::object csc = value.attr("tocsc")().attr("astype")("float64");
  const py::array data = csc.attr("data").cast<py::array>();
  const Float64Array f = AsFloat64(data);
  if (const py::ssize_t bad = FirstBad(f.data(), f.size(), Values::kFinite); bad >= 0) {
    NotFinite(name, f.data()[bad], "stored value " + std::to_string(bad),
              Values::kFinite);
  }
  return csc.cast<Eigen::SparseMatrix<double>>();
}

double ArgFinite(double value, const std::string& name) {
  if (!std::isfinite(value)) {
    throw py::value_error(name + ": " + NumberText(value) + ", expected a finite number");
  }
  return value;
}

int ArgThreads(long long threads) {
  // CheckThreadCount's range and words, for any Python int (beyond C's int too).
  if (threads < 1 || threads > kMaxThreads) {
    throw py::value_error("threads: is " + std::to_string(threads) + ": must be in 1.." +
                          std::to_string(kMaxThreads));
  }
  return static_cast<int>(threads);
}

}  // namespace ampc::python
