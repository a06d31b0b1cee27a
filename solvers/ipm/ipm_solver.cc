#include "ampc/solvers/ipm/ipm_solver.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>
#include <new>
#include <string>
#include <utility>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

#include <Eigen/Cholesky>
#include <Eigen/CholmodSupport>

#include "ampc/solvers/linalg/csc_kernels_internal.h"
#include "ampc/solvers/linalg/dense_kernels_internal.h"
#include "ampc/solvers/linalg/sparse_ldl_internal.h"
#include "ampc/solvers/qp/stage_qp.h"

namespace ampc {

namespace {

using internal::AddGramLower;
using internal::Axpy;
using internal::CholeskyLower;
using internal::CholeskySolve;
using internal::ColumnDots;
using internal::LowerSolve;
using internal::LowerTransposeSolve;
using internal::Multiply;
using internal::MultiplyAdd;
using internal::MultiplyByLower;
using internal::MultiplyTransposed;
using internal::SubtractGramLower;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kRhoInit = 1e-6;    // Primal proximal weight ρ, start (scaled).
constexpr double kDeltaInit = 1e-4;  // Dual proximal weight δ, start (scaled).
constexpr double kRegMin = 1e-9;     // Lower bound of ρ (and of δ, at first).
constexpr double kDeltaMin = 1e-12;  // Lower bound of δ on inequality rows, after stalls.
constexpr double kRegMax = 1e2;      // Upper bound when increased after a failure.
constexpr double kTau = 0.99;        // Fraction to the boundary.
constexpr double kMinScaling = 1e-4;        // Ruiz: norms below this are left alone.
constexpr double kMaxScaling = 1e4;         // Ruiz: norms clamped to this.
constexpr double kEpsInfeasible = 1e-6;     // Relative certificate tolerance.
constexpr int kInfeasibleIterations = 3;    // Consecutive iterations a certificate holds.
constexpr double kInaccurateFactor = 10.0;  // Relaxed tolerance for "inaccurate".
constexpr double kWarmMargin = 1e-3;        // Interior margin of a warm start (scaled).
constexpr int kDenseMaxN = 1000;            // Dense path: dense storage and n ≤ this.
constexpr int kRefinements = 3;             // Iterative refinement steps (sparse).
// Sparse normal equations (CHOLMOD supernodal) instead of the KKT LDLᵀ when the KKT
// factorization costs more than kNormalMinFlops and the normal matrix's Cholesky
// factor fewer than kNormalFlopRatio times as many flops; never when AᵀA could hold
// more than kNormalMaxEntries entries (a dense row: BOYD1).
constexpr double kNormalMinFlops = 1e8;
constexpr double kNormalFlopRatio = 2.0;
constexpr double kNormalMaxEntries = 3e7;
constexpr double kMuFloor = 1e-3;  // Centring floor at most this × the gap tolerance.
constexpr int kRelativeGapIterations = 5;   // See DoSolve.
constexpr int kPrimalStallIterations = 10;  // Without halving the primal residual.
// Bounds at or beyond this magnitude get no slack: the files store "no bound" also as
// 9.99999999999999e19 (QISRAEL, POWELL20, ...), just under kQpInfinity, and a slack of
// that size wrecks the scaling of μ. Such a bound cannot be violated in double anyway.
constexpr double kNoBound = 1e19;

enum RowKind : signed char { kFree = 0, kEquality = 1, kBound = 2, kGeneral = 3 };

// The largest f(k) ≥ 0 over k in [b, e), f called in order (it may write): four running
// maxima, chains the core overlaps where one would wait on each max's latency. max is
// exact, so the value is one running maximum's.
template <class F>
double MaxOver(int b, int e, F f) {
  double m0 = 0.0, m1 = 0.0, m2 = 0.0, m3 = 0.0;
  int k = b;
  for (; k + 4 <= e; k += 4) {
    m0 = std::max(m0, f(k));
    m1 = std::max(m1, f(k + 1));
    m2 = std::max(m2, f(k + 2));
    m3 = std::max(m3, f(k + 3));
  }
  for (; k < e; ++k) m0 = std::max(m0, f(k));
  return std::max(std::max(m0, m1), std::max(m2, m3));
}

double LimitScaling(double v) {
  if (v < kMinScaling) return 1.0;
  return std::min(v, kMaxScaling);
}

// The Riccati engine's blocks of all its stages, in one allocation (BuildStages). At long
// horizons they are megabytes, which the recursion sweeps about ten times an iteration,
// and with 4 KiB pages a sweep outgrows the TLB: an allocation of 2 MiB or more is
// aligned to 2 MiB and, on Linux, asks for transparent huge pages (madvise, which the
// kernel may refuse; the pages work either way). docs/qp-backends.md has what it saved
// on the scaling family.
struct FreeBlocks {
  void operator()(double* p) const { std::free(p); }
};
using BlockArena = std::unique_ptr<double, FreeBlocks>;

BlockArena AllocateBlocks(size_t count) {
  constexpr size_t kHugePage = size_t{2} << 20;
  constexpr size_t kLine = 64;
  const size_t bytes = std::max<size_t>(count * sizeof(double), kLine);
  const size_t align = bytes >= kHugePage ? kHugePage : kLine;
  const size_t size = (bytes + align - 1) / align * align;
  void* p = std::aligned_alloc(align, size);
  if (p == nullptr) throw std::bad_alloc();
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  if (align == kHugePage) madvise(p, size, MADV_HUGEPAGE);  // A hint; errors ignored.
#endif
  return BlockArena(static_cast<double*>(p));
}

// A block's share of the arena: whole cache lines (8 doubles).
Eigen::Index BlockSize(Eigen::Index rows, Eigen::Index cols) {
  return (rows * cols + 7) / 8 * 8;
}

// Position of entry (row, col) in a CSC pattern with sorted rows; −1 when absent.
int FindEntry(const std::vector<int>& ap, const std::vector<int>& ai, int row, int col) {
  const auto first = ai.begin() + ap[col];
  const auto last = ai.begin() + ap[col + 1];
  const auto it = std::lower_bound(first, last, row);
  return it != last && *it == row ? static_cast<int>(it - ai.begin()) : -1;
}

}  // namespace

// Where the variables and the dynamics rows of a stage-structured QP sit: per variable
// its stage and index in the stage's [x_k; u_k], per row its stage (the stage of its
// entries; a dynamics row: the stage k of x_{k+1} − A_k x_k − B_k u_k), −1 for an empty
// non-dynamics row.
struct IpmStageMap {
  std::vector<int> var_stage, var_local, row_stage;
  std::vector<char> is_dynamics;
  std::vector<int>
      row_pos;  // A stage's equality or general row: its place in Stage::rows.
};

namespace {

// P or A as the engines take it: CSC, compressed, without stored zeros. The stage-wise
// builders keep every entry of a stage block in the pattern, zeros included, so that an
// update rewrites values only (96 % of P's entries and 18 % of A's on the scaling
// family's nx = 16, nu = 2, p = 100 QP are zeros); no engine needs them, and a row's
// kind (Classify) counts only its nonzeros.
SparseMatrixd EngineMatrix(const QpMatrix& matrix) {
  SparseMatrixd s = matrix.ToSparse();
  s.prune([](Eigen::Index, Eigen::Index, double v) { return v != 0.0; });
  s.makeCompressed();
  return s;
}

// The checks of the Riccati engine (see the file comment of ipm_solver.h) on P, A (CSC,
// unscaled: the scaling is diagonal and positive, so it keeps every property checked)
// and l, u. Fills `map` when they pass.
// @return an empty string when the stages fit, else the reason.
std::string CheckIpmStages(const QpStageStructure& st, const SparseMatrixd& P,
                           const SparseMatrixd& A, const Eigen::VectorXd& l,
                           const Eigen::VectorXd& u, IpmStageMap* map) {
  const int n = static_cast<int>(P.cols());
  const int m = static_cast<int>(A.rows());
  if (std::string why = st.Validate(n, m); !why.empty()) return "stages: " + why;
  const int stages = st.num_stages();
  if (static_cast<int>(st.dynamics_row.size()) != stages - 1 ||
      static_cast<int>(st.nx.size()) != stages ||
      static_cast<int>(st.x_offset.size()) != stages ||
      static_cast<int>(st.u_offset.size()) != stages) {
    return "stages: inconsistent vector sizes";
  }
  map->var_stage.assign(n, -1);
  map->var_local.assign(n, -1);
  map->row_stage.assign(m, -1);
  map->is_dynamics.assign(m, 0);
  for (int k = 0; k < stages; ++k) {
    for (int i = 0; i < st.nx[k]; ++i) {
      map->var_stage[st.x_offset[k] + i] = k;
      map->var_local[st.x_offset[k] + i] = i;
    }
    for (int i = 0; i < st.nu[k]; ++i) {
      map->var_stage[st.u_offset[k] + i] = k;
      map->var_local[st.u_offset[k] + i] = st.nx[k] + i;
    }
  }
  for (int k = 0; k + 1 < stages; ++k) {
    for (int i = 0; i < st.nx[k + 1]; ++i) {
      const int r = st.dynamics_row[k] + i;
      if (r < 0 || r >= m) return "stages: a dynamics row is out of range";
      map->row_stage[r] = k;
      map->is_dynamics[r] = 1;
      if (!(l[r] == u[r]) || !std::isfinite(l[r])) {
        return "dynamics row " + std::to_string(r) + " (stage " + std::to_string(k) +
               ") is not an equality";
      }
    }
  }
  for (int j = 0; j < n; ++j) {
    if (map->var_stage[j] < 0) return "stages: a variable is in no stage";
    for (SparseMatrixd::InnerIterator it(P, j); it; ++it) {
      if (map->var_stage[it.row()] != map->var_stage[j]) {
        return "P couples stages " + std::to_string(map->var_stage[it.row()]) + " and " +
               std::to_string(map->var_stage[j]);
      }
    }
  }
  std::vector<char> has_diagonal(m, 0);
  for (int j = 0; j < n; ++j) {
    const int s = map->var_stage[j];
    for (SparseMatrixd::InnerIterator it(A, j); it; ++it) {
      const int r = static_cast<int>(it.row());
      if (map->is_dynamics[r]) {
        const int k = map->row_stage[r];
        if (s == k) continue;
        const int local = r - st.dynamics_row[k];
        if (s != k + 1 || map->var_local[j] >= st.nx[k + 1]) {
          return "dynamics row " + std::to_string(r) + " (stage " + std::to_string(k) +
                 ") touches stage " + std::to_string(s);
        }
        if (map->var_local[j] != local) {
          if (it.value() != 0.0) {
            return "dynamics row " + std::to_string(r) +
                   ": the x_{k+1} block is not diagonal";
          }
          continue;
        }
        if (it.value() == 0.0) {
          return "dynamics row " + std::to_string(r) + ": a zero on the x_{k+1} diagonal";
        }
        has_diagonal[r] = 1;
      } else if (map->row_stage[r] < 0) {
        map->row_stage[r] = s;
      } else if (map->row_stage[r] != s) {
        return "row " + std::to_string(r) + " of A touches stages " +
               std::to_string(map->row_stage[r]) + " and " + std::to_string(s);
      }
    }
  }
  for (int r = 0; r < m; ++r) {
    if (map->is_dynamics[r] && !has_diagonal[r]) {
      return "dynamics row " + std::to_string(r) + ": a zero on the x_{k+1} diagonal";
    }
  }
  return {};
}

}  // namespace

struct IpmSolver::Workspace {
  int n = 0;
  int m = 0;
  bool ok = false;
  std::string error;
  bool dense = false;
  int factorizations = 0;
  // Riccati: whether no solve has used the current factorization yet (so also before
  // the first), and whether the first one that did needed refinement (SolveNewton).
  bool factor_unused = true;
  bool first_solve_refined = false;

  // Original and scaled matrices (same pattern): x = D x̄, ȳ = c E⁻¹ y, cost × c.
  SparseMatrixd P0, A0, P, A;
  Eigen::VectorXd D, E;
  double c = 1.0;
  Eigen::VectorXd q, l, u;  // Scaled (±∞ for absent bounds).

