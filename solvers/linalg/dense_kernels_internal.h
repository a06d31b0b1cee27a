#pragma once

// solvers/linalg/: the linear algebra the backends share, all of it internal (no header
// of this folder is installed): these dense kernels, products with compressed sparse
// column matrices (csc_kernels_internal.h), the sparse LDLᵀ (sparse_ldl_internal.h) and
// the one Ruiz equilibration of admm and ipm (ruiz_scaling_internal.h).
//
// Small dense kernels for the ipm backend's Riccati engine, on column-major blocks of
// 1–40 rows, where Eigen's blocked paths for dynamic-size blocks (LLT, its rank updates,
// triangular solves and products) cost more in set-up and packing than in arithmetic:
// - the triangular solves with one vector, column by column on contiguous memory (axpys
//   the compiler vectorizes, Eigen's dot products);
// - register-blocked kernels, which keep blocks of four rows of the result in registers
//   (two such blocks at a time, three in the AVX2 copy, sharing each multiplier): the
//   rank updates of a stage (h ± W Wᵀ), the product with a lower triangular block, a
//   matrix-vector product, column dot products and the Cholesky factor (left-looking by
//   tiles of 4 × 4). The last m mod 4 rows of a product or of the dot products, and the
//   dot products' last columns, run in registers too. Each in an SSE2 and an AVX2 + FMA
//   copy, the second where the CPU has it (see Sse2Rows below).
//
// A block is a pointer to its element (0, 0) and its leading dimension ld: element
// (i, j) at a[i + j * ld]. Only the lower triangle of a symmetric or triangular block is
// written, and read but for CholeskyLower's diagonal tiles (their upper entries go to
// register lanes it drops, so whatever they hold, a NaN included, changes nothing). The
// column-by-column kernels skip zero multipliers (the blocks are often sparse: unit
// vectors), which changes no finite result.

#include <cmath>
#include <type_traits>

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

// b ← (L Lᵀ)⁻¹ b for the Cholesky factor L in the lower triangle of the n × n block l.
inline void CholeskySolve(const double* l, int ld, int n, double* b) {
  LowerSolve(l, ld, n, b);
  LowerTransposeSolve(l, ld, n, b);
}

// Register blocks of four rows of a column, in two forms: two GCC/Clang vectors of two
// doubles (SSE2 registers, the baseline of x86-64 and what an AArch64 NEON register
// holds; a vector of four would be split by a baseline build into halves kept on the
// stack), or one vector of four doubles, for the copies of the kernels that
// dense_kernels.cc compiles for AVX2 + FMA. Each kernel below is a template over the
// block (…Impl); the functions without the suffix run the AVX2 + FMA copy where the CPU
// has it (DenseKernels::kAvx2) and the SSE2 one elsewhere. The two copies round
// differently (fused multiply-adds), each the same way on every run.
typedef double Double2 __attribute__((vector_size(16)));
typedef double Double4 __attribute__((vector_size(32)));

struct Sse2Rows {
  Double2 lo, hi;
};
struct AvxRows {
  Double4 v;
};

