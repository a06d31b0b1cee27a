#pragma once

// Small dense kernels for the ipm backend's Riccati engine, on column-major blocks of
// 1–40 rows, where Eigen's blocked paths for dynamic-size blocks (LLT, its rank updates,
// triangular solves and products) cost more in set-up and packing than in arithmetic:
// - Cholesky factors and the triangular solves and products with one vector, column by
//   column on contiguous memory (axpys the compiler vectorizes, Eigen's dot products);
// - register-blocked products, which keep four rows of the result in two SSE2 vectors:
//   the rank update of a stage, the product with a lower triangular block, a
//   matrix-vector product and column dot products.
//
// A block is a pointer to its element (0, 0) and its leading dimension ld: element
// (i, j) at a[i + j * ld]. Only the lower triangle of a symmetric or triangular block is
// read or written. The column-by-column kernels skip zero multipliers (the blocks are
// often sparse: unit vectors), which changes no finite result.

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

// Register blocks of four rows as two GCC/Clang vectors of two doubles (SSE2 registers,
// the baseline of x86-64 and what an AArch64 NEON register holds): a vector of four
// would be split by a baseline build into halves kept on the stack.
typedef double Double2 __attribute__((vector_size(16)));

struct Rows4 {
  Double2 lo, hi;
};

inline Rows4 Load4(const double* p) {
  Rows4 r;
  __builtin_memcpy(&r.lo, p, sizeof(Double2));
  __builtin_memcpy(&r.hi, p + 2, sizeof(Double2));
  return r;
}

inline void Store4(const Rows4& r, double* p) {
  __builtin_memcpy(p, &r.lo, sizeof(Double2));
  __builtin_memcpy(p + 2, &r.hi, sizeof(Double2));
}

inline Double2 Load2(const double* p) {
  Double2 v;
  __builtin_memcpy(&v, p, sizeof(v));
  return v;
}

inline Rows4 Zero4() { return {Double2{0.0, 0.0}, Double2{0.0, 0.0}}; }

// c += x f.
inline void MulAdd4(const Rows4& x, double f, Rows4* c) {
  c->lo += x.lo * f;
  c->hi += x.hi * f;
}

// The lower triangle of the n × n block h += W Wᵀ for the n × k block w (ld ldw): 4 × 4
// blocks of h kept in registers over the k columns of w (the rank updates of a stage).
inline void AddGramLower(double* h, int ld, int n, const double* w, int ldw, int k) {
  int a = 0;
  for (; a + 4 <= n; a += 4) {  // Rows a … a + 3, columns b … b + 3 ≤ a + 3.
    for (int b = 0; b <= a; b += 4) {
      Rows4 c0 = Zero4(), c1 = Zero4(), c2 = Zero4(), c3 = Zero4();
      for (int t = 0; t < k; ++t) {
        const double* wt = w + t * ldw;
        const Rows4 x = Load4(wt + a);
        MulAdd4(x, wt[b], &c0);
        MulAdd4(x, wt[b + 1], &c1);
        MulAdd4(x, wt[b + 2], &c2);
        MulAdd4(x, wt[b + 3], &c3);
      }
      const Rows4* c[4] = {&c0, &c1, &c2, &c3};
      for (int j = 0; j < 4; ++j) {
        double* hj = h + a + (b + j) * ld;
        if (b < a) {
          Rows4 hv = Load4(hj);
          hv.lo += c[j]->lo;
          hv.hi += c[j]->hi;
          Store4(hv, hj);
        } else {  // The diagonal block: its lower part.
          const double v[4] = {c[j]->lo[0], c[j]->lo[1], c[j]->hi[0], c[j]->hi[1]};
          for (int i = j; i < 4; ++i) hj[i] += v[i];
        }
      }
    }
  }
  for (; a < n; ++a) {  // The last n mod 4 rows: four columns b … b + 3 at a time.
    int b = 0;
    for (; b + 4 <= a + 1; b += 4) {
      Rows4 c0 = Zero4();
      for (int t = 0; t < k; ++t) MulAdd4(Load4(w + b + t * ldw), w[a + t * ldw], &c0);
      const double v[4] = {c0.lo[0], c0.lo[1], c0.hi[0], c0.hi[1]};
      for (int j = 0; j < 4; ++j) h[a + (b + j) * ld] += v[j];
    }
    for (; b <= a; ++b) {
      double sum = 0.0;
      for (int t = 0; t < k; ++t) sum += w[a + t * ldw] * w[b + t * ldw];
      h[a + b * ld] += sum;
    }
  }
}

// y += A x for the m × n block a (ld lda): four rows of y in registers over the columns
// (not an axpy per column, which loads and stores all of y for each).
inline void MultiplyAdd(const double* a, int lda, int m, int n, const double* x,
                        double* y) {
  int i = 0;
  for (; i + 4 <= m; i += 4) {
    Rows4 acc = Load4(y + i);
    for (int j = 0; j < n; ++j) MulAdd4(Load4(a + i + j * lda), x[j], &acc);
    Store4(acc, y + i);
  }
  for (; i < m; ++i) {
    double sum = y[i];
    for (int j = 0; j < n; ++j) sum += a[i + j * lda] * x[j];
    y[i] = sum;
  }
}

