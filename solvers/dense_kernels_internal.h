#pragma once

// Small dense kernels for the ipm backend's Riccati engine: Cholesky factors, triangular
// solves with one right-hand side and a Gram update, on column-major blocks of 1–40
// rows, where Eigen's blocked paths (LLT, the triangular solves of dynamic-size blocks)
// cost more in set-up than in arithmetic. (Its rank updates and triangular solves with
// many right-hand sides stay faster at these sizes: the engine uses those.) Each kernel
// works column by column on contiguous memory: the inner loops are axpys the compiler
// vectorizes, the dot products are Eigen's (vectorized reductions).
//
// A block is a pointer to its element (0, 0) and its leading dimension ld: element
// (i, j) at a[i + j * ld]. Only the lower triangle of a symmetric or triangular block is
// read or written. Zero multipliers are skipped (the blocks are often sparse: unit
// vectors), which changes no finite result.

#include <cmath>

#include <Eigen/Core>

namespace ampc::internal {

// The dot product of x and y (n entries each).
inline double Dot(const double* x, const double* y, int n) {
  if (n <= 0) return 0.0;
  return Eigen::Map<const Eigen::VectorXd>(x, n).dot(
      Eigen::Map<const Eigen::VectorXd>(y, n));
}

// y += f x (n entries; x and y do not overlap, so the loop needs no alias check).
inline void Axpy(double f, const double* __restrict x, int n, double* __restrict y) {
  for (int i = 0; i < n; ++i) y[i] += f * x[i];
}

// The lower triangle of the n × n block a ← its Cholesky factor L (a = L Lᵀ),
// left-looking by columns. @return false at the first pivot that is not positive (a NaN
// included); the block is then partly overwritten.
inline bool CholeskyLower(double* a, int ld, int n) {
  for (int j = 0; j < n; ++j) {
    double* cj = a + j + j * ld;  // a(j:n, j)
    const int len = n - j;
    for (int k = 0; k < j; ++k) {
      const double f = a[j + k * ld];
      if (f != 0.0) Axpy(-f, a + j + k * ld, len, cj);
    }
    const double pivot = cj[0];
    if (!(pivot > 0.0)) return false;
    const double root = std::sqrt(pivot);
    cj[0] = root;
    const double inv = 1.0 / root;
    for (int i = 1; i < len; ++i) cj[i] *= inv;
  }
  return true;
}

// b ← L⁻¹ b for the lower triangular n × n block l (forward substitution, by columns).
inline void LowerSolve(const double* l, int ld, int n, double* b) {
  for (int j = 0; j < n; ++j) {
    const double xj = b[j] / l[j + j * ld];
    b[j] = xj;
    if (xj != 0.0) Axpy(-xj, l + j + 1 + j * ld, n - j - 1, b + j + 1);
  }
}

// b ← L⁻ᵀ b for the lower triangular n × n block l (back substitution, by dot products).
inline void LowerTransposeSolve(const double* l, int ld, int n, double* b) {
  for (int j = n - 1; j >= 0; --j) {
    const double* c = l + j + j * ld;
    b[j] = (b[j] - Dot(c + 1, b + j + 1, n - j - 1)) / c[0];
  }
}

// x ← L x for the lower triangular n × n block l, in place: column j from the last, so
// that x_j is still the input when column j reads it.
inline void LowerMultiply(const double* l, int ld, int n, double* x) {
  for (int j = n - 1; j >= 0; --j) {
    const double xj = x[j];
    if (xj != 0.0) Axpy(xj, l + j + 1 + j * ld, n - j - 1, x + j + 1);
    x[j] = l[j + j * ld] * xj;
  }
}

// x ← Lᵀ x for the lower triangular n × n block l, in place: row j of Lᵀ from the
// first, which reads x_j … x_{n−1} only.
inline void LowerTransposeMultiply(const double* l, int ld, int n, double* x) {
  for (int j = 0; j < n; ++j) {
    const double* c = l + j + j * ld;
    x[j] = c[0] * x[j] + Dot(c + 1, x + j + 1, n - j - 1);
  }
}

// b ← (L Lᵀ)⁻¹ b for the Cholesky factor L in the lower triangle of the n × n block l.
inline void CholeskySolve(const double* l, int ld, int n, double* b) {
  LowerSolve(l, ld, n, b);
  LowerTransposeSolve(l, ld, n, b);
}

// The lower triangle of the n × n block h −= Wᵀ W for the k × n block w (ld ldw): entry
// (a, b) less the dot product of w's columns a and b (scalar: k, the inputs of a stage,
// is small).
inline void SubtractGramLower(double* h, int ld, int n, const double* w, int ldw, int k) {
  for (int b = 0; b < n; ++b) {
    const double* wb = w + b * ldw;
    for (int a = b; a < n; ++a) {
      const double* wa = w + a * ldw;
      double s = 0.0;
      for (int t = 0; t < k; ++t) s += wa[t] * wb[t];
      h[a + b * ld] -= s;
    }
  }
}

}  // namespace ampc::internal