// The helpers take blocks by reference: a vector of four passed by value would change
// the calling convention between the two copies.
inline void Load(const double* p, Sse2Rows* r) {
  __builtin_memcpy(&r->lo, p, sizeof(Double2));
  __builtin_memcpy(&r->hi, p + 2, sizeof(Double2));
}
inline void Load(const double* p, AvxRows* r) {
  __builtin_memcpy(&r->v, p, sizeof(Double4));
}
inline void Store(const Sse2Rows& r, double* p) {
  __builtin_memcpy(p, &r.lo, sizeof(Double2));
  __builtin_memcpy(p + 2, &r.hi, sizeof(Double2));
}
inline void Store(const AvxRows& r, double* p) {
  __builtin_memcpy(p, &r.v, sizeof(Double4));
}
inline void SetZero(Sse2Rows* r) { r->lo = r->hi = Double2{0.0, 0.0}; }
inline void SetZero(AvxRows* r) { r->v = Double4{0.0, 0.0, 0.0, 0.0}; }
inline double Lane(const Sse2Rows& r, int i) { return i < 2 ? r.lo[i] : r.hi[i - 2]; }
inline double Lane(const AvxRows& r, int i) { return r.v[i]; }
// c += x f.
inline void MulAdd(const Sse2Rows& x, double f, Sse2Rows* c) {
  c->lo += x.lo * f;
  c->hi += x.hi * f;
}
inline void MulAdd(const AvxRows& x, double f, AvxRows* c) { c->v += x.v * f; }
// c += x ∘ y (entry by entry).
inline void MulAdd(const Sse2Rows& x, const Sse2Rows& y, Sse2Rows* c) {
  c->lo += x.lo * y.lo;
  c->hi += x.hi * y.hi;
}
inline void MulAdd(const AvxRows& x, const AvxRows& y, AvxRows* c) { c->v += x.v * y.v; }
// c −= x f.
inline void MulSubtract(const Sse2Rows& x, double f, Sse2Rows* c) {
  c->lo -= x.lo * f;
  c->hi -= x.hi * f;
}
inline void MulSubtract(const AvxRows& x, double f, AvxRows* c) { c->v -= x.v * f; }
// c ← f c.
inline void Scale(double f, Sse2Rows* c) {
  c->lo *= f;
  c->hi *= f;
}
inline void Scale(double f, AvxRows* c) { c->v *= f; }
// c += x.
inline void Add(const Sse2Rows& x, Sse2Rows* c) {
  c->lo += x.lo;
  c->hi += x.hi;
}
inline void Add(const AvxRows& x, AvxRows* c) { c->v += x.v; }
// c −= x.
inline void Subtract(const Sse2Rows& x, Sse2Rows* c) {
  c->lo -= x.lo;
  c->hi -= x.hi;
}
inline void Subtract(const AvxRows& x, AvxRows* c) { c->v -= x.v; }
// The sum of the four entries, pairwise: (r0 + r2) + (r1 + r3).
inline double Sum(const Sse2Rows& r) {
  const Double2 s = r.lo + r.hi;
  return s[0] + s[1];
}
inline double Sum(const AvxRows& r) { return (r.v[0] + r.v[2]) + (r.v[1] + r.v[3]); }

// h_ij += v (kSubtract: h_ij −= v).
template <bool kSubtract>
inline void Apply(double* hij, double v) {
  if constexpr (kSubtract) {
    *hij -= v;
  } else {
    *hij += v;
  }
}

// c[q][j] += Σ_{t<k} w(a + 4q … a + 4q + 3, t) w(b + j, t) (kSubtract: −=), q < B,
// j = 0 … 3, w column-major with leading dimension ldw: B tiles of 4 × 4 of W Wᵀ, the
// sums in registers, each multiplier w(b + j, t) read once for the B tiles.
template <int B, bool kSubtract, class R>
inline void AccumulateTiles(const double* w, int ldw, int k, int a, int b, R (*c)[4]) {
  for (int t = 0; t < k; ++t) {
    const double* wt = w + t * ldw;
    R x[B];
#pragma GCC unroll 4
    for (int q = 0; q < B; ++q) Load(wt + a + 4 * q, &x[q]);
#pragma GCC unroll 4
    for (int j = 0; j < 4; ++j) {
      const double f = wt[b + j];
#pragma GCC unroll 4
      for (int q = 0; q < B; ++q) {
        if constexpr (kSubtract) {
          MulSubtract(x[q], f, &c[q][j]);
        } else {
          MulAdd(x[q], f, &c[q][j]);
        }
      }
    }
  }
}

// Rows a … a + 4B − 1 (B = 1 or 2 blocks of four rows) and columns b … b + 3 ≤ a + 3 of
// h ± W Wᵀ, the sums kept in registers over the k columns of w: the whole block below
// the diagonal, the lower part of a diagonal block (b == a). Each multiplier of w is read
// once for the B blocks; a row's sums are in the same order for either B.
template <int B, bool kSubtract, class R>
void AddGramRows(double* h, int ld, const double* w, int ldw, int k, int a, int b) {
  R c[B][4];
  for (auto& cq : c) {
    for (R& cj : cq) SetZero(&cj);
  }
  AccumulateTiles<B, false>(w, ldw, k, a, b, c);
#pragma GCC unroll 4
  for (int q = 0; q < B; ++q) {
    const int aq = a + 4 * q;
#pragma GCC unroll 4
    for (int j = 0; j < 4; ++j) {
      double* hj = h + aq + (b + j) * ld;
      if (b < aq) {
        R hv;
        Load(hj, &hv);
        if constexpr (kSubtract) {
          Subtract(c[q][j], &hv);
        } else {
          Add(c[q][j], &hv);
        }
        Store(hv, hj);
      } else {
#pragma GCC unroll 4
        for (int i = 0; i < 4; ++i) {
          if (i >= j) Apply<kSubtract>(hj + i, Lane(c[q][j], i));
        }
      }
    }
  }
}