// y_j = a(:, j) · x for the n columns of the m × n block a (ld lda): four columns at a
// time, two rows a step.
inline void ColumnDots(const double* a, int lda, int m, int n, const double* x,
                       double* y) {
  int j = 0;
  for (; j + 4 <= n; j += 4) {
    const double* a0 = a + j * lda;
    const double *a1 = a0 + lda, *a2 = a1 + lda, *a3 = a2 + lda;
    Double2 s0 = {0.0, 0.0}, s1 = s0, s2 = s0, s3 = s0;
    int i = 0;
    for (; i + 2 <= m; i += 2) {
      const Double2 xv = Load2(x + i);
      s0 += Load2(a0 + i) * xv;
      s1 += Load2(a1 + i) * xv;
      s2 += Load2(a2 + i) * xv;
      s3 += Load2(a3 + i) * xv;
    }
    double t0 = s0[0] + s0[1], t1 = s1[0] + s1[1], t2 = s2[0] + s2[1], t3 = s3[0] + s3[1];
    for (; i < m; ++i) {
      t0 += a0[i] * x[i];
      t1 += a1[i] * x[i];
      t2 += a2[i] * x[i];
      t3 += a3[i] * x[i];
    }
    y[j] = t0;
    y[j + 1] = t1;
    y[j + 2] = t2;
    y[j + 3] = t3;
  }
  for (; j < n; ++j) y[j] = Dot(a + j * lda, x, m);
}

// v = G L for the m × n block g (ld ldg) and the lower triangular n × n block l (ld ldl):
// v(:, j) = Σ_{i ≥ j} g(:, i) l(i, j), in 4 × 4 register blocks of v; l's strict upper
// triangle is not read.
inline void MultiplyByLower(const double* g, int ldg, int m, const double* l, int ldl,
                            int n, double* v, int ldv) {
  // Row blocks a … a + 3; the last one moved up to end at row m − 1 (it recomputes some
  // rows, with the same values: v is written, not accumulated).
  for (int a0 = 0; m >= 4 && a0 < m; a0 += 4) {
    const int a = a0 + 4 <= m ? a0 : m - 4;
    int j = 0;
    for (; j + 4 <= n; j += 4) {
      const double* l0 = l + j * ldl;  // Columns j … j + 3 of l.
      const double *l1 = l0 + ldl, *l2 = l1 + ldl, *l3 = l2 + ldl;
      Rows4 c0 = Zero4(), c1 = Zero4(), c2 = Zero4(), c3 = Zero4();
      // Rows j … j + 3 of l: the lower triangle of its diagonal block.
      const Rows4 x0 = Load4(g + a + j * ldg), x1 = Load4(g + a + (j + 1) * ldg);
      const Rows4 x2 = Load4(g + a + (j + 2) * ldg), x3 = Load4(g + a + (j + 3) * ldg);
      MulAdd4(x0, l0[j], &c0);
      MulAdd4(x1, l0[j + 1], &c0);
      MulAdd4(x1, l1[j + 1], &c1);
      MulAdd4(x2, l0[j + 2], &c0);
      MulAdd4(x2, l1[j + 2], &c1);
      MulAdd4(x2, l2[j + 2], &c2);
      MulAdd4(x3, l0[j + 3], &c0);
      MulAdd4(x3, l1[j + 3], &c1);
      MulAdd4(x3, l2[j + 3], &c2);
      MulAdd4(x3, l3[j + 3], &c3);
      for (int i = j + 4; i < n; ++i) {
        const Rows4 x = Load4(g + a + i * ldg);
        MulAdd4(x, l0[i], &c0);
        MulAdd4(x, l1[i], &c1);
        MulAdd4(x, l2[i], &c2);
        MulAdd4(x, l3[i], &c3);
      }
      Store4(c0, v + a + j * ldv);
      Store4(c1, v + a + (j + 1) * ldv);
      Store4(c2, v + a + (j + 2) * ldv);
      Store4(c3, v + a + (j + 3) * ldv);
    }
    for (; j < n; ++j) {  // The last n mod 4 columns.
      Rows4 c0 = Zero4();
      for (int i = j; i < n; ++i) MulAdd4(Load4(g + a + i * ldg), l[i + j * ldl], &c0);
      Store4(c0, v + a + j * ldv);
    }
  }
  for (int a = 0; m < 4 && a < m; ++a) {
    for (int j = 0; j < n; ++j) {
      double sum = 0.0;
      for (int i = j; i < n; ++i) sum += g[a + i * ldg] * l[i + j * ldl];
      v[a + j * ldv] = sum;
    }
  }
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