  std::vector<signed char> kind;  // RowKind per row of A.
  std::vector<char> has_l, has_u;
  std::vector<int> bound_col;   // Column of a bound row's nonzero.
  std::vector<double> bound_a;  // Its scaled value.
  int n_ineq_sides = 0;
  // The inequality rows (kBound, kGeneral: those with a side) and the equality rows, as
  // runs of consecutive rows in order. The iteration's per-row loops on slacks,
  // multipliers and their steps run over these alone: on the other rows those values
  // stay 0 (ZeroOffRows), which the loops over every row wrote there and added (+0) to
  // their sums, so the bytes are the same. (The stage-wise QP's dynamics rows are 45 %
  // of its rows at nx = 16, nu = 2.)
  struct RowRun {
    int begin, end;  // Rows begin … end − 1.
  };
  std::vector<RowRun> ineq_runs, eq_runs;

  // Sparse KKT: [x; rows of A that stay in K], both triangles.
  std::vector<int> kidx;  // Per row of A: its KKT index, or −1.
  int nk = 0;
  std::vector<int> kp, ki;
  std::vector<double> kx;
  std::vector<int> p_pos, a_pos, at_pos, diag;
  internal::SparseLdl ldl;
  internal::SparseLdl::Factor ldl_factor;

  // Dense path: scaled dense P and the rows of A in K's normal matrix.
  Eigen::MatrixXd Pd, Ad, B, N;
  std::vector<int> dense_rows;  // Equality and general rows.
  Eigen::LLT<Eigen::MatrixXd> llt;

  // Sparse normal-equations path: the rows in dense_rows as a sparse matrix, the
  // assembled normal matrix and its supernodal Cholesky factor (CHOLMOD).
  bool normal = false;
  double normal_flops = 0.0;  // Of the normal matrix's factor, when analyzed.
  SparseMatrixd Bs, Bw, Ns, Dg;
  Eigen::VectorXd row_weight;
  Eigen::CholmodSupernodalLLT<SparseMatrixd, Eigen::Lower> chol;

  // Riccati engine: per stage k the block H_k of [x_k; u_k] (bounds, the stage's own
  // general and equality rows eliminated), the dynamics k → k+1 as [G_k, M_k] with M_k
  // diagonal, and the factors of the backward recursion (see the file comment). All
  // sized at Setup. The factors, the products and the vector solves are
  // dense_kernels_internal.h's; the row and dynamics blocks are held transposed, so that
  // the kernels read them by contiguous columns.
  bool riccati = false;
  struct Stage {
    int nx = 0, nu = 0, d = 0;  // d = nx + nu; the stage's local order is [x; u].
    std::vector<int> vars;      // Local index → variable.
    std::vector<int> rows;      // Its equality and general rows (not dynamics).
    // Scaled P block, as its entries (both triangles, column by column: local row,
    // local column, value): the stage-wise builders' Q, S, R are mostly zeros (16 of the
    // 400 entries of a stage on the scaling family's nx = 16, nu = 2 QP), and the
    // iteration reads this block three times (H_k, the residual, P x). H: the
    // iteration's H_k, lower triangle only: the factor leaves there, in place, the
    // Cholesky factors L_u of H_uu (u block) and L_P of P_k (x block); W goes to Wt.
    std::vector<int> hb_row, hb_col;
    std::vector<double> hb_val;
    // H, C, Gm, Pk and Wt are views of the workspace's block arena (BuildStages).
    Eigen::Map<Eigen::MatrixXd> H{nullptr, 0, 0};
    // y += Hb w (w, y stage vectors in the order [x; u]).
    void HbMultiplyAdd(const double* w, double* y) const;
    // d × rows: StageValues writes in column e the scaled values of rows[e], GroupRows
    // then keeps in column g those of group g (g < reps.size()), in place.
    Eigen::Map<Eigen::MatrixXd> C{nullptr, 0, 0};
    Eigen::VectorXd weight;  // Per row: Θ or 1/δ.
    // Rows of equal values (a two-sided bound written as two one-sided rows) share one
    // term of the factor's rank update and one dot product or axpy in the solves: row e
    // is in group group[e], whose first row is reps[group[e]]. gw: a group's weight
    // (the factor); gv, gr: a group's sums or dot products (the solve, the residual).
    std::vector<int> reps, group;
    Eigen::VectorXd gw, gv, gr;
    int dyn_row = -1, ndyn = 0;  // Dynamics rows k → k+1 (k < N).
    std::vector<int> dyn_kkt;    // Their KKT indices.
    Eigen::VectorXd M;           // ndyn, the x_{k+1} diagonal.
    // d × ndyn: G_kᵀM_k⁻¹ (StageValues writes G_kᵀ first).
    Eigen::Map<Eigen::MatrixXd> Gm{nullptr, 0, 0};
    // P_k = L_P L_Pᵀ, both triangles (nx × nx): the solve's products with P_{k+1} as one
    // register-blocked product each, not two triangular ones.
    Eigen::Map<Eigen::MatrixXd> Pk{nullptr, 0, 0};
    // Wᵀ = H_xu L_u⁻ᵀ (nx × nu, W = L_u⁻¹H_ux): by columns of nx entries, so that the
    // factor's P_k = H_xx − WᵀW and the solve's Wᵀy and W x run in the register-blocked
    // kernels (W itself has nu rows, often 1 or 2).
    Eigen::Map<Eigen::MatrixXd> Wt{nullptr, 0, 0};
    // Solve: y = L_u⁻¹ r_u; c = M_k⁻¹e_k (e_k: the dynamics rows' right-hand side).
    Eigen::VectorXd r, p, y, c, t, wv, lam;
    Eigen::VectorXd hd;      // ρ + the bounds' Θa² on H's diagonal.
    Eigen::VectorXd rv, rk;  // RiccatiResidual: v's [x; u], K v there;
    Eigen::VectorXd gd;      // and G_k times v's [x; u].

    void GroupRows();  // reps, group and C's groups (no allocation after BuildStages).
    // gv[g] = group g's row values · w, w a stage vector in the order [x; u].
    void GroupDots(const double* w);
  };
  std::vector<Stage> st;
  BlockArena stage_blocks;  // Every stage's H, C, Gm, Pk and Wt, stage after stage.
  // FactorRiccati's scratch, sized for the largest stage: a stage's [Cᵀ diag(√weight), V]
  // (one group a column; V = G_kᵀM_k⁻¹L_{k+1}, L_{k+1} the Cholesky factor of P_{k+1}),
  // for one rank update H_k += cw cwᵀ.
  Eigen::MatrixXd cw;
  IpmStageMap stage_map;
  // Set by DoCanSolve on the solver's own problem (Setup's call, ipm_engine riccati) and
  // taken by the DoSetup that follows: its unscaled P0, A0 and stage map, not computed
  // twice. DoUpdateMatrices and DoUpdateVectors clear it.
  bool checked = false;
  SparseMatrixd checked_P0, checked_A0;
  IpmStageMap checked_map;

  // Iterate (scaled): x, y (equality rows), slacks and multipliers per side.
  Eigen::VectorXd x, y, sl, su, zl, zu;
  // Work vectors.
  Eigen::VectorXd ax, px, yfull, aty, rd, rp, rl, ru, theta, gl, gu, cvec, rhs_x, rhs_e,
      t_m, sol, kres, dx, dyw, adx, dzl, dzu, dsl, dsu, dzl_a, dzu_a, dsl_a, dsu_a, rcl,
      rcu, step_y, tmp_n, tmp_m, ref, fallback_x, fallback_y;
  double rho = kRhoInit;
  double delta = kDeltaInit;
  // δ of the equality rows: not below kRegMin, where redundant equalities (QBEACONF)
  // need it; inequality rows take δ lower after a stalled primal residual, as the
  // method of multipliers on an ill-conditioned AAᵀ (LISWET: second differences)
  // converges only as fast as δ is small against it.
  double DeltaEq() const { return std::max(delta, kRegMin); }

  // Warm start (unscaled).
  Eigen::VectorXd ws_x, ws_y;
  bool has_previous = false;
  bool user_x = false;
  bool user_y = false;