// The most blocks of four rows the register-blocked rank update keeps at once: three
// with AVX registers (12 sums, 3 rows and a multiplier: the 16 registers), two with SSE2
// ones (each block two registers).
template <class R>
constexpr int kGramRowBlocks = std::is_same_v<R, AvxRows> ? 3 : 2;

// The lower triangle of rows and columns a … a + 4B − 1 of h ± W Wᵀ: each block of four
// columns with the rows from its diagonal down.
template <int B, bool kSubtract, class R>
void AddGramDiagonalBlock(double* h, int ld, const double* w, int ldw, int k, int a) {
  AddGramRows<B, kSubtract, R>(h, ld, w, ldw, k, a, a);
  if constexpr (B > 1) AddGramDiagonalBlock<B - 1, kSubtract, R>(h, ld, w, ldw, k, a + 4);
}

// Rows a … a + 4B − 1 of h ± W Wᵀ, columns 0 … a + 4B − 1 (lower triangle): the blocks
// left of the diagonal B blocks of rows at a time, then the diagonal block.
template <int B, bool kSubtract, class R>
void AddGramRowBlock(double* h, int ld, const double* w, int ldw, int k, int a) {
  for (int b = 0; b < a; b += 4) AddGramRows<B, kSubtract, R>(h, ld, w, ldw, k, a, b);
  AddGramDiagonalBlock<B, kSubtract, R>(h, ld, w, ldw, k, a);
}

// The lower triangle of the n × n block h += W Wᵀ (kSubtract: h −= W Wᵀ) for the n × k
// block w (ld ldw), in register blocks of h (the rank updates of a stage): blocks of
// kGramRowBlocks × 4 rows (the first one of fewer, so that the n mod (4 kGramRowBlocks)
// rows do not fall to blocks of four at the end), then the last n mod 4 rows.
template <class R, bool kSubtract = false>
void AddGramLowerImpl(double* h, int ld, int n, const double* w, int ldw, int k) {
  constexpr int kB = kGramRowBlocks<R>;
  const int quads = n / 4;
  int a = 0;
  switch (quads % kB) {
    case 1:
      AddGramRowBlock<1, kSubtract, R>(h, ld, w, ldw, k, a);
      a += 4;
      break;
    case 2:
      AddGramRowBlock<2, kSubtract, R>(h, ld, w, ldw, k, a);
      a += 8;
      break;
    default:
      break;
  }
  for (; a + 4 * kB <= n; a += 4 * kB)
    AddGramRowBlock<kB, kSubtract, R>(h, ld, w, ldw, k, a);
  for (; a < n; ++a) {  // Four columns b … b + 3 at a time.
    int b = 0;
    for (; b + 4 <= a + 1; b += 4) {
      R c0, x;
      SetZero(&c0);
      for (int t = 0; t < k; ++t) {
        Load(w + b + t * ldw, &x);
        MulAdd(x, w[a + t * ldw], &c0);
      }
      for (int j = 0; j < 4; ++j) Apply<kSubtract>(h + a + (b + j) * ld, Lane(c0, j));
    }
    for (; b <= a; ++b) {
      double sum = 0.0;
      for (int t = 0; t < k; ++t) sum += w[a + t * ldw] * w[b + t * ldw];
      Apply<kSubtract>(h + a + b * ld, sum);
    }
  }
}

// y(0 … 4B − 1) += A x for the 4B × n block a (ld lda), B = 1 … 3 blocks of four rows in
// registers over the columns; each column's multiplier read once for the B blocks.
template <int B, class R>
void MultiplyAddRows(const double* a, int lda, int n, const double* x, double* y) {
  R acc[B], col;
#pragma GCC unroll 4
  for (int q = 0; q < B; ++q) Load(y + 4 * q, &acc[q]);
  for (int j = 0; j < n; ++j) {
    const double xj = x[j];
#pragma GCC unroll 4
    for (int q = 0; q < B; ++q) {
      Load(a + 4 * q + j * lda, &col);
      MulAdd(col, xj, &acc[q]);
    }
  }
#pragma GCC unroll 4
  for (int q = 0; q < B; ++q) Store(acc[q], y + 4 * q);
}

