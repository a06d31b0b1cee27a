#pragma once

/// @file
/// A small private reader of the benchmark .mat files (../shared/data/README.md) for the
/// admm measurements; the project's official reader lives elsewhere.

#include <cmath>
#include <stdexcept>
#include <string>

#include <matio.h>

#include "ampc/solvers/qp_problem.h"

namespace ampc::bench {

/// Reads fields P, q, r, A, l, u of a Maros–Meszaros-layout file (±1e20 = no bound).
/// @throws std::runtime_error when the file or a field cannot be read.
inline QpProblem ReadMatQp(const std::string& path) {
  mat_t* mat = Mat_Open(path.c_str(), MAT_ACC_RDONLY);
  if (mat == nullptr) throw std::runtime_error("cannot open " + path);
  const auto var = [&](const char* name) {
    matvar_t* v = Mat_VarRead(mat, name);
    if (v == nullptr) {
      Mat_Close(mat);
      throw std::runtime_error(path + ": no field " + name);
    }
    return v;
  };
  const auto sparse = [&](const char* name) {
    matvar_t* v = var(name);
    const int rows = static_cast<int>(v->dims[0]);
    const int cols = static_cast<int>(v->dims[1]);
    SparseMatrixd s(rows, cols);
    if (v->class_type == MAT_C_SPARSE) {
      const auto* sp = static_cast<const mat_sparse_t*>(v->data);
      const auto* data = static_cast<const double*>(sp->data);
      s.resizeNonZeros(static_cast<int>(sp->jc[cols]));
      for (int j = 0; j <= cols; ++j) s.outerIndexPtr()[j] = static_cast<int>(sp->jc[j]);
      for (int k = 0; k < static_cast<int>(sp->jc[cols]); ++k) {
        s.innerIndexPtr()[k] = static_cast<int>(sp->ir[k]);
        s.valuePtr()[k] = data[k];
      }
    } else {
      const auto* data = static_cast<const double*>(v->data);
      Eigen::Map<const Eigen::MatrixXd> d(data, rows, cols);
      s = d.sparseView(0.0, 0.0);
    }
    Mat_VarFree(v);
    s.makeCompressed();
    return s;
  };
  const auto vector = [&](const char* name) {
    matvar_t* v = var(name);
    const int size = static_cast<int>(v->dims[0] * v->dims[1]);
    Eigen::VectorXd out(size);
    if (size > 0) {
      out = Eigen::Map<const Eigen::VectorXd>(static_cast<const double*>(v->data), size);
    }
    Mat_VarFree(v);
    return out;
  };
  QpProblem p;
  p.name = path;
  p.P = QpMatrix(sparse("P"));
  p.q = vector("q");
  const Eigen::VectorXd r = vector("r");
  p.r = r.size() > 0 ? r(0) : 0.0;
  p.A = QpMatrix(sparse("A"));
  p.l = vector("l");
  p.u = vector("u");
  Mat_Close(mat);
  for (int i = 0; i < p.m(); ++i) {
    if (p.l(i) <= -kQpInfinity) p.l(i) = -std::numeric_limits<double>::infinity();
    if (p.u(i) >= kQpInfinity) p.u(i) = std::numeric_limits<double>::infinity();
  }
  return p;
}

}  // namespace ampc::bench