  void Classify(const QpProblem& p);
  void Scale(int iterations);
  void ScaleVectors(const QpProblem& p);
  void KktIndices();  // kidx and nk.
  void BuildKkt();    // KktIndices and K's pattern (kp, ki, the value positions).
  bool CheckConvex();
  bool Factor();          // With the current Θ, ρ, δ.
  void AssembleNormal();  // Ns = P + diag + Bᵀ W B (sparse normal path).
  void ChooseEngine();    // Sparse: KKT LDLᵀ or normal equations (CHOLMOD).
  bool SetupNormal();     // The normal matrix's pattern and its analysis.
  void BuildStages(const QpStageStructure& s);  // The Riccati blocks (values too).
  void StageValues();                           // Hb, C, G, M from the scaled P, A.
  bool FactorRiccati();  // The backward recursion with the current Θ, ρ, δ.
  void SolveRiccati(Eigen::VectorXd* b);  // K⁻¹b in place (KKT index space).
  void FillKkt();                         // kx: the values of K (sparse KKT).
  // r = b − K v by the stage blocks (KKT index space; the Riccati engine has no kx).
  void RiccatiResidual(const Eigen::VectorXd& v, const Eigen::VectorXd& b,
                       Eigen::VectorXd* r);
  void SolveNewton();  // rhs_x, rhs_e (m), cvec (m) → dx, dyw (m).
  // adx = A dx on every row but the dynamics (which the step does not read), from the
  // bounds and the stages' rows.
  void RiccatiRowProducts();
  // ax = A x (free rows: 0), px = P x, aty = Aᵀ yfull from the stage blocks.
  void RiccatiProducts();
  void ComputeResiduals();
  void Recover(const Eigen::VectorXd& rcl_, const Eigen::VectorXd& rcu_);
  void Allocate();
  void ZeroOffRows();
  void ColdStart();
  void WarmStartPoint(const Eigen::VectorXd& x_un, const Eigen::VectorXd* y_un);
};

void IpmSolver::Workspace::Classify(const QpProblem& p) {
  kind.assign(m, kFree);
  has_l.assign(m, 0);
  has_u.assign(m, 0);
  bound_col.assign(m, -1);
  bound_a.assign(m, 0.0);
  std::vector<int> count(m, 0);
  const int* outer = A0.outerIndexPtr();
  const int* inner = A0.innerIndexPtr();
  for (int j = 0; j < n; ++j) {
    for (int k = outer[j]; k < outer[j + 1]; ++k) {
      ++count[inner[k]];
      bound_col[inner[k]] = j;
    }
  }
  n_ineq_sides = 0;
  for (int i = 0; i < m; ++i) {
    const bool lo = p.l[i] > -kNoBound;
    const bool up = p.u[i] < kNoBound;
    if (lo && up && p.l[i] == p.u[i]) {
      kind[i] = kEquality;
    } else if (!lo && !up) {
      kind[i] = kFree;
    } else if (count[i] == 0) {
      kind[i] = kGeneral;  // An empty row with a bound: 0 ∈ [l, u] or infeasible.
    } else {
      kind[i] = count[i] == 1 ? kBound : kGeneral;
    }
    if (kind[i] == kBound || kind[i] == kGeneral) {
      has_l[i] = lo;
      has_u[i] = up;
      n_ineq_sides += (lo ? 1 : 0) + (up ? 1 : 0);
    }
    if (kind[i] != kBound) bound_col[i] = -1;
  }
  // As runs of consecutive rows, so that the loops stay direct (the stage-wise
  // builders put the dynamics rows first: one run of each).
  const auto runs = [this](std::vector<RowRun>* r, auto&& in) {
    r->clear();
    for (int i = 0; i < m; ++i) {
      if (!in(i)) continue;
      if (r->empty() || r->back().end != i) r->push_back({i, i});
      r->back().end = i + 1;
    }
  };
  runs(&ineq_runs, [this](int i) { return kind[i] == kBound || kind[i] == kGeneral; });
  runs(&eq_runs, [this](int i) { return kind[i] == kEquality; });
}

// Ruiz equilibration with cost scaling, `iterations` passes, each a sweep over P's and
// A's values that scales them and takes the norms the next pass needs. Pass t scales
// column j by d_j and row i by e_i, from the column norms (of P and A) and row norms (of
// A) after pass t − 1, then P by the cost scaling γ_t = 1 / max(mean column norm of P,
// ‖q‖∞). γ_t is known only at the pass's end: it is applied to P's values as the next
// pass (or the end) scales them, and to P's column norms as a factor, since
// max_k fl(γ|v_k|) = fl(γ max_k |v_k|) (rounding is monotone). The same products on
// each value in the same order as scaling and measuring in separate sweeps (the same
// bytes: checked on the 187 problems of the benchmark sets).
void IpmSolver::Workspace::Scale(int iterations) {
  P = P0;
  A = A0;
  D.setOnes(n);
  E.setOnes(m);
  c = 1.0;
  Eigen::VectorXd dn(n), em(m);
  // Per column j: the largest |P| and |A| (P's before its γ), per row: the largest |A|.
  Eigen::VectorXd p_max = Eigen::VectorXd::Zero(n), a_max = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd row_max = Eigen::VectorXd::Zero(m);
  // The sweeps' lambdas take plain pointers by value (3 % fewer instructions in Scale on
  // the scaling family's nx = 16, nu = 2, p = 100 QP than references to the vectors).
  double* const pv = P.valuePtr();
  double* const av = A.valuePtr();
  const int* const p_outer = P.outerIndexPtr();
  const int* const p_inner = P.innerIndexPtr();
  const int* const a_outer = A.outerIndexPtr();
  const int* const a_inner = A.innerIndexPtr();
  double* const rmax = row_max.data();
  const double* const dnv = dn.data();
  const double* const emv = em.data();
  // |A|'s entry k, its row's maximum updated.
  const auto a_abs = [av, a_inner, rmax](int k) {
    const double v = std::abs(av[k]);
    double& r = rmax[a_inner[k]];
    r = std::max(r, v);
    return v;
  };
  for (int j = 0; j < n; ++j) {
    p_max[j] =
        MaxOver(p_outer[j], p_outer[j + 1], [pv](int k) { return std::abs(pv[k]); });
    a_max[j] = MaxOver(a_outer[j], a_outer[j + 1], a_abs);
  }
  Eigen::VectorXd qs = q;
  // The previous pass's γ, not yet applied to P's values (1 before the first: ×1 is
  // exact).
  double gamma = 1.0;
  for (int it = 0; it < iterations; ++it) {
    for (int j = 0; j < n; ++j) {
      dn[j] = 1.0 / std::sqrt(LimitScaling(std::max(gamma * p_max[j], a_max[j])));
    }
    for (int i = 0; i < m; ++i) em[i] = 1.0 / std::sqrt(LimitScaling(row_max[i]));
    row_max.setZero();
    double mean = 0.0;
    for (int j = 0; j < n; ++j) {
      const double dj = dnv[j];
      p_max[j] =
          MaxOver(p_outer[j], p_outer[j + 1], [pv, p_inner, dnv, gamma, dj](int k) {
            double v = pv[k] * gamma;
            v *= dnv[p_inner[k]] * dj;
            pv[k] = v;
            return std::abs(v);
          });
      mean += p_max[j];
      a_max[j] =
          MaxOver(a_outer[j], a_outer[j + 1], [av, a_inner, emv, dj, &a_abs](int k) {
            av[k] *= emv[a_inner[k]] * dj;
            return a_abs(k);
          });
    }
    qs.array() *= dn.array();
    D.array() *= dn.array();
    E.array() *= em.array();
    mean = n > 0 ? mean / n : 0.0;
    const double qn = n > 0 ? qs.lpNorm<Eigen::Infinity>() : 0.0;
    gamma = 1.0 / LimitScaling(std::max(mean, qn));
    qs *= gamma;
    c *= gamma;
  }
  if (iterations > 0) {
    const int nnz = static_cast<int>(P.nonZeros());
    for (int k = 0; k < nnz; ++k) pv[k] *= gamma;
  }
}

void IpmSolver::Workspace::ScaleVectors(const QpProblem& p) {
  q = c * D.cwiseProduct(p.q);
  for (int i = 0; i < m; ++i) {
    l[i] = p.l[i] <= -kNoBound ? -kInf : E[i] * p.l[i];
    u[i] = p.u[i] >= kNoBound ? kInf : E[i] * p.u[i];
  }
  for (int i = 0; i < m; ++i) {
    if (kind[i] != kBound) continue;
    bound_a[i] = 0.0;
  }
  const int* outer = A.outerIndexPtr();
  const int* inner = A.innerIndexPtr();
  for (int j = 0; j < n; ++j) {
    for (int k = outer[j]; k < outer[j + 1]; ++k) {
      if (kind[inner[k]] == kBound) bound_a[inner[k]] = A.valuePtr()[k];
    }
  }
}

void IpmSolver::Workspace::KktIndices() {
  kidx.assign(m, -1);
  nk = n;
  for (int i = 0; i < m; ++i) {
    if (kind[i] == kEquality || kind[i] == kGeneral) kidx[i] = nk++;
  }
}

void IpmSolver::Workspace::BuildKkt() {
  KktIndices();
  std::vector<Eigen::Triplet<double, int>> t;
  t.reserve(P.nonZeros() + 2 * A.nonZeros() + nk);
  for (int j = 0; j < n; ++j) {
    for (SparseMatrixd::InnerIterator it(P, j); it; ++it)
      t.emplace_back(it.row(), j, 1.0);
    for (SparseMatrixd::InnerIterator it(A, j); it; ++it) {
      const int r = kidx[it.row()];
      if (r < 0) continue;
      t.emplace_back(r, j, 1.0);
      t.emplace_back(j, r, 1.0);
    }
  }
  for (int k = 0; k < nk; ++k) t.emplace_back(k, k, 1.0);
  SparseMatrixd K(nk, nk);
  K.setFromTriplets(t.begin(), t.end());
  K.makeCompressed();
  kp.assign(K.outerIndexPtr(), K.outerIndexPtr() + nk + 1);
  ki.assign(K.innerIndexPtr(), K.innerIndexPtr() + K.nonZeros());
  if (ki.empty()) ki.push_back(0);
  kx.assign(ki.size(), 0.0);
  p_pos.assign(P.nonZeros(), -1);
  a_pos.assign(A.nonZeros(), -1);
  at_pos.assign(A.nonZeros(), -1);
  diag.assign(nk, -1);
  for (int j = 0; j < n; ++j) {
    for (int k = P.outerIndexPtr()[j]; k < P.outerIndexPtr()[j + 1]; ++k)
      p_pos[k] = FindEntry(kp, ki, P.innerIndexPtr()[k], j);
    for (int k = A.outerIndexPtr()[j]; k < A.outerIndexPtr()[j + 1]; ++k) {
      const int r = kidx[A.innerIndexPtr()[k]];
      if (r < 0) continue;
      a_pos[k] = FindEntry(kp, ki, r, j);
      at_pos[k] = FindEntry(kp, ki, j, r);
    }
  }
  for (int k = 0; k < nk; ++k) diag[k] = FindEntry(kp, ki, k, k);
}

// The convexity test of the seam's definition (ConvexityShift): P + shift·I ≻ 0, by
// the inertia of [P + shift·I, 0; 0, −I] on K's pattern (Sylvester), or by a dense
// Cholesky factor: of all of it on the dense path, of each stage's block on the Riccati
// path (CholeskyLower; P is block diagonal there).
bool IpmSolver::Workspace::CheckConvex() {
  const double shift = ConvexityShift(QpMatrix(P0));
  if (dense) {
    Eigen::MatrixXd S = Eigen::MatrixXd(P0);
    S.diagonal().array() += shift;
    Eigen::LLT<Eigen::MatrixXd> chol(S);
    return chol.info() == Eigen::Success;
  }
  if (normal) {
    SparseMatrixd S = P0;
    SparseMatrixd I(n, n);
    I.setIdentity();
    S += shift * I;
    Eigen::CholmodSupernodalLLT<SparseMatrixd, Eigen::Lower> pc(S);
    return pc.info() == Eigen::Success;
  }
  if (riccati) {  // P is block diagonal over the stages.
    for (const Stage& s : st) {
      if (s.d == 0) continue;
      Eigen::MatrixXd B0 = Eigen::MatrixXd::Identity(s.d, s.d) * shift;
      for (int a = 0; a < s.d; ++a) {
        for (SparseMatrixd::InnerIterator it(P0, s.vars[a]); it; ++it)
          B0(stage_map.var_local[it.row()], a) += it.value();
      }
      if (!CholeskyLower(B0.data(), s.d, s.d)) return false;
    }
    return true;
  }
  std::fill(kx.begin(), kx.end(), 0.0);
  for (int k = 0; k < P0.nonZeros(); ++k) kx[p_pos[k]] += P0.valuePtr()[k];
  for (int j = 0; j < n; ++j) kx[diag[j]] += shift;
  for (int k = n; k < nk; ++k) kx[diag[k]] = -1.0;
  if (!ldl.Numeric(kp, ki, kx, &ldl_factor)) return false;
  return ldl_factor.PositivePivots() == n;
}

void IpmSolver::Workspace::Allocate() {
  for (Eigen::VectorXd* v : {&x, &tmp_n, &px, &aty, &rd, &rhs_x, &dx, &fallback_x}) {
    v->setZero(n);
  }
  for (Eigen::VectorXd* v :
       {&y,     &sl,    &su,    &zl,  &zu,     &ax,    &yfull,     &rp,
        &rl,    &ru,    &theta, &gl,  &gu,     &cvec,  &rhs_e,     &t_m,
        &dyw,   &adx,   &dzl,   &dzu, &dsl,    &dsu,   &dzl_a,     &dzu_a,
        &dsl_a, &dsu_a, &rcl,   &rcu, &step_y, &tmp_m, &fallback_y}) {
    v->setZero(m);
  }
  sol.setZero(nk);
  kres.setZero(nk);
  ref.setZero(nk);
}

bool IpmSolver::Workspace::Factor() {
  ++factorizations;
  if (dense) {
    N = Pd;
    N.diagonal().array() += rho;
    for (int i = 0; i < m; ++i) {
      if (kind[i] == kBound)
        N(bound_col[i], bound_col[i]) += theta[i] * bound_a[i] * bound_a[i];
    }
    for (size_t r = 0; r < dense_rows.size(); ++r) {
      const int i = dense_rows[r];
      const double w = kind[i] == kEquality ? 1.0 / DeltaEq() : theta[i];
      B.row(static_cast<Eigen::Index>(r)) = std::sqrt(w) * Ad.row(i);
    }
    if (!dense_rows.empty()) N.selfadjointView<Eigen::Lower>().rankUpdate(B.transpose());
    llt.compute(N);
    return llt.info() == Eigen::Success;
  }
  if (normal) {
    AssembleNormal();
    chol.factorize(Ns);
    return chol.info() == Eigen::Success;
  }
  if (riccati) {
    factor_unused = true;
    return FactorRiccati();
  }
  FillKkt();
  if (!ldl.Numeric(kp, ki, kx, &ldl_factor)) return false;
  return ldl_factor.PositivePivots() == n;  // Quasi-definite: n positive pivots.
}

void IpmSolver::Workspace::FillKkt() {
  std::fill(kx.begin(), kx.end(), 0.0);
  for (int k = 0; k < P.nonZeros(); ++k) kx[p_pos[k]] += P.valuePtr()[k];
  for (int j = 0; j < n; ++j) kx[diag[j]] += rho;
  for (int i = 0; i < m; ++i) {
    if (kind[i] == kBound) kx[diag[bound_col[i]]] += theta[i] * bound_a[i] * bound_a[i];
  }
  for (int k = 0; k < A.nonZeros(); ++k) {
    if (a_pos[k] < 0) continue;
    kx[a_pos[k]] = A.valuePtr()[k];
    kx[at_pos[k]] = A.valuePtr()[k];
  }
  for (int i = 0; i < m; ++i) {
    if (kidx[i] < 0) continue;
    kx[diag[kidx[i]]] = kind[i] == kEquality ? -DeltaEq() : -1.0 / theta[i];
  }
}

void IpmSolver::Workspace::AssembleNormal() {
  for (size_t r = 0; r < dense_rows.size(); ++r) {
    const int i = dense_rows[r];
    row_weight[static_cast<Eigen::Index>(r)] =
        std::sqrt(kind[i] == kEquality ? 1.0 / DeltaEq() : theta[i]);
  }
  Bw = Bs;
  for (int k = 0; k < Bw.nonZeros(); ++k)
    Bw.valuePtr()[k] *= row_weight[Bw.innerIndexPtr()[k]];
  for (int j = 0; j < n; ++j) Dg.valuePtr()[j] = rho;
  for (int i = 0; i < m; ++i) {
    if (kind[i] == kBound)
      Dg.valuePtr()[bound_col[i]] += theta[i] * bound_a[i] * bound_a[i];
  }
  const SparseMatrixd bt = Bw.transpose();
  Ns = bt * Bw;
  Ns += P;
  Ns += Dg;
  Ns.makeCompressed();
}

void IpmSolver::Workspace::ChooseEngine() {
  normal = false;
  const double kkt_flops = ldl.Flops();
  if (!(kkt_flops > kNormalMinFlops)) return;
  std::vector<int> row_count(m, 0);
  for (int k = 0; k < A.nonZeros(); ++k) ++row_count[A.innerIndexPtr()[k]];
  double entries = P.nonZeros() + n;
  dense_rows.clear();
  for (int i = 0; i < m; ++i) {
    if (kind[i] != kEquality && kind[i] != kGeneral) continue;
    dense_rows.push_back(i);
    entries += static_cast<double>(row_count[i]) * row_count[i];
  }
  if (entries > kNormalMaxEntries) return;
  if (SetupNormal() && normal_flops < kNormalFlopRatio * kkt_flops) normal = true;
}

bool IpmSolver::Workspace::SetupNormal() {
  dense_rows.clear();
  for (int i = 0; i < m; ++i) {
    if (kind[i] == kEquality || kind[i] == kGeneral) dense_rows.push_back(i);
  }
  std::vector<Eigen::Triplet<double, int>> t;
  std::vector<int> position(m, -1);
  for (size_t r = 0; r < dense_rows.size(); ++r)
    position[dense_rows[r]] = static_cast<int>(r);
  for (int j = 0; j < n; ++j) {
    for (SparseMatrixd::InnerIterator it(A, j); it; ++it) {
      if (position[it.row()] >= 0) t.emplace_back(position[it.row()], j, it.value());
    }
  }
  Bs.resize(static_cast<Eigen::Index>(dense_rows.size()), n);
  Bs.setFromTriplets(t.begin(), t.end());
  Bs.makeCompressed();
  row_weight.setOnes(static_cast<Eigen::Index>(dense_rows.size()));
  Dg.resize(n, n);
  Dg.setIdentity();
  Dg.makeCompressed();
  theta.setOnes(m);
  rho = kRhoInit;
  delta = kDeltaInit;
  AssembleNormal();
  chol.analyzePattern(Ns);
  normal_flops = chol.cholmod().fl;
  return chol.info() == Eigen::Success;
}

void IpmSolver::Workspace::BuildStages(const QpStageStructure& ss) {
  const int stages = ss.num_stages();
  st.clear();
  st.resize(stages);  // Default-constructed in place: an LLT is not copied.
  stage_map.row_pos.assign(m, -1);
  for (int k = 0; k < stages; ++k) {
    Stage& s = st[k];
    s.nx = ss.nx[k];
    s.nu = ss.nu[k];
    s.d = s.nx + s.nu;
    for (int i = 0; i < s.nx; ++i) s.vars.push_back(ss.x_offset[k] + i);
    for (int i = 0; i < s.nu; ++i) s.vars.push_back(ss.u_offset[k] + i);
  }
  for (int i = 0; i < m; ++i) {
    if (stage_map.is_dynamics[i] || (kind[i] != kEquality && kind[i] != kGeneral))
      continue;
    Stage& s = st[std::max(stage_map.row_stage[i], 0)];
    stage_map.row_pos[i] = static_cast<int>(s.rows.size());
    s.rows.push_back(i);
  }
  for (int k = 0; k < stages; ++k) {
    Stage& s = st[k];
    const int nr = static_cast<int>(s.rows.size());
    s.weight.setZero(nr);
    s.reps.reserve(nr);
    s.group.assign(nr, 0);
    for (Eigen::VectorXd* v : {&s.gw, &s.gv, &s.gr}) v->setZero(nr);
    if (k + 1 < stages) {
      s.dyn_row = ss.dynamics_row[k];
      s.ndyn = ss.nx[k + 1];
      for (int i = 0; i < s.ndyn; ++i) s.dyn_kkt.push_back(kidx[s.dyn_row + i]);
    }
    s.M.setZero(s.ndyn);
    for (Eigen::VectorXd* v : {&s.r, &s.wv, &s.hd, &s.rv, &s.rk}) v->setZero(s.d);
    s.p.setZero(s.nx);
    s.y.setZero(s.nu);
    for (Eigen::VectorXd* v : {&s.c, &s.t, &s.lam, &s.gd}) v->setZero(s.ndyn);
  }
  // The blocks' views, stage after stage in one zeroed arena, each on its own cache
  // lines: H (d × d), C (d × rows), Gm (d × ndyn), Pk (nx × nx), Wt (nx × nu).
  const auto blocks = [](const Stage& s) {
    const Eigen::Index d = s.d, nx = s.nx;
    return std::array<std::pair<Eigen::Index, Eigen::Index>, 5>{
        {{d, d},
         {d, static_cast<Eigen::Index>(s.rows.size())},
         {d, s.ndyn},
         {nx, nx},
         {nx, s.nu}}};
  };
  Eigen::Index total = 0;
  for (const Stage& s : st) {
    for (const auto& [r, c] : blocks(s)) total += BlockSize(r, c);
  }
  stage_blocks = AllocateBlocks(static_cast<size_t>(total));
  double* next_block = stage_blocks.get();
  std::fill(next_block, next_block + total, 0.0);
  for (Stage& s : st) {
    Eigen::Map<Eigen::MatrixXd>* views[] = {&s.H, &s.C, &s.Gm, &s.Pk, &s.Wt};
    const auto sizes = blocks(s);
    for (int b = 0; b < 5; ++b) {
      const auto [r, c] = sizes[b];
      new (views[b]) Eigen::Map<Eigen::MatrixXd>(next_block, r, c);  // Re-seated.
      next_block += BlockSize(r, c);
    }
  }
  Eigen::Index d_max = 0, cols_max = 0;
  for (const Stage& s : st) {
    d_max = std::max(d_max, static_cast<Eigen::Index>(s.d));
    cols_max = std::max(cols_max, static_cast<Eigen::Index>(s.rows.size() + s.ndyn));
  }
  cw.setZero(d_max, cols_max);
  StageValues();
}

void IpmSolver::Workspace::StageValues() {
  for (Stage& s : st) {
    s.hb_row.clear();  // Capacity kept: a values-only update does not allocate here.
    s.hb_col.clear();
    s.hb_val.clear();
    s.C.setZero();
    s.Gm.setZero();
    s.M.setZero();
  }
  const std::vector<int>& vs = stage_map.var_stage;
  const std::vector<int>& vl = stage_map.var_local;
  for (int j = 0; j < n; ++j) {
    Stage& s = st[vs[j]];
    const int a = vl[j];
    for (SparseMatrixd::InnerIterator it(P, j); it; ++it) {
      // One entry per (row, column): P has no duplicates and the stages do not overlap.
      s.hb_row.push_back(vl[it.row()]);
      s.hb_col.push_back(a);
      s.hb_val.push_back(it.value());
    }
    for (SparseMatrixd::InnerIterator it(A, j); it; ++it) {
      const int r = static_cast<int>(it.row());
      if (stage_map.is_dynamics[r]) {
        Stage& sd = st[stage_map.row_stage[r]];
        const int local = r - sd.dyn_row;
        if (&sd == &s) {
          sd.Gm(a, local) = it.value();
        } else if (a == local) {
          sd.M[local] = it.value();  // Else a zero off the diagonal (checked).
        }
      } else if (stage_map.row_pos[r] >= 0) {
        st[std::max(stage_map.row_stage[r], 0)].C(a, stage_map.row_pos[r]) = it.value();
      }
    }
  }
  for (Stage& s : st) {
    s.GroupRows();
    for (int i = 0; i < s.ndyn; ++i) s.Gm.col(i) /= s.M[i];
  }
}

void IpmSolver::Workspace::Stage::GroupRows() {
  reps.clear();
  for (int e = 0; e < static_cast<int>(rows.size()); ++e) {
    int g = 0;
    const int groups = static_cast<int>(reps.size());
    while (g < groups && !(C.col(reps[g]) == C.col(e))) ++g;
    if (g == groups) reps.push_back(e);
    group[e] = g;
  }
  // reps[g] ≥ g, increasing: column reps[g] is still the row's when it moves to g.
  for (size_t g = 0; g < reps.size(); ++g) C.col(g) = C.col(reps[g]);
}

void IpmSolver::Workspace::Stage::HbMultiplyAdd(const double* w, double* y) const {
  const size_t ne = hb_val.size();
  for (size_t e = 0; e < ne; ++e) y[hb_row[e]] += hb_val[e] * w[hb_col[e]];
}

void IpmSolver::Workspace::Stage::GroupDots(const double* w) {
  ColumnDots(C.data(), d, d, static_cast<int>(reps.size()), w, gv.data());
}

// The backward recursion of the file comment: H_k with the stage's bounds, rows and the
// dynamics k → k+1 eliminated; a factor that is not positive definite means K lost the
// inertia of the step (as a wrong pivot count of the LDLᵀ).
bool IpmSolver::Workspace::FactorRiccati() {
  const double de = DeltaEq();
  for (Stage& s : st) s.hd.setConstant(rho);
  for (int i = 0; i < m; ++i) {
    if (kind[i] != kBound) continue;
    const int j = bound_col[i];
    st[stage_map.var_stage[j]].hd[stage_map.var_local[j]] +=
        theta[i] * bound_a[i] * bound_a[i];
  }
  for (int k = static_cast<int>(st.size()) - 1; k >= 0; --k) {
    Stage& s = st[k];
    const int nx = s.nx, nu = s.nu, d = s.d;
    // H_k = H_b: in the recursion's pass, one sweep over the stages. Only its lower
    // triangle is read and written below, so only that is set.
    double* h = s.H.data();
    for (int j = 0; j < d; ++j) std::fill(h + j + j * d, h + (j + 1) * d, 0.0);
    for (size_t e = 0; e < s.hb_val.size(); ++e) {
      if (s.hb_row[e] >= s.hb_col[e]) h[s.hb_row[e] + s.hb_col[e] * d] = s.hb_val[e];
    }
    s.H.diagonal() += s.hd;
    const int nr = static_cast<int>(s.rows.size());
    for (int e = 0; e < nr; ++e) {
      s.weight[e] = kind[s.rows[e]] == kEquality ? 1.0 / de : theta[s.rows[e]];
    }
    const int ng = static_cast<int>(s.reps.size());
    s.gw.head(ng).setZero();
    for (int e = 0; e < nr; ++e) s.gw[s.group[e]] += s.weight[e];
    for (int g = 0; g < ng; ++g) {
      cw.col(g).head(d) = std::sqrt(s.gw[g]) * s.C.col(g);
    }
    if (s.ndyn > 0) {
      // G_kᵀM_k⁻¹P_{k+1}M_k⁻¹G_k = VVᵀ, V = G_kᵀM_k⁻¹L_{k+1} (stage k + 1's factor).
      const Stage& next = st[k + 1];
      MultiplyByLower(s.Gm.data(), d, d, next.H.data(), next.d, next.nx,
                      cw.data() + ng * cw.rows(), static_cast<int>(cw.rows()));
    }
    AddGramLower(h, d, d, cw.data(), static_cast<int>(cw.rows()), ng + s.ndyn);
    if (nu > 0) {
      double* lu = h + nx + nx * d;
      if (!CholeskyLower(lu, d, nu)) return false;
      // Wᵀ = H_xu L_u⁻ᵀ, column t at a time: (H_xu(:, t) − Σ_{c<t} Wᵀ(:, c) L_u(t, c)) /
      // L_u(t, t), H_xu(:, t) being row t of the ux block.
      double* wt = s.Wt.data();
      for (int t = 0; t < nu; ++t) {
        double* col = wt + t * nx;
        for (int a = 0; a < nx; ++a) col[a] = h[nx + t + a * d];
        for (int c = 0; c < t; ++c) {
          const double f = lu[t + c * d];
          if (f != 0.0) Axpy(-f, wt + c * nx, nx, col);
        }
        const double inv = 1.0 / lu[t + t * d];
        for (int a = 0; a < nx; ++a) col[a] *= inv;
      }
    }
    if (nx > 0) {
      if (nu > 0) SubtractGramLower(h, d, nx, s.Wt.data(), nx, nu);  // P_k = H_xx − WᵀW.
      if (k > 0) {  // Stage 0's P is not multiplied (no dynamics into it).
        for (int j = 0; j < nx; ++j) {
          for (int i = j; i < nx; ++i) s.Pk(i, j) = s.Pk(j, i) = h[i + j * d];
        }
      }
      if (!CholeskyLower(h, d, nx)) return false;
    }
  }
  return true;
}

// K⁻¹b by the recursion (b in KKT order, overwritten): the stage's general and equality
// rows folded into its right-hand side, the backward pass for p_k, the forward pass for
// x_k, u_k and λ_k, then the eliminated rows' multipliers.
void IpmSolver::Workspace::SolveRiccati(Eigen::VectorXd* bp) {
  Eigen::VectorXd& b = *bp;
  const int last = static_cast<int>(st.size()) - 1;
  // One pass over the stages each way: stage k reads its part of b in the backward
  // pass and writes its part of the solution in the forward one (b's entries are each
  // one stage's, and the backward pass has read all of them before the first write).
  for (int k = last; k >= 0; --k) {
    Stage& s = st[k];
    const int nx = s.nx, nu = s.nu, d = s.d;
    const double* h = s.H.data();
    for (int a = 0; a < d; ++a) s.r[a] = b[s.vars[a]];
    const int ng = static_cast<int>(s.reps.size());
    s.gv.head(ng).setZero();
    for (size_t e = 0; e < s.rows.size(); ++e) {
      s.gv[s.group[e]] += s.weight[static_cast<Eigen::Index>(e)] * b[kidx[s.rows[e]]];
    }
    MultiplyAdd(s.C.data(), d, d, ng, s.gv.data(), s.r.data());
    if (s.ndyn > 0) {  // r_k −= G_kᵀM_k⁻¹(p_{k+1} − P_{k+1}c), c = M_k⁻¹e_k.
      const Stage& next = st[k + 1];
      for (int i = 0; i < s.ndyn; ++i) s.c[i] = b[s.dyn_kkt[i]] / s.M[i];
      s.t = -next.p;
      MultiplyAdd(next.Pk.data(), s.ndyn, s.ndyn, s.ndyn, s.c.data(), s.t.data());
      MultiplyAdd(s.Gm.data(), d, d, s.ndyn, s.t.data(), s.r.data());
    }
    if (nu > 0) {
      s.y = s.r.tail(nu);
      LowerSolve(h + nx + nx * d, d, nu, s.y.data());
    }
    s.p.setZero();  // p = r_x − Wᵀy.
    MultiplyAdd(s.Wt.data(), nx, nx, nu, s.y.data(), s.p.data());
    for (int a = 0; a < nx; ++a) s.p[a] = s.r[a] - s.p[a];
  }
  if (st[0].nx > 0) {
    st[0].wv.head(st[0].nx) = st[0].p;
    CholeskySolve(st[0].H.data(), st[0].d, st[0].nx, st[0].wv.data());
  }
  for (int k = 0; k <= last; ++k) {
    Stage& s = st[k];
    const int nx = s.nx, nu = s.nu, d = s.d;
    const double* h = s.H.data();
    if (nu > 0) {  // u_k = L_u⁻ᵀ(y − W x_k).
      double* u = s.wv.data() + nx;
      ColumnDots(s.Wt.data(), nx, nx, nu, s.wv.data(), u);
      for (int i = 0; i < nu; ++i) u[i] = s.y[i] - u[i];
      LowerTransposeSolve(h + nx + nx * d, d, nu, u);
    }
    if (s.ndyn > 0) {  // x_{k+1} = c − M⁻¹G_k w_k, λ_k = M⁻¹(p_{k+1} − P_{k+1}x_{k+1}).
      Stage& next = st[k + 1];
      ColumnDots(s.Gm.data(), d, d, s.ndyn, s.wv.data(), next.wv.data());
      for (int i = 0; i < s.ndyn; ++i) next.wv[i] = s.c[i] - next.wv[i];
      s.lam.setZero();
      MultiplyAdd(next.Pk.data(), s.ndyn, s.ndyn, s.ndyn, next.wv.data(), s.lam.data());
      s.lam = (next.p - s.lam).cwiseQuotient(s.M);
    }
    // Stage k is final: its x_k, u_k, λ_k and the multipliers of its rows.
    for (int a = 0; a < d; ++a) b[s.vars[a]] = s.wv[a];
    for (int i = 0; i < s.ndyn; ++i) b[s.dyn_kkt[i]] = s.lam[i];
    s.GroupDots(s.wv.data());
    for (size_t e = 0; e < s.rows.size(); ++e) {
      double& v = b[kidx[s.rows[e]]];
      v = s.weight[static_cast<Eigen::Index>(e)] * (s.gv[s.group[e]] - v);
    }
  }
}

// The Riccati engine's K by blocks: per stage H_b + diag(hd) on [x; u], the stage's rows
// C with −1/weight on their diagonal, the dynamics [G_k, M_k] with 0 on theirs (FillKkt's
// K but for that 0, where the sparse engines put −δ).
void IpmSolver::Workspace::RiccatiResidual(const Eigen::VectorXd& v,
                                           const Eigen::VectorXd& b,
                                           Eigen::VectorXd* rp) {
  Eigen::VectorXd& r = *rp;
  r = b;
  for (size_t k = 0; k < st.size(); ++k) {
    Stage& s = st[k];
    const int d = s.d;
    for (int a = 0; a < d; ++a) s.rv[a] = v[s.vars[a]];
    s.rk = s.hd.cwiseProduct(s.rv);
    s.HbMultiplyAdd(s.rv.data(), s.rk.data());
    const int ng = static_cast<int>(s.reps.size());
    s.GroupDots(s.rv.data());
    s.gr.head(ng).setZero();
    for (size_t e = 0; e < s.rows.size(); ++e) {
      const int ki_row = kidx[s.rows[e]];
      const double vr = v[ki_row];
      s.gr[s.group[e]] += vr;
      r[ki_row] -= s.gv[s.group[e]] - vr / s.weight[static_cast<Eigen::Index>(e)];
    }
    MultiplyAdd(s.C.data(), d, d, ng, s.gr.data(), s.rk.data());
    if (s.ndyn > 0) {
      const Stage& next = st[k + 1];
      // G_k = M_k G_mᵀ: G_k v = M_k (G_mᵀv), G_kᵀλ = G_m (M_k λ).
      ColumnDots(s.Gm.data(), d, d, s.ndyn, s.rv.data(), s.gd.data());
      for (int i = 0; i < s.ndyn; ++i) {
        const double lv = v[s.dyn_kkt[i]];
        s.t[i] = s.M[i] * lv;
        r[s.dyn_kkt[i]] -= s.M[i] * (s.gd[i] + v[next.vars[i]]);
        r[next.vars[i]] -= s.t[i];
      }
      MultiplyAdd(s.Gm.data(), d, d, s.ndyn, s.t.data(), s.rk.data());
    }
    for (int a = 0; a < d; ++a) r[s.vars[a]] -= s.rk[a];
  }
}

void IpmSolver::Workspace::RiccatiRowProducts() {
  for (int i = 0; i < m; ++i) {
    if (kind[i] == kBound) adx[i] = bound_a[i] * dx[bound_col[i]];
  }
  for (Stage& s : st) {
    for (int a = 0; a < s.d; ++a) s.rv[a] = dx[s.vars[a]];
    s.GroupDots(s.rv.data());
    for (size_t e = 0; e < s.rows.size(); ++e) adx[s.rows[e]] = s.gv[s.group[e]];
  }
}

// Solves K [dx; dy_e; dw_g] = [rhs_x − Σ_b a c; rhs_e; −c/Θ] (sparse) or its normal
// equations (dense); then dyw holds dy on equality rows and dw = Θ a dx + c on
// inequality rows.
void IpmSolver::Workspace::SolveNewton() {
  if (dense || normal) {
    for (int i = 0; i < m; ++i) {
      t_m[i] = kind[i] == kEquality                         ? rhs_e[i] / DeltaEq()
               : (kind[i] == kBound || kind[i] == kGeneral) ? -cvec[i]
                                                            : 0.0;
    }
    MultiplyTransposed(A, t_m, &tmp_n);
    dx = rhs_x + tmp_n;
    if (dense) {
      llt.solveInPlace(dx);
    } else {
      const Eigen::VectorXd b = dx;
      dx = chol.solve(b);
      for (int it = 0; it < 2; ++it) {  // Refinement on the normal equations.
        const Eigen::VectorXd r = b - Ns * dx;
        if (!(r.lpNorm<Eigen::Infinity>() > 1e-14 * (1.0 + b.lpNorm<Eigen::Infinity>())))
          break;
        dx += chol.solve(r);
      }
    }
    Multiply(A, dx, &adx);
    for (int i = 0; i < m; ++i) {
      if (kind[i] == kEquality) {
        dyw[i] = (adx[i] - rhs_e[i]) / DeltaEq();
      } else if (kind[i] == kBound || kind[i] == kGeneral) {
        dyw[i] = theta[i] * adx[i] + cvec[i];
      } else {
        dyw[i] = 0.0;
      }
    }
    return;
  }
  Eigen::VectorXd& b = kres;
  b.head(n) = rhs_x;  // − Σ_b a c over the bound rows: one nonzero each.
  for (int i = 0; i < m; ++i) {
    if (kind[i] == kBound) b[bound_col[i]] -= bound_a[i] * cvec[i];
  }
  for (int i = 0; i < m; ++i) {
    if (kidx[i] < 0) continue;
    b[kidx[i]] = kind[i] == kEquality ? rhs_e[i] : -cvec[i] / theta[i];
  }
  sol = b;
  if (riccati) {
    SolveRiccati(&sol);
  } else {
    ldl.Solve(ldl_factor, sol.data());
  }
  // Iterative refinement against K itself (rounding of the factorization). The Riccati
  // engine checks the residual of the first solve with a factorization, and of the later
  // ones (the corrector's) only if the first needed refinement: the recursion's rounding
  // is the factor's, whatever the right-hand side, and the check costs about a tenth of
  // the solve (docs/qp-backends.md has the figures).
  Eigen::VectorXd& r = ref;
  const bool first_solve = riccati && factor_unused;
  const bool check = !riccati || first_solve || first_solve_refined;
  if (first_solve) {
    factor_unused = false;
    first_solve_refined = false;
  }
  for (int it = 0; check && it < kRefinements; ++it) {
    if (riccati) {
      RiccatiResidual(sol, b, &r);
    } else {
      r = b;
      for (int j = 0; j < nk; ++j) {
        const double sj = sol[j];
        for (int k = kp[j]; k < kp[j + 1]; ++k) r[ki[k]] -= kx[k] * sj;
      }
    }
    const double rn = r.lpNorm<Eigen::Infinity>();
    if (!(rn > 1e-14 * (1.0 + b.lpNorm<Eigen::Infinity>()))) break;
    if (first_solve) first_solve_refined = true;
    if (riccati) {
      SolveRiccati(&r);
    } else {
      ldl.Solve(ldl_factor, r.data());
    }
    sol += r;
  }
  dx = sol.head(n);
  if (riccati) {
    RiccatiRowProducts();
  } else {
    Multiply(A, dx, &adx);
  }
  for (int i = 0; i < m; ++i) {
    if (kind[i] == kEquality) {
      dyw[i] = sol[kidx[i]];
    } else if (kind[i] == kBound || kind[i] == kGeneral) {
      dyw[i] = theta[i] * adx[i] + cvec[i];
    } else {
      dyw[i] = 0.0;
    }
  }
}

void IpmSolver::Workspace::RiccatiProducts() {
  aty.setZero();
  for (int i = 0; i < m; ++i) {
    ax[i] = 0.0;  // The stages write their rows below.
    if (kind[i] != kBound) continue;
    ax[i] = bound_a[i] * x[bound_col[i]];
    aty[bound_col[i]] += bound_a[i] * yfull[i];
  }
  for (size_t k = 0; k < st.size(); ++k) {
    Stage& s = st[k];
    const int d = s.d;
    for (int a = 0; a < d; ++a) s.rv[a] = x[s.vars[a]];
    s.rk.setZero();
    s.HbMultiplyAdd(s.rv.data(), s.rk.data());
    for (int a = 0; a < d; ++a) px[s.vars[a]] = s.rk[a];
    const int ng = static_cast<int>(s.reps.size());
    s.GroupDots(s.rv.data());
    s.gr.head(ng).setZero();
    for (size_t e = 0; e < s.rows.size(); ++e) {
      ax[s.rows[e]] = s.gv[s.group[e]];
      s.gr[s.group[e]] += yfull[s.rows[e]];
    }
    s.rk.setZero();
    MultiplyAdd(s.C.data(), d, d, ng, s.gr.data(), s.rk.data());
    if (s.ndyn > 0) {  // As in RiccatiResidual: G_k = M_k G_mᵀ.
      const Stage& next = st[k + 1];
      ColumnDots(s.Gm.data(), d, d, s.ndyn, s.rv.data(), s.gd.data());
      for (int i = 0; i < s.ndyn; ++i) {
        const int r = s.dyn_row + i;
        ax[r] = s.M[i] * (s.gd[i] + x[next.vars[i]]);
        s.t[i] = s.M[i] * yfull[r];
        aty[next.vars[i]] += s.t[i];
      }
      MultiplyAdd(s.Gm.data(), d, d, s.ndyn, s.t.data(), s.rk.data());
    }
    for (int a = 0; a < d; ++a) aty[s.vars[a]] += s.rk[a];
  }
}

// Residuals of the KKT conditions at the iterate (scaled): the proximal terms vanish
// at their centres.
void IpmSolver::Workspace::ComputeResiduals() {
  for (int i = 0; i < m; ++i) {
    yfull[i] = kind[i] == kEquality                         ? y[i]
               : (kind[i] == kBound || kind[i] == kGeneral) ? zu[i] - zl[i]
                                                            : 0.0;
  }
  if (riccati) {
    RiccatiProducts();
  } else {
    Multiply(A, x, &ax);
    Multiply(P, x, &px);
    MultiplyTransposed(A, yfull, &aty);
  }
  rd = px + q + aty;
  for (const RowRun& run : eq_runs) {
    for (int i = run.begin; i < run.end; ++i)
      rp[i] = ax[i] - u[i];  // 0 on the others (ZeroOffRows).
  }
  for (const RowRun& run : ineq_runs) {
    for (int i = run.begin; i < run.end; ++i) {
      ru[i] = has_u[i] ? ax[i] + su[i] - u[i] : 0.0;
      rl[i] = has_l[i] ? -ax[i] + sl[i] + l[i] : 0.0;
    }
  }
}

// The entries the iteration's loops over ineq_runs and eq_runs leave alone: 0, as the
// loops over every row made them. Once per solve: a values-only update of l and u can
// change a row's kind (Classify).
void IpmSolver::Workspace::ZeroOffRows() {
  for (int i = 0; i < m; ++i) {
    if (kind[i] != kEquality) rp[i] = 0.0;
    if (kind[i] == kBound || kind[i] == kGeneral) continue;
    gu[i] = gl[i] = theta[i] = cvec[i] = 0.0;
    ru[i] = rl[i] = rcu[i] = rcl[i] = 0.0;
    dzu[i] = dzl[i] = dsu[i] = dsl[i] = 0.0;
  }
}

// From dx, dyw (SolveNewton) and the complementarity right-hand sides: dz, ds per side.
void IpmSolver::Workspace::Recover(const Eigen::VectorXd& rcl_,
                                   const Eigen::VectorXd& rcu_) {
  for (const RowRun& run : ineq_runs) {
    for (int i = run.begin; i < run.end; ++i) {  // 0 on the other rows (ZeroOffRows).
      dzu[i] = dzl[i] = dsu[i] = dsl[i] = 0.0;
      if (has_u[i]) {
        dzu[i] = gu[i] * (adx[i] + ru[i] - rcu_[i] / zu[i]);
        dsu[i] = (-rcu_[i] - su[i] * dzu[i]) / zu[i];
      }
      if (has_l[i]) {
        dzl[i] = gl[i] * (-adx[i] + rl[i] - rcl_[i] / zl[i]);
        dsl[i] = (-rcl_[i] - sl[i] * dzl[i]) / zl[i];
      }
    }
  }
}

void IpmSolver::Workspace::ColdStart() {
  // The minimiser of the regularized QP with quadratic penalties pulling each bounded
  // side to one unit inside (the Newton system at s = z = 1), then Mehrotra's shifts.
  for (int i = 0; i < m; ++i) {
    gu[i] = has_u[i] ? 1.0 / (1.0 + delta) : 0.0;
    gl[i] = has_l[i] ? 1.0 / (1.0 + delta) : 0.0;
    theta[i] = gu[i] + gl[i];
    cvec[i] = -((has_u[i] ? gu[i] * (u[i] - 1.0) : 0.0) +
                (has_l[i] ? gl[i] * (l[i] + 1.0) : 0.0));
    rhs_e[i] = kind[i] == kEquality ? u[i] : 0.0;
  }
  rhs_x = -q;
  x.setZero();
  y.setZero();
  if (Factor()) {
    SolveNewton();
    if (dx.allFinite() && dyw.allFinite()) {
      x = dx;
      for (int i = 0; i < m; ++i) y[i] = kind[i] == kEquality ? dyw[i] : 0.0;
    }
  }
  Multiply(A, x, &ax);
  double smin = kInf;
  double ssum = 0.0;
  for (int i = 0; i < m; ++i) {
    su[i] = has_u[i] ? u[i] - ax[i] : 0.0;
    sl[i] = has_l[i] ? ax[i] - l[i] : 0.0;
    zu[i] = has_u[i] ? 1.0 : 0.0;
    zl[i] = has_l[i] ? 1.0 : 0.0;
    if (has_u[i]) smin = std::min(smin, su[i]);
    if (has_l[i]) smin = std::min(smin, sl[i]);
  }
  if (n_ineq_sides == 0) return;
  const double shift = std::max(-1.5 * smin, 0.0);
  for (int i = 0; i < m; ++i) {
    if (has_u[i]) su[i] = std::max(su[i] + shift, 1e-4);
    if (has_l[i]) sl[i] = std::max(sl[i] + shift, 1e-4);
    ssum += (has_u[i] ? su[i] : 0.0) + (has_l[i] ? sl[i] : 0.0);
  }
  const double zsum = n_ineq_sides;
  const double sz = ssum;  // z = 1.
  const double ds = 0.5 * sz / zsum;
  const double dz = 0.5 * sz / ssum;
  for (int i = 0; i < m; ++i) {
    if (has_u[i]) {
      su[i] += ds;
      zu[i] += dz;
    }
    if (has_l[i]) {
      sl[i] += ds;
      zl[i] += dz;
    }
  }
}

void IpmSolver::Workspace::WarmStartPoint(const Eigen::VectorXd& x_un,
                                          const Eigen::VectorXd* y_un) {
  x = x_un.cwiseQuotient(D);
  Multiply(A, x, &ax);
  for (int i = 0; i < m; ++i) {
    const double yi = y_un != nullptr ? c * (*y_un)[i] / E[i] : 0.0;
    y[i] = kind[i] == kEquality ? yi : 0.0;
    su[i] = has_u[i] ? std::max(u[i] - ax[i], kWarmMargin) : 0.0;
    sl[i] = has_l[i] ? std::max(ax[i] - l[i], kWarmMargin) : 0.0;
    zu[i] = has_u[i] ? std::max(yi, kWarmMargin) : 0.0;
    zl[i] = has_l[i] ? std::max(-yi, kWarmMargin) : 0.0;
  }
}

IpmSolver::IpmSolver() : w_(std::make_unique<Workspace>()) {}
IpmSolver::~IpmSolver() = default;

bool IpmSolver::uses_dense_path() const { return w_->ok && w_->dense; }
bool IpmSolver::uses_normal_equations() const { return w_->ok && w_->normal; }
bool IpmSolver::uses_riccati() const { return w_->ok && w_->riccati; }
int IpmSolver::factorizations() const { return w_->factorizations; }

QpCapability IpmSolver::DoCanSolve(const QpProblem& problem) const {
  // A call on the solver's own copy of the problem (Setup's, whose DoSetup comes next)
  // keeps the Riccati check's work in the workspace; a call on other data writes
  // nothing. The updates clear it, so only a Setup's DoSetup takes it.
  const bool from_setup = &problem == &this->problem();
  if (from_setup) w_->checked = false;
  switch (settings().ipm_engine) {
    case IpmEngine::kRiccati: {
      if (!problem.stages) {
        return {false,
                "ipm: ipm_engine riccati needs a QP with stages (QpProblem::stages)"};
      }
      IpmStageMap map;
      SparseMatrixd P = EngineMatrix(problem.P);
      SparseMatrixd A = EngineMatrix(problem.A);
      std::string why = CheckIpmStages(*problem.stages, P, A, problem.l, problem.u, &map);
      if (!why.empty()) return {false, "ipm: ipm_engine riccati: " + why};
      if (from_setup) {
        Workspace& w = *w_;
        w.checked_P0.swap(P);  // Eigen 3.4's SparseMatrix has no move: std::move copies.
        w.checked_A0.swap(A);
        w.checked_map = std::move(map);
        w.checked = true;
      }
      return {};
    }
    case IpmEngine::kDense:
      if (problem.n() > kDenseMaxN) {
        return {false, "ipm: ipm_engine dense takes at most " +
                           std::to_string(kDenseMaxN) + " variables, the QP has " +
                           std::to_string(problem.n())};
      }
      return {};
    default:
      return {};
  }
}

void IpmSolver::DoSetup() {
  Workspace& w = *w_;
  const QpProblem& p = problem();
  const IpmEngine engine = settings().ipm_engine;
  w.ok = false;
  w.error.clear();
  w.has_previous = false;
  w.user_x = w.user_y = false;
  w.factorizations = 0;
  w.n = p.n();
  w.m = p.m();
  w.normal = false;
  w.riccati = false;
  // The engine (see the file comment): Riccati where the stages fit, else as chosen.
  std::string stage_why = "the QP has no stages";
  if (w.checked) {  // Setup's DoCanSolve checked this problem (ipm_engine riccati).
    w.P0.swap(w.checked_P0);
    w.A0.swap(w.checked_A0);
    SparseMatrixd().swap(w.checked_P0);  // frees the previous set-up's matrices
    SparseMatrixd().swap(w.checked_A0);
    w.stage_map = std::move(w.checked_map);
    w.checked = false;
    stage_why.clear();
  } else {
    w.P0 = EngineMatrix(p.P);
    w.A0 = EngineMatrix(p.A);
    if (p.stages && (engine == IpmEngine::kAuto || engine == IpmEngine::kRiccati))
      stage_why = CheckIpmStages(*p.stages, w.P0, w.A0, p.l, p.u, &w.stage_map);
  }
  w.Classify(p);
  if (engine == IpmEngine::kRiccati && !stage_why.empty()) {
    // Only after UpdateVectors turned a dynamics row into an inequality (DoCanSolve
    // checked the rest).
    w.error = "ipm: ipm_engine riccati: " + stage_why;
    return;
  }
  w.riccati = stage_why.empty();
  switch (engine) {
    case IpmEngine::kAuto:
      w.dense = !w.riccati && p.P.is_dense() && p.A.is_dense() && w.n <= kDenseMaxN;
      break;
    case IpmEngine::kDense:
      w.dense = true;  // Sparse storage is converted (n ≤ kDenseMaxN: DoCanSolve).
      break;
    default:
      w.dense = false;
  }
  w.q = p.q;
  w.l.resize(w.m);
  w.u.resize(w.m);
  w.Scale(settings().scaling_iterations);
  w.ScaleVectors(p);
  if (w.dense) {
    w.nk = w.n;
    w.kidx.assign(w.m, -1);
    w.Pd = Eigen::MatrixXd(w.P);
    w.Ad = Eigen::MatrixXd(w.A);
    w.dense_rows.clear();
    for (int i = 0; i < w.m; ++i) {
      if (w.kind[i] == kEquality || w.kind[i] == kGeneral) w.dense_rows.push_back(i);
    }
    w.B.setZero(static_cast<Eigen::Index>(w.dense_rows.size()), w.n);
    w.N.setZero(w.n, w.n);
    w.llt.compute(Eigen::MatrixXd::Identity(w.n, w.n));  // Sizes the factor's storage.
    w.Allocate();
  } else {
    if (w.riccati) {
      w.KktIndices();
      w.Allocate();
      w.BuildStages(*p.stages);
    } else if (engine == IpmEngine::kNormal) {
      w.BuildKkt();
      w.Allocate();
      if (!w.SetupNormal()) {
        w.error = "CHOLMOD analysis of the normal matrix failed";
        return;
      }
      w.normal = true;
    } else {
      w.BuildKkt();
      if (!w.ldl.Analyze(w.nk, w.kp, w.ki)) {
        w.error = "AMD ordering of the KKT matrix failed";
        return;
      }
      w.Allocate();
      if (engine == IpmEngine::kAuto) w.ChooseEngine();
      if (!w.normal) w.ldl.Allocate(&w.ldl_factor);
    }
    if (settings().verbose) {
      std::fprintf(stderr, "ipm: KKT %d, LDL flops %.2e, normal flops %.2e: %s\n", w.nk,
                   w.riccati ? 0.0 : w.ldl.Flops(), w.normal_flops,
                   w.riccati  ? "Riccati"
                   : w.normal ? "normal equations"
                              : "KKT");
    }
  }
  if (!w.CheckConvex()) {
    RejectProblem(NotConvexMessage(p.P));
    return;
  }
  w.ws_x.setZero(w.n);
  w.ws_y.setZero(w.m);
  w.ok = true;
}

namespace {

bool SamePattern(const SparseMatrixd& a, const SparseMatrixd& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() && a.nonZeros() == b.nonZeros() &&
         std::equal(a.outerIndexPtr(), a.outerIndexPtr() + a.cols() + 1,
                    b.outerIndexPtr()) &&
         std::equal(a.innerIndexPtr(), a.innerIndexPtr() + a.nonZeros(),
                    b.innerIndexPtr());
}

}  // namespace

// New values of P and A: the KKT and Riccati engines keep their symbolic analysis (the
// LDLᵀ's ordering and pattern, the stage blocks) when the nonzero pattern stays (exact
// zeros are dropped, so a value turning zero is a new pattern); the Ruiz scaling, the
// scaled values and the convexity test are redone. Otherwise, and for the dense and
// normal-equations engines, it is set up again.
void IpmSolver::DoUpdateMatrices() {
  Workspace& w = *w_;
  w.checked = false;  // Only Setup's DoSetup takes DoCanSolve's work.
  const QpProblem& p = problem();
  if (!w.ok || w.dense || w.normal) {
    DoSetup();
    return;
  }
  SparseMatrixd P0 = EngineMatrix(p.P);
  SparseMatrixd A0 = EngineMatrix(p.A);
  if (!SamePattern(P0, w.P0) || !SamePattern(A0, w.A0)) {
    DoSetup();
    return;
  }
  if (w.riccati) {
    // The x_{k+1} diagonal must stay nonzero (the pattern alone does not say so).
    IpmStageMap map;
    if (!CheckIpmStages(*p.stages, P0, A0, p.l, p.u, &map).empty()) {
      DoSetup();
      return;
    }
  }
  w.P0.swap(P0);
  w.A0.swap(A0);
  w.has_previous = false;
  w.user_x = w.user_y = false;
  w.factorizations = 0;
  w.q = p.q;
  w.Scale(settings().scaling_iterations);
  w.ScaleVectors(p);
  if (w.riccati) w.StageValues();
  w.ok = false;
  if (!w.CheckConvex()) {
    RejectProblem(NotConvexMessage(p.P));
    return;
  }
  w.ws_x.setZero(w.n);
  w.ws_y.setZero(w.m);
  w.ok = true;
}

void IpmSolver::DoUpdateVectors() {
  Workspace& w = *w_;
  w.checked = false;  // Only Setup's DoSetup takes DoCanSolve's work.
  const QpProblem& p = problem();
  // A row changing between equality, inequality and free changes K: set up again.
  std::vector<signed char> old_kind = w.kind;
  std::vector<char> old_l = w.has_l, old_u = w.has_u;
  w.Classify(p);
  if (w.kind != old_kind || w.has_l != old_l || w.has_u != old_u) {
    const Eigen::VectorXd x = w.ws_x, y = w.ws_y;
    const bool prev = w.has_previous;
    DoSetup();
    w.ws_x = x;
    w.ws_y = y;
    w.has_previous = prev && w.ok;
    return;
  }
  w.ScaleVectors(p);
}

void IpmSolver::DoWarmStart(const Eigen::VectorXd& x, const Eigen::VectorXd& y) {
  Workspace& w = *w_;
  if (x.size() > 0) {
    w.ws_x = x;
    w.user_x = true;
  }
  if (y.size() > 0) {
    w.ws_y = y;
    w.user_y = true;
  }
}

void IpmSolver::DoSolve(QpResult* result) {
  Workspace& w = *w_;
  const QpSettings& s = settings();
  const QpProblem& p = problem();
  const int n = w.n;
  const int m = w.m;
  if (!w.ok) {
    result->status = QpStatus::kNumericalError;
    result->message = w.error;
    return;
  }
  const auto start = std::chrono::steady_clock::now();
  const bool timed = std::isfinite(s.time_limit_s);
  const auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
        .count();
  };
  w.factorizations = 0;
  w.rho = kRhoInit;
  w.delta = kDeltaInit;