// y += A x for the m × n block a (ld lda): twelve (AVX2) or eight, then four rows of y in
// registers over the columns (not an axpy per column, which loads and stores all of y for
// each).
template <class R>
void MultiplyAddImpl(const double* a, int lda, int m, int n, const double* x, double* y) {
  int i = 0;
  if constexpr (kGramRowBlocks<R> == 3) {
    // Twelve rows where what is left splits into blocks of eight (18 rows: 8 + 8 and the
    // last two, fewer passes than 12 + 4 and two).
    for (; m - i == 12 || m - i >= 20; i += 12)
      MultiplyAddRows<3, R>(a + i, lda, n, x, y + i);
  }
  for (; i + 8 <= m; i += 8) MultiplyAddRows<2, R>(a + i, lda, n, x, y + i);
  for (; i + 4 <= m; i += 4) MultiplyAddRows<1, R>(a + i, lda, n, x, y + i);
  // The last m mod 4 rows: the block of rows m − 4 … m − 1 from 0 (its first rows are
  // done), those rows' lanes added to y.
  if (i < m && m >= 4) {
    const int b = m - 4;
    R acc, col;
    SetZero(&acc);
    for (int j = 0; j < n; ++j) {
      Load(a + b + j * lda, &col);
      MulAdd(col, x[j], &acc);
    }
    for (; i < m; ++i) y[i] += Lane(acc, i - b);
  }
  for (; i < m; ++i) {  // m < 4.
    double sum = y[i];
    for (int j = 0; j < n; ++j) sum += a[i + j * lda] * x[j];
    y[i] = sum;
  }
}

// y_c = a(:, c) · x for the C columns (C = 4 or 1) of the m × C block a (ld lda), m ≥ 4:
// four rows a step, then the last m mod 4 rows as the block of rows m − 4 … m − 1 times
// xt (x there, 0 in the lanes of the rows already summed: for finite entries, their
// products add exact zeros).
template <int C, class R>
void ColumnDotsCols(const double* a, int lda, int m, const double* x, const R& xt,
                    double* y) {
  R s[C], xv, col;
  for (R& sc : s) SetZero(&sc);
  int i = 0;
  for (; i + 4 <= m; i += 4) {
    Load(x + i, &xv);
    for (int c = 0; c < C; ++c) {
      Load(a + c * lda + i, &col);
      MulAdd(col, xv, &s[c]);
    }
  }
  if (i < m) {
    for (int c = 0; c < C; ++c) {
      Load(a + c * lda + m - 4, &col);
      MulAdd(col, xt, &s[c]);
    }
  }
  for (int c = 0; c < C; ++c) y[c] = Sum(s[c]);
}

// y_j = a(:, j) · x for the n columns of the m × n block a (ld lda): four columns at a
// time, then one; scalar where m < 4.
template <class R>
void ColumnDotsImpl(const double* a, int lda, int m, int n, const double* x, double* y) {
  if (m < 4) {
    for (int j = 0; j < n; ++j) {
      double t = 0.0;
      for (int i = 0; i < m; ++i) t += a[i + j * lda] * x[i];
      y[j] = t;
    }
    return;
  }
  const int tail = m % 4;
  double xl[4] = {0.0, 0.0, 0.0, 0.0};
  for (int r = 4 - tail; tail > 0 && r < 4; ++r) xl[r] = x[m - 4 + r];
  R xt;
  Load(xl, &xt);
  int j = 0;
  for (; j + 4 <= n; j += 4) ColumnDotsCols<4, R>(a + j * lda, lda, m, x, xt, y + j);
  for (; j < n; ++j) ColumnDotsCols<1, R>(a + j * lda, lda, m, x, xt, y + j);
}

