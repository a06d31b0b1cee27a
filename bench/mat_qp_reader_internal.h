#pragma once

// A small private reader of the benchmark .mat files (../shared/data/README.md) for the
// active_set measurement harness; the official reader lives with `ampc qp-bench`.

#include <matio.h>

#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/SparseCore>

#include "ampc/solvers/qp_problem.h"

namespace ampc::bench {

namespace detail {

struct MatCloser {
  mat_t* mat;
  ~MatCloser() {
    if (mat != nullptr) Mat_Close(mat);
  }
};

struct VarFree {
  matvar_t* var;
  ~VarFree() {
    if (var != nullptr) Mat_VarFree(var);
  }
};

inline matvar_t* ReadVar(mat_t* mat, const char* name, const std::string& path) {
  matvar_t* v = Mat_VarRead(mat, name);
  if (v == nullptr) throw std::runtime_error(path + ": no field " + name);
  return v;
}

inline Eigen::VectorXd DenseVector(matvar_t* v, const std::string& what) {
  if (v->class_type != MAT_C_DOUBLE || v->isComplex) {
    throw std::runtime_error(what + " is not a real double array");
  }
  size_t count = 1;
  for (int k = 0; k < v->rank; ++k) count *= v->dims[k];
  const double* data = static_cast<const double*>(v->data);
  Eigen::VectorXd out(static_cast<Eigen::Index>(count));
  for (size_t k = 0; k < count; ++k) out(static_cast<Eigen::Index>(k)) = data[k];
  return out;
}

inline SparseMatrixd Matrix(matvar_t* v, const std::string& what) {
  const auto rows = static_cast<Eigen::Index>(v->dims[0]);
  const auto cols = static_cast<Eigen::Index>(v->rank > 1 ? v->dims[1] : 1);
  if (v->class_type == MAT_C_SPARSE) {
    const auto* s = static_cast<const mat_sparse_t*>(v->data);
    const double* data = static_cast<const double*>(s->data);
    std::vector<Eigen::Triplet<double>> t;
    for (Eigen::Index j = 0; j < cols && j + 1 < static_cast<Eigen::Index>(s->njc); ++j) {
      for (auto k = s->jc[j]; k < s->jc[j + 1]; ++k) {
        t.emplace_back(static_cast<int>(s->ir[k]), static_cast<int>(j), data[k]);
      }
    }
    SparseMatrixd m(rows, cols);
    m.setFromTriplets(t.begin(), t.end());
    m.makeCompressed();
    return m;
  }
  const Eigen::VectorXd d = DenseVector(v, what);
  Eigen::MatrixXd dense = Eigen::Map<const Eigen::MatrixXd>(d.data(), rows, cols);
  SparseMatrixd m = dense.sparseView(0.0, 0.0);
  m.makeCompressed();
  return m;
}

}  // namespace detail

/// Reads P, q, r, A, l, u of one benchmark file (sparse storage), or throws
/// std::runtime_error.
inline QpProblem ReadMatQp(const std::string& path, const std::string& name) {
  detail::MatCloser file{Mat_Open(path.c_str(), MAT_ACC_RDONLY)};
  if (file.mat == nullptr) throw std::runtime_error("cannot open " + path);
  QpProblem p;
  p.name = name;
  detail::VarFree vp{detail::ReadVar(file.mat, "P", path)};
  detail::VarFree vq{detail::ReadVar(file.mat, "q", path)};
  detail::VarFree vr{detail::ReadVar(file.mat, "r", path)};
  detail::VarFree va{detail::ReadVar(file.mat, "A", path)};
  detail::VarFree vl{detail::ReadVar(file.mat, "l", path)};
  detail::VarFree vu{detail::ReadVar(file.mat, "u", path)};
  p.P = detail::Matrix(vp.var, path + ":P");
  p.q = detail::DenseVector(vq.var, path + ":q");
  p.r = detail::DenseVector(vr.var, path + ":r")(0);
  p.A = detail::Matrix(va.var, path + ":A");
  p.l = detail::DenseVector(vl.var, path + ":l");
  p.u = detail::DenseVector(vu.var, path + ":u");
  return p;
}

}  // namespace ampc::bench