  const bool warm = (s.warm_start && w.has_previous) || w.user_x || w.user_y;
  if (warm) {
    w.WarmStartPoint(w.ws_x, &w.ws_y);
    // Closer to the solution: start with smaller regularization.
    w.rho = std::max(kRegMin, 1e-2 * kRhoInit);
    w.delta = std::max(kDeltaMin, 1e-2 * kDeltaInit);
  } else {
    w.ColdStart();
  }
  w.user_x = w.user_y = false;
  w.ZeroOffRows();

  QpStatus status = QpStatus::kMaxIterations;
  int primal_inf = 0;
  int dual_inf = 0;
  double prim = kInf, dual = kInf, gap = kInf, eps_p = 0, eps_d = 0, eps_g = 0;
  double mu = 0.0;
  int iter = 0;
  int failures = 0;
  double last_ap = 0.0, last_ad = 0.0;  // Step lengths of the last iteration.
  double iteration_start = 0.0, iteration_time = 0.0;  // s.
  bool have_fallback = false;
  double fallback_gap = kInf, previous_gap = kInf;
  int relative_ok = 0;
  double delta_floor = kRegMin;  // Lower bound of δ now (down to kDeltaMin).
  int gap_stalled = 0;
  double gap_before = kInf;
  double prim_window = kInf;  // The primal residual when its stall count started.
  int prim_window_iterations = 0;
  double mu_floor = 0.1 * s.eps_abs;  // Centring floor (unscaled complementarity).
  int stalled = 0;
  double previous_worst = kInf;
  const int sides = w.n_ineq_sides;
  for (iter = 0; iter <= s.max_iterations; ++iter) {
    w.ComputeResiduals();
    // Unscaled residuals and gap.
    prim = 0.0;
    double ax_norm = 0.0;
    for (int i = 0; i < m; ++i) {
      if (w.kind[i] == kFree) continue;
      const double v = w.ax[i] / w.E[i];
      ax_norm = std::max(ax_norm, std::abs(v));
      double viol = 0.0;
      if (p.u[i] < kQpInfinity) viol = std::max(viol, v - p.u[i]);
      if (p.l[i] > -kQpInfinity) viol = std::max(viol, p.l[i] - v);
      prim = std::max(prim, viol);
    }
    dual = 0.0;
    double dnorm = 0.0;
    for (int j = 0; j < n; ++j) {
      dual = std::max(dual, std::abs(w.rd[j]) / w.D[j]);
      dnorm = std::max({dnorm, std::abs(w.px[j]) / w.D[j], std::abs(w.q[j]) / w.D[j],
                        std::abs(w.aty[j]) / w.D[j]});
    }
    dual /= w.c;
    dnorm /= w.c;
    double support = 0.0;
    for (int i = 0; i < m; ++i) {
      const double yi = w.yfull[i];
      if (yi > 0.0 && w.u[i] < kInf) support += w.u[i] * yi;
      if (yi < 0.0 && w.l[i] > -kInf) support += w.l[i] * yi;
    }
    const double xpx = w.x.dot(w.px);
    const double qx = w.q.dot(w.x);
    gap = std::abs(xpx + qx + support) / w.c;
    const double objective = (0.5 * xpx + qx) / w.c + p.r;
    eps_p = 0.9 * (s.eps_abs + s.eps_rel * ax_norm);
    eps_d = 0.9 * (s.eps_abs + s.eps_rel * dnorm);
    // The relative gap is held to a fifth of eps·max(1, |f|): the objective's error can
    // be a few times the gap where many multipliers meet a small primal residual (LISWET2
    // was accepted at 0.9: gap 2.2e-5, |f − f*| = 6.6e-5 for eps·|f| = 2.5e-5).
    eps_g = 0.2 * std::max(s.eps_abs, s.eps_rel) * std::max(1.0, std::abs(objective));
    mu = 0.0;
    for (const auto& run : w.ineq_runs) {
      for (int i = run.begin; i < run.end; ++i)
        mu += w.su[i] * w.zu[i] + w.sl[i] * w.zl[i];
    }
    mu = sides > 0 ? mu / sides : 0.0;
    if (s.verbose) {
      std::fprintf(stderr,
                   "ipm %4d  prim %.3e  dual %.3e  gap %.3e  mu %.2e  rho %.1e  "
                   "delta %.1e  step %.2e %.2e\n",
                   iter, prim, dual, gap, mu, w.rho, w.delta, last_ap, last_ad);
    }
    if (!std::isfinite(prim) || !std::isfinite(dual) || !std::isfinite(gap)) {
      status = QpStatus::kNumericalError;
      result->message = "interior-point iterates diverged";
      break;
    }
    // The gap is driven to eps_abs absolute where it can be (the criterion where the
    // optimal value is unknown); a relative gap ≤ eps·max(1, |f|) is accepted once it
    // has held for kRelativeGapIterations iterations or stops halving (large |f|, where
    // rounding bounds the absolute gap), and kept as a fallback should the iterate
    // lose the tolerances afterwards.
    if (prim <= eps_p && dual <= eps_d && gap <= 0.9 * s.eps_abs) {
      status = QpStatus::kSolved;
      break;
    }
    if (prim <= eps_p && dual <= eps_d && gap <= eps_g) {
      if (!have_fallback || gap < fallback_gap) {
        w.fallback_x = w.x;
        w.fallback_y = w.yfull;
        fallback_gap = gap;
        have_fallback = true;
      }
      if (++relative_ok >= kRelativeGapIterations || gap > 0.5 * previous_gap) {
        status = QpStatus::kSolved;
        break;
      }
    } else {
      relative_ok = 0;
    }
    previous_gap = gap;
    // Stalled residuals at a small μ: the steps are limited by the conditioning of K,
    // so the centring floor is raised (by 100, up to kMuFloor × the relative gap
    // tolerance) — PRIMALC8 and QBEACONF stall where WHLIPBAL* need the absolute gap.
    if (prim <= eps_p && dual <= eps_d && gap > eps_g) {
      // Feasible to the tolerances, but the gap grows or stalls: the multipliers grow
      // and absorb the primal steps (δ dz) while Σ z·r stays large (LISWET).
      gap_stalled = gap > 0.7 * gap_before ? gap_stalled + 1 : 0;
      if (gap_stalled >= 5) {
        delta_floor = std::max(kDeltaMin, 1e-1 * delta_floor);
        gap_stalled = 0;
      }
    }
    gap_before = gap;
    // The primal residual stalls (not halved in kPrimalStallIterations) once δ is at its
    // floor, above a hundredth of its tolerance: the method of multipliers moves the
    // iterate by about δ·z per iteration, so δ goes lower (LISWET8–12 otherwise take
    // hundreds to thousands of iterations at δ = 1e-9 while the gap grows).
    if (prim > 1e-2 * eps_p && w.delta <= delta_floor && delta_floor > kDeltaMin) {
      if (prim < 0.5 * prim_window) {
        prim_window = prim;
        prim_window_iterations = 0;
      } else if (++prim_window_iterations >= kPrimalStallIterations) {
        delta_floor = std::max(kDeltaMin, 1e-1 * delta_floor);
        prim_window = prim;
        prim_window_iterations = 0;
      }
    } else {
      prim_window = prim;
      prim_window_iterations = 0;
    }
    if ((prim > eps_p || dual > eps_d) && mu * sides / w.c <= 10.0 * mu_floor) {
      const double worst = std::max(prim / eps_p, dual / eps_d);
      stalled = worst > 0.5 * previous_worst ? stalled + 1 : 0;
      previous_worst = std::min(previous_worst, worst);
      if (stalled >= 3) {
        mu_floor = std::min(100.0 * mu_floor, kMuFloor * eps_g);
        stalled = 0;
        previous_worst = kInf;
      }
    }
    if (primal_inf >= kInfeasibleIterations) {
      status = QpStatus::kPrimalInfeasible;
      break;
    }
    if (dual_inf >= kInfeasibleIterations) {
      status = QpStatus::kDualInfeasible;
      break;
    }
    if (iter == s.max_iterations) break;
    // An iteration cannot be interrupted: none is started that the last one's time
    // says would overrun the limit.
    const double now = elapsed();
    if (timed && (now > s.time_limit_s || now + iteration_time > s.time_limit_s)) {
      status = QpStatus::kTimeLimit;
      break;
    }
    iteration_start = now;

    // Newton matrix at the iterate; on a lost inertia the regularization grows.
    for (const auto& run : w.ineq_runs) {
      for (int i = run.begin; i < run.end; ++i) {
        w.gu[i] = w.has_u[i] ? 1.0 / (w.su[i] / w.zu[i] + w.delta) : 0.0;
        w.gl[i] = w.has_l[i] ? 1.0 / (w.sl[i] / w.zl[i] + w.delta) : 0.0;
        w.theta[i] = w.gu[i] + w.gl[i];
      }
    }
    bool factored = w.Factor();
    while (!factored && (w.rho < kRegMax || w.delta < kRegMax)) {
      w.rho = std::min(kRegMax, 100.0 * w.rho);
      w.delta = std::min(kRegMax, 100.0 * w.delta);
      for (const auto& run : w.ineq_runs) {
        for (int i = run.begin; i < run.end; ++i) {
          w.gu[i] = w.has_u[i] ? 1.0 / (w.su[i] / w.zu[i] + w.delta) : 0.0;
          w.gl[i] = w.has_l[i] ? 1.0 / (w.sl[i] / w.zl[i] + w.delta) : 0.0;
          w.theta[i] = w.gu[i] + w.gl[i];
        }
      }
      factored = w.Factor();
    }
    if (!factored) {
      status = QpStatus::kNumericalError;
      result->message = "the regularized KKT matrix could not be factored";
      break;
    }

    // Predictor (affine scaling): r_c = s∘z.
    w.rhs_x = -w.rd;
    w.rhs_e = -w.rp;
    for (const auto& run : w.ineq_runs) {
      for (int i = run.begin; i < run.end; ++i) {
        w.rcu[i] = w.su[i] * w.zu[i];
        w.rcl[i] = w.sl[i] * w.zl[i];
      }
    }
    const auto set_c = [&] {
      for (const auto& run : w.ineq_runs) {
        for (int i = run.begin; i < run.end; ++i) {
          const double eu = w.has_u[i] ? w.gu[i] * (w.ru[i] - w.rcu[i] / w.zu[i]) : 0.0;
          const double el = w.has_l[i] ? w.gl[i] * (w.rl[i] - w.rcl[i] / w.zl[i]) : 0.0;
          w.cvec[i] = eu - el;
        }
      }
    };
    const auto max_step = [&](const Eigen::VectorXd& v, const Eigen::VectorXd& dv,
                              const std::vector<char>& has, double limit) {
      double a = limit;
      for (const auto& run : w.ineq_runs) {
        for (int i = run.begin; i < run.end; ++i) {
          if (has[i] && dv[i] < 0.0) a = std::min(a, -v[i] / dv[i]);
        }
      }
      return a;
    };
    double alpha_p = 1.0;
    double alpha_d = 1.0;
    if (sides > 0) {
      set_c();
      w.SolveNewton();
      w.Recover(w.rcl, w.rcu);
      double ap = max_step(w.su, w.dsu, w.has_u, 1.0);
      ap = max_step(w.sl, w.dsl, w.has_l, ap);
      double ad = max_step(w.zu, w.dzu, w.has_u, 1.0);
      ad = max_step(w.zl, w.dzl, w.has_l, ad);
      double mu_aff = 0.0;
      for (const auto& run : w.ineq_runs) {
        for (int i = run.begin; i < run.end; ++i) {
          if (w.has_u[i]) mu_aff += (w.su[i] + ap * w.dsu[i]) * (w.zu[i] + ad * w.dzu[i]);
          if (w.has_l[i]) mu_aff += (w.sl[i] + ap * w.dsl[i]) * (w.zl[i] + ad * w.dzl[i]);
        }
      }
      mu_aff /= sides;
      // The centring target σμ is kept above what the tolerance needs (kMuFloor times the
      // gap tolerance, scaled, spread over the sides): driving μ further only makes K
      // ill-conditioned and the steps inaccurate (PRIMALC8 stalled at μ = 1e-300).
      const double sigma = std::pow(std::clamp(mu_aff / mu, 0.0, 1.0), 3);
      const double target = std::max(sigma * mu, mu_floor * w.c / sides);
      // Corrector: r_c = s∘z − σμ + Δs_aff∘Δz_aff.
      for (const auto& run : w.ineq_runs) {
        for (int i = run.begin; i < run.end; ++i) {
          w.rcu[i] = w.has_u[i] ? w.su[i] * w.zu[i] - target + w.dsu[i] * w.dzu[i] : 0.0;
          w.rcl[i] = w.has_l[i] ? w.sl[i] * w.zl[i] - target + w.dsl[i] * w.dzl[i] : 0.0;
        }
      }
    }
    set_c();
    w.SolveNewton();
    w.Recover(w.rcl, w.rcu);
    if (!w.dx.allFinite() || !w.dyw.allFinite()) {
      status = QpStatus::kNumericalError;
      result->message = "the Newton step is not finite";
      break;
    }
    if (sides > 0) {
      alpha_p = max_step(w.su, w.dsu, w.has_u, 1.0 / kTau);
      alpha_p = std::min(1.0, kTau * max_step(w.sl, w.dsl, w.has_l, alpha_p));
      alpha_d = max_step(w.zu, w.dzu, w.has_u, 1.0 / kTau);
      alpha_d = std::min(1.0, kTau * max_step(w.zl, w.dzl, w.has_l, alpha_d));
    }
    // Certificates from the steps: δx = α_p dx, δy = α_d dy (unscaled, as in OSQP).
    {
      double ynorm = 0.0;
      double support = 0.0;
      for (int i = 0; i < m; ++i) {
        double d = 0.0;
        if (w.kind[i] == kEquality) {
          d = w.dyw[i];
        } else if (w.kind[i] == kBound || w.kind[i] == kGeneral) {
          d = w.dzu[i] - w.dzl[i];
          if (!w.has_u[i]) d = std::min(d, 0.0);  // Onto the polar of the recession
          if (!w.has_l[i]) d = std::max(d, 0.0);  // cone of [l, u] (OSQP 1.0).
        }
        w.step_y[i] = d;
        ynorm = std::max(ynorm, std::abs(d) * w.E[i]);
        if (d > 0.0) support += d * w.u[i];
        if (d < 0.0) support += d * w.l[i];
      }
      bool cert = prim > eps_p && ynorm > 1e-30 && std::isfinite(support) &&
                  support < -kEpsInfeasible * ynorm;
      if (cert) {
        MultiplyTransposed(w.A, w.step_y, &w.tmp_n);
        for (int j = 0; j < n && cert; ++j)
          cert = std::abs(w.tmp_n[j]) / w.D[j] <= kEpsInfeasible * ynorm;
      }
      primal_inf = cert ? primal_inf + 1 : 0;

      double xnorm = 0.0;
      for (int j = 0; j < n; ++j) xnorm = std::max(xnorm, std::abs(w.dx[j]) * w.D[j]);
      cert =
          dual > eps_d && xnorm > 1e-30 && w.q.dot(w.dx) < -w.c * kEpsInfeasible * xnorm;
      if (cert) {
        Multiply(w.P, w.dx, &w.tmp_n);
        for (int j = 0; j < n && cert; ++j)
          cert = std::abs(w.tmp_n[j]) / w.D[j] <= w.c * kEpsInfeasible * xnorm;
      }
      if (cert && w.riccati) Multiply(w.A, w.dx, &w.adx);  // The dynamics rows too.
      for (int i = 0; i < m && cert; ++i) {
        if (w.kind[i] == kFree) continue;
        const double v = w.adx[i] / w.E[i];
        const double tol = kEpsInfeasible * xnorm;
        if (w.kind[i] == kEquality) cert = std::abs(v) <= tol;
        if (w.has_u[i] && v > tol) cert = false;
        if (w.has_l[i] && v < -tol) cert = false;
      }
      dual_inf = cert ? dual_inf + 1 : 0;
    }

    iteration_time = elapsed() - iteration_start;
    // Step.
    last_ap = alpha_p;
    last_ad = alpha_d;
    w.x += alpha_p * w.dx;
    for (const auto& run : w.eq_runs) {
      for (int i = run.begin; i < run.end; ++i) w.y[i] += alpha_d * w.dyw[i];
    }
    for (const auto& run : w.ineq_runs) {
      for (int i = run.begin; i < run.end; ++i) {
        if (w.has_u[i]) {
          w.su[i] = std::max(w.su[i] + alpha_p * w.dsu[i], 1e-300);
          w.zu[i] = std::max(w.zu[i] + alpha_d * w.dzu[i], 1e-300);
        }
        if (w.has_l[i]) {
          w.sl[i] = std::max(w.sl[i] + alpha_p * w.dsl[i], 1e-300);
          w.zl[i] = std::max(w.zl[i] + alpha_d * w.dzl[i], 1e-300);
        }
      }
    }
    if (std::max(alpha_p, alpha_d) < 1e-8) {
      if (++failures > 5) {
        status = QpStatus::kNumericalError;
        result->message = "interior-point steps stalled";
        break;
      }
      w.rho = std::min(kRegMax, 100.0 * w.rho);
      w.delta = std::min(kRegMax, 100.0 * w.delta);
      continue;
    }
    // The proximal weights follow the barrier parameter down.
    double mu_new = 0.0;
    for (const auto& run : w.ineq_runs) {
      for (int i = run.begin; i < run.end; ++i)
        mu_new += w.su[i] * w.zu[i] + w.sl[i] * w.zl[i];
    }
    mu_new = sides > 0 ? mu_new / sides : 0.0;
    const double factor = sides > 0 && mu > 0.0 ? std::clamp(mu_new / mu, 0.1, 0.5) : 0.1;
    w.rho = std::max(kRegMin, factor * w.rho);
    w.delta = std::max(delta_floor, factor * w.delta);
  }
  iter = std::min(iter, s.max_iterations);
  if ((status == QpStatus::kMaxIterations || status == QpStatus::kTimeLimit ||
       status == QpStatus::kNumericalError) &&
      prim <= kInaccurateFactor * eps_p && dual <= kInaccurateFactor * eps_d &&
      gap <= kInaccurateFactor * eps_g) {
    status = QpStatus::kSolvedInaccurate;
  }

  if (have_fallback && status != QpStatus::kSolved) {
    w.x = w.fallback_x;
    w.yfull = w.fallback_y;
    status = QpStatus::kSolved;
  }
  result->x.resize(n);
  result->y.resize(m);
  for (int j = 0; j < n; ++j) result->x[j] = w.D[j] * w.x[j];
  for (int i = 0; i < m; ++i) result->y[i] = w.E[i] * w.yfull[i] / w.c;
  if (status == QpStatus::kPrimalInfeasible || status == QpStatus::kDualInfeasible) {
    // The certificate's direction, not a solution.
    result->message = status == QpStatus::kPrimalInfeasible
                          ? "multiplier steps certify primal infeasibility"
                          : "primal steps certify an unbounded objective";
  }
  result->status = status;
  result->iterations = iter;
  if (status == QpStatus::kSolved || status == QpStatus::kSolvedInaccurate) {
    w.ws_x = result->x;
    w.ws_y = result->y;
    w.has_previous = true;
  }
}

std::unique_ptr<QpSolver> MakeIpmSolver() { return std::make_unique<IpmSolver>(); }

}  // namespace ampc