// Rows 0 … 4B − 1 of v = G L (B = 1 … 3 blocks of four rows) for the block g (ld ldg)
// and the lower triangular n × n block l (ld ldl), in register blocks of four columns;
// each multiplier of l read once for the B blocks, a row's sums in the same order for
// any B. The loops over a block's rows and columns are unrolled (pragmas): with
// constant indices the sums stay in registers, not on the stack.
template <int B, class R>
void MultiplyByLowerRows(const double* g, int ldg, const double* l, int ldl, int n,
                         double* v, int ldv) {
  int j = 0;
  for (; j + 4 <= n; j += 4) {
    // Columns j … j + 3 of l: lj[i + c ldl] = l(i, j + c).
    const double* lj = l + j * ldl;
    R c[B][4], x[B];
    for (auto& cq : c) {
      for (R& cc : cq) SetZero(&cc);
    }
    // Rows j … j + 3 of l: the lower triangle of its diagonal block.
#pragma GCC unroll 4
    for (int di = 0; di < 4; ++di) {
      const int i = j + di;
#pragma GCC unroll 4
      for (int q = 0; q < B; ++q) Load(g + 4 * q + i * ldg, &x[q]);
#pragma GCC unroll 4
      for (int cc = 0; cc < 4; ++cc) {
        if (cc > di) continue;
        const double f = lj[i + cc * ldl];
#pragma GCC unroll 4
        for (int q = 0; q < B; ++q) MulAdd(x[q], f, &c[q][cc]);
      }
    }
    for (int i = j + 4; i < n; ++i) {
#pragma GCC unroll 4
      for (int q = 0; q < B; ++q) Load(g + 4 * q + i * ldg, &x[q]);
#pragma GCC unroll 4
      for (int cc = 0; cc < 4; ++cc) {
        const double f = lj[i + cc * ldl];
#pragma GCC unroll 4
        for (int q = 0; q < B; ++q) MulAdd(x[q], f, &c[q][cc]);
      }
    }
#pragma GCC unroll 4
    for (int q = 0; q < B; ++q) {
#pragma GCC unroll 4
      for (int cc = 0; cc < 4; ++cc) Store(c[q][cc], v + 4 * q + (j + cc) * ldv);
    }
  }
  for (; j < n; ++j) {  // The last n mod 4 columns.
    R c0[B], x[B];
    for (R& cq : c0) SetZero(&cq);
    for (int i = j; i < n; ++i) {
      const double f = l[i + j * ldl];
#pragma GCC unroll 4
      for (int q = 0; q < B; ++q) {
        Load(g + 4 * q + i * ldg, &x[q]);
        MulAdd(x[q], f, &c0[q]);
      }
    }
#pragma GCC unroll 4
    for (int q = 0; q < B; ++q) Store(c0[q], v + 4 * q + j * ldv);
  }
}

// v = G L for the m × n block g (ld ldg) and the lower triangular n × n block l (ld ldl):
// v(:, j) = Σ_{i ≥ j} g(:, i) l(i, j), eight rows a step, then four; l's strict upper
// triangle is not read.
template <class R>
void MultiplyByLowerImpl(const double* g, int ldg, int m, const double* l, int ldl, int n,
                         double* v, int ldv) {
  int a = 0;
  if constexpr (kGramRowBlocks<R> == 3) {
    for (; a + 12 <= m; a += 12)
      MultiplyByLowerRows<3, R>(g + a, ldg, l, ldl, n, v + a, ldv);
  }
  for (; a + 8 <= m; a += 8) MultiplyByLowerRows<2, R>(g + a, ldg, l, ldl, n, v + a, ldv);
  // The last block of four moved up to end at row m − 1 (it recomputes some rows, with
  // the same values: v is written, not accumulated).
  for (; m >= 4 && a < m; a += 4) {
    const int b = a + 4 <= m ? a : m - 4;
    MultiplyByLowerRows<1, R>(g + b, ldg, l, ldl, n, v + b, ldv);
  }
  for (int r = 0; m < 4 && r < m; ++r) {
    for (int j = 0; j < n; ++j) {
      double sum = 0.0;
      for (int i = j; i < n; ++i) sum += g[r + i * ldg] * l[i + j * ldl];
      v[r + j * ldv] = sum;
    }
  }
}

// c[p][q] = a(r + 4p … r + 4p + 3, j + q) − Σ_{t<j} a(r + 4p … r + 4p + 3, t) a(j + q,
// t), p < B, q = 0 … 3: B tiles of 4 × 4 of column block j of the Cholesky factor before
// its triangular solve, the sums in registers, each multiplier read once for the B tiles.
template <int B, class R>
inline void CholeskyTiles(const double* a, int ld, int r, int j, R (*c)[4]) {
#pragma GCC unroll 4
  for (int p = 0; p < B; ++p) {
#pragma GCC unroll 4
    for (int q = 0; q < 4; ++q) Load(a + r + 4 * p + (j + q) * ld, &c[p][q]);
  }
  AccumulateTiles<B, true>(a, ld, j, r, j, c);
}

// Rows r … r + 4B − 1 of column block j of the Cholesky factor: CholeskyTiles, then
// solved against the block's diagonal factor l (l[q][q2] = L(j + q, j + q2), inv the
// inverses of its diagonal) and stored, rows from r + first on (first > 0: a tile moved
// up over rows already stored).
template <int B, class R>
inline void CholeskyPanelRows(double* a, int ld, int r, int j, const double (*l)[4],
                              const double* inv, int first) {
  R x[B][4];
  CholeskyTiles<B, R>(a, ld, r, j, x);
#pragma GCC unroll 4
  for (int p = 0; p < B; ++p) {
#pragma GCC unroll 4
    for (int q = 0; q < 4; ++q) {
#pragma GCC unroll 4
      for (int q2 = 0; q2 < 4; ++q2) {
        if (q2 < q) MulSubtract(x[p][q2], l[q][q2], &x[p][q]);
      }
      Scale(inv[q], &x[p][q]);
    }
  }
#pragma GCC unroll 4
  for (int p = 0; p < B; ++p) {
#pragma GCC unroll 4
    for (int q = 0; q < 4; ++q) {
      double* out = a + r + 4 * p + (j + q) * ld;
      if (first == 0) {
        Store(x[p][q], out);
      } else {
        for (int i = first; i < 4; ++i) out[i] = Lane(x[p][q], i);
      }
    }
  }
}

// The lower triangle of the n × n block a ← its Cholesky factor L (a = L Lᵀ),
// left-looking by blocks of four columns: each block's rows are its entries less the
// products of the factor's rows with the columns before the block (CholeskyTiles, up to
// kGramRowBlocks tiles of 4 × 4 at once); the diagonal tile factored in scalars, the
// tiles below it solved against that factor in registers (the last one moved up to end
// at row n − 1, only its new rows stored); the last n mod 4 columns by scalar sums.
// Each entry of L is written once, and no entry of the strict upper triangle is written
// (the diagonal tile reads some, into lanes it drops). @return false at the first pivot
// that is not positive (a NaN included); the block is then partly overwritten.
template <class R>
bool CholeskyLowerImpl(double* a, int ld, int n) {
  constexpr int kB = kGramRowBlocks<R>;
  int j = 0;
  for (; j + 4 <= n; j += 4) {
    R c[1][4];
    CholeskyTiles<1, R>(a, ld, j, j, c);
    double l[4][4], inv[4];  // l[r][q]: L(j + r, j + q), r ≥ q.
#pragma GCC unroll 4
    for (int q = 0; q < 4; ++q) {
#pragma GCC unroll 4
      for (int r = 0; r < 4; ++r) l[r][q] = Lane(c[0][q], r);
    }
    for (int q = 0; q < 4; ++q) {
      if (!(l[q][q] > 0.0)) return false;
      const double root = std::sqrt(l[q][q]);
      l[q][q] = root;
      inv[q] = 1.0 / root;
      for (int r = q + 1; r < 4; ++r) l[r][q] *= inv[q];
      for (int q2 = q + 1; q2 < 4; ++q2) {
        for (int r = q2; r < 4; ++r) l[r][q2] -= l[r][q] * l[q2][q];
      }
    }
    for (int q = 0; q < 4; ++q) {
      for (int r = q; r < 4; ++r) a[j + r + (j + q) * ld] = l[r][q];
    }
    int i = j + 4;
    if constexpr (kB == 3) {
      for (; i + 12 <= n; i += 12) CholeskyPanelRows<3, R>(a, ld, i, j, l, inv, 0);
    }
    for (; i + 8 <= n; i += 8) CholeskyPanelRows<2, R>(a, ld, i, j, l, inv, 0);
    for (; i + 4 <= n; i += 4) CholeskyPanelRows<1, R>(a, ld, i, j, l, inv, 0);
    // The last rows: the tile moved up to end at row n − 1 (n ≥ 4 here).
    if (i < n) CholeskyPanelRows<1, R>(a, ld, n - 4, j, l, inv, i - (n - 4));
  }
  for (; j < n; ++j) {  // Fewer than four rows left: scalar sums, the pivot first.
    double inv = 0.0;
    for (int i = j; i < n; ++i) {
      double sum = a[i + j * ld];
      for (int t = 0; t < j; ++t) sum -= a[i + t * ld] * a[j + t * ld];
      if (i == j) {
        if (!(sum > 0.0)) return false;
        const double root = std::sqrt(sum);
        a[j + j * ld] = root;
        inv = 1.0 / root;
      } else {
        a[i + j * ld] = sum * inv;
      }
    }
  }
  return true;
}

#if defined(__x86_64__) || defined(__i386__)
#define AMPC_DENSE_KERNELS_AVX2 1
// The AvxRows copies (dense_kernels.cc), compiled for AVX2 + FMA: call only where
// CpuHasAvx2Fma().
namespace avx2 {
void AddGramLower(double* h, int ld, int n, const double* w, int ldw, int k);
void SubtractGramLower(double* h, int ld, int n, const double* w, int ldw, int k);
void MultiplyAdd(const double* a, int lda, int m, int n, const double* x, double* y);
void ColumnDots(const double* a, int lda, int m, int n, const double* x, double* y);
void MultiplyByLower(const double* g, int ldg, int m, const double* l, int ldl, int n,
                     double* v, int ldv);
bool CholeskyLower(double* a, int ld, int n);
}  // namespace avx2
#endif

// Whether this CPU runs AVX2 and FMA instructions (false off x86).
bool CpuHasAvx2Fma();

// The two copies of the register-blocked kernels, which the functions below take
// explicitly (the Riccati engine holds the one it was set up with).
enum class DenseKernels {
  kBaseline,  // The SSE2 copy (any x86-64 CPU; the plain one elsewhere).
  kAvx2,      // The AVX2 + FMA copy: only where CpuHasAvx2Fma().
};

// The copy chosen once, at the first call: AVX2 + FMA where the CPU has it, unless the
// environment variable AMPC_DENSE_KERNELS is "baseline" then; it does not change after
// (a user compares runs across CPUs with the baseline copy).
DenseKernels StartupDenseKernels();

#ifdef AMPC_DENSE_KERNELS_AVX2
#define AMPC_DENSE_KERNEL_DISPATCH(k, name, ...)        \
  ((k) == DenseKernels::kAvx2 ? avx2::name(__VA_ARGS__) \
                              : name##Impl<Sse2Rows>(__VA_ARGS__))
#else
#define AMPC_DENSE_KERNEL_DISPATCH(k, name, ...) \
  ((void)(k), name##Impl<Sse2Rows>(__VA_ARGS__))
#endif

inline void AddGramLower(DenseKernels kernels, double* h, int ld, int n, const double* w,
                         int ldw, int k) {
  AMPC_DENSE_KERNEL_DISPATCH(kernels, AddGramLower, h, ld, n, w, ldw, k);
}
// The lower triangle of the n × n block h −= W Wᵀ for the n × k block w (ld ldw).
inline void SubtractGramLower(DenseKernels kernels, double* h, int ld, int n,
                              const double* w, int ldw, int k) {
#ifdef AMPC_DENSE_KERNELS_AVX2
  if (kernels == DenseKernels::kAvx2) return avx2::SubtractGramLower(h, ld, n, w, ldw, k);
#else
  (void)kernels;
#endif
  AddGramLowerImpl<Sse2Rows, true>(h, ld, n, w, ldw, k);
}
inline void MultiplyAdd(DenseKernels kernels, const double* a, int lda, int m, int n,
                        const double* x, double* y) {
  AMPC_DENSE_KERNEL_DISPATCH(kernels, MultiplyAdd, a, lda, m, n, x, y);
}
inline void ColumnDots(DenseKernels kernels, const double* a, int lda, int m, int n,
                       const double* x, double* y) {
  AMPC_DENSE_KERNEL_DISPATCH(kernels, ColumnDots, a, lda, m, n, x, y);
}
inline void MultiplyByLower(DenseKernels kernels, const double* g, int ldg, int m,
                            const double* l, int ldl, int n, double* v, int ldv) {
  AMPC_DENSE_KERNEL_DISPATCH(kernels, MultiplyByLower, g, ldg, m, l, ldl, n, v, ldv);
}
inline bool CholeskyLower(DenseKernels kernels, double* a, int ld, int n) {
  return AMPC_DENSE_KERNEL_DISPATCH(kernels, CholeskyLower, a, ld, n);
}

}  // namespace ampc::internal
