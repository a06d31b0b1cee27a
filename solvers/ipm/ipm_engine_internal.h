#pragma once

// The ipm backend's linear algebra behind one interface, in the manner of PIQP's
// KKTSolverBase and kkt_system.hpp: the method (ipm_solver.cc) sets the Newton system's
// weights and right-hand sides in an IpmNewton and asks its engine to factor and solve;
// the engine was chosen once, at Setup, by MakeIpmLinearEngine. The engines (see the
// file comment of ipm_solver.h for their mathematics), one file each:
// - ipm_kkt_engine.cc: the quasi-definite KKT matrix by a sparse LDLᵀ (SuiteSparse);
// - ipm_normal_engine.cc: sparse normal equations, CHOLMOD supernodal Cholesky;
// - ipm_dense_engine.cc: dense normal equations, dense Cholesky;
// - ipm_riccati_engine.cc: a Riccati recursion over the stages of a stage-wise QP, its
//   blocks in one arena (ipm_block_arena_internal.h).
// The rows of A are classified once (ipm_rows.cc); every engine reads that
// classification and the scaled problem (IpmData), which the method owns and updates.

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "ampc/solvers/linalg/dense_kernels_internal.h"
#include "ampc/solvers/qp/qp_problem.h"
#include "ampc/solvers/qp/qp_solver.h"

namespace ampc {

struct QpStageStructure;

namespace internal {

// Bounds at or beyond this magnitude get no slack: the files store "no bound" also as
// 9.99999999999999e19 (QISRAEL, POWELL20, ...), just under kQpInfinity, and a slack of
// that size wrecks the scaling of μ. Such a bound cannot be violated in double anyway.
inline constexpr double kIpmNoBound = 1e19;

// A row's kind (IpmRows::Classify).
enum IpmRowKind : signed char {
  kFreeRow = 0,      // No finite side: ignored, y = 0.
  kEqualityRow = 1,  // l = u.
  kBoundRow = 2,     // One nonzero and a finite side: a variable bound.
  kGeneralRow = 3,   // A general inequality (or an empty row with a finite side).
};

// The rows of A sorted once: equalities, variable bounds, general inequalities, free.
struct IpmRows {
  std::vector<signed char> kind;  // IpmRowKind per row of A.
  std::vector<char> has_l, has_u;
  std::vector<int> bound_col;   // Column of a bound row's nonzero.
  std::vector<double> bound_a;  // Its scaled value (SetBoundValues).
  int n_ineq_sides = 0;
  // The inequality rows (kBoundRow, kGeneralRow: those with a side) and the equality
  // rows, as runs of consecutive rows in order. The iteration's per-row loops on slacks,
  // multipliers and their steps run over these alone: on the other rows those values
  // stay 0 (the method's ZeroOffRows), which the loops over every row wrote there and
  // added (+0) to their sums, so the bytes are the same. (The stage-wise QP's dynamics
  // rows are 45 % of its rows at nx = 16, nu = 2.)
  struct RowRun {
    int begin, end;  // Rows begin … end − 1.
  };
  std::vector<RowRun> ineq_runs, eq_runs;
  std::vector<int> nonzeros;  // Classify's count per row (kept: sized once).

  bool IsInequality(int i) const {
    return kind[i] == kBoundRow || kind[i] == kGeneralRow;
  }
  // Kinds, sides and runs from A0's pattern and the unscaled bounds l, u.
  void Classify(const SparseMatrixd& A0, const Eigen::VectorXd& l,
                const Eigen::VectorXd& u);
  // bound_a from the scaled A.
  void SetBoundValues(const SparseMatrixd& A);
};

// Where the variables and the dynamics rows of a stage-structured QP sit: per variable
// its stage and index in the stage's [x_k; u_k], per row its stage (the stage of its
// entries; a dynamics row: the stage k of x_{k+1} − A_k x_k − B_k u_k), −1 for an empty
// non-dynamics row.
struct IpmStageMap {
  std::vector<int> var_stage, var_local, row_stage;
  std::vector<char> is_dynamics;
  std::vector<int> row_pos;  // A stage's equality or general row: its place in its rows.
  std::vector<char> has_diagonal;  // CheckIpmStages' per-row scratch (kept: sized once).
};

// The checks of the Riccati engine (see the file comment of ipm_solver.h) on P, A (CSC,
// unscaled: the scaling is diagonal and positive, so it keeps every property checked)
// and l, u. Fills `map` when they pass.
// @return an empty string when the stages fit, else the reason.
std::string CheckIpmStages(const QpStageStructure& st, const SparseMatrixd& P,
                           const SparseMatrixd& A, const Eigen::VectorXd& l,
                           const Eigen::VectorXd& u, IpmStageMap* map);

// P or A as the engines take it: CSC, compressed, without stored zeros. The stage-wise
// builders keep every entry of a stage block in the pattern, zeros included, so that an
// update rewrites values only (96 % of P's entries and 18 % of A's on the scaling
// family's nx = 16, nu = 2, p = 100 QP are zeros); no engine needs them, and a row's
// kind (Classify) counts only its nonzeros.
SparseMatrixd IpmEngineMatrix(const QpMatrix& matrix);

// The problem as the engines see it, owned and updated by the method: the original and
// scaled matrices (same pattern; x = D x̄, ȳ = c E⁻¹ y, cost × c), the scaled vectors
// (±∞ for absent bounds), the rows' classification and, for the Riccati engine, the
// stage map.
struct IpmData {
  int n = 0;
  int m = 0;
  SparseMatrixd P0, A0, P, A;
  Eigen::VectorXd D, E;
  double c = 1.0;
  Eigen::VectorXd q, l, u;
  IpmRows rows;
  IpmStageMap stage_map;
};

// The Newton system of one iteration: the factor's regularization and weights, the
// right-hand sides and the step. Solves K [dx; dy_e; dw_g] = [rhs_x − Σ_b a c; rhs_e;
// −c/Θ] (or its normal equations); then dyw holds dy on equality rows and
// dw = Θ a dx + c on inequality rows, adx = A dx (every row but, for the Riccati engine,
// the dynamics rows: CompleteRowProducts adds them).
struct IpmNewton {
  double rho = 0.0;                    // Primal proximal weight ρ.
  double delta_eq = 0.0;               // Dual proximal weight δ of the equality rows.
  Eigen::VectorXd theta;               // m: Θ of the inequality rows, 0 elsewhere.
  Eigen::VectorXd rhs_x, rhs_e, cvec;  // n, m, m.
  Eigen::VectorXd dx, dyw, adx;        // n, m, m.
};

// One engine of the Newton systems: set up (analysed) by its factory, then factor and
// solve per iteration. It reads the IpmData it was made with (which must outlive it).
class IpmLinearEngine {
 public:
  explicit IpmLinearEngine(const IpmData& data) : data_(data) {}
  virtual ~IpmLinearEngine() = default;
  IpmLinearEngine(const IpmLinearEngine&) = delete;
  IpmLinearEngine& operator=(const IpmLinearEngine&) = delete;

  // Which engine this is.
  virtual IpmEngine kind() const = 0;
  // The convexity test of the seam (ConvexityShift): P0 + shift·I ≻ 0.
  virtual bool CheckConvex(double shift) = 0;
  // Factors the Newton matrix at nt's ρ, δ and Θ; false on a lost inertia.
  virtual bool Factor(const IpmNewton& nt) = 0;
  // The step from nt's right-hand sides (with the last factor).
  virtual void Solve(IpmNewton* nt) = 0;
  // ax = A x, px = P x, aty = Aᵀ yfull (scaled).
  virtual void Products(const Eigen::VectorXd& x, const Eigen::VectorXd& yfull,
                        Eigen::VectorXd* ax, Eigen::VectorXd* px, Eigen::VectorXd* aty);
  // adx on the rows Solve leaves out (the Riccati engine's dynamics rows).
  virtual void CompleteRowProducts(const Eigen::VectorXd& dx, Eigen::VectorXd* adx);
  // Whether new values of P, A of the same pattern keep the analysis (UpdateValues).
  virtual bool KeepsAnalysis() const { return false; }
  // Whether the engine takes the new unscaled values P0, A0 (and p's bounds).
  virtual bool AcceptsValues(const QpProblem& p, const SparseMatrixd& P0,
                             const SparseMatrixd& A0) const;
  // The scaled values of the IpmData changed, their pattern not.
  virtual void UpdateValues() {}
  // The order of the matrix factored and the flops of one factorization (0 where not
  // counted), for the choice of kAuto and the verbose output.
  virtual int order() const = 0;
  virtual double FactorFlops() const { return 0.0; }

 protected:
  const IpmData& data_;
};

// What MakeIpmLinearEngine is to build.
struct IpmEngineRequest {
  IpmEngine engine = IpmEngine::kAuto;  // As set (kAuto: by structure, size and cost).
  bool stages_fit = false;              // The stage check passed (the Riccati engine).
  const QpStageStructure* stages = nullptr;
  bool dense_storage = false;  // P and A are stored dense.
  bool verbose = false;        // Print the choice to stderr.
  IpmSettings settings;        // settings().ipm.
};

// The engine for `data` (rows classified, values scaled): Riccati where the stages fit,
// dense for dense storage with n ≤ settings.dense_max_n (kAuto) or when forced, else the
// sparse KKT LDLᵀ, or under kAuto the normal equations when they cost less.
// @return nullptr with the reason in *error when an analysis fails.
std::unique_ptr<IpmLinearEngine> MakeIpmLinearEngine(const IpmEngineRequest& request,
                                                     const IpmData& data,
                                                     std::string* error);

// The engines' factories (MakeIpmLinearEngine calls them).
std::unique_ptr<IpmLinearEngine> MakeIpmDenseEngine(const IpmData& data);
// `refinements`: the iterative refinement steps of a solve at most (IpmMode::kRobust);
// `kernels`: the copy of the dense kernels it runs; `mode`: kSpeed solves without the
// residual of K and without refinement (HPIPM's speed mode, itref_*_max = 0).
std::unique_ptr<IpmLinearEngine> MakeIpmRiccatiEngine(const IpmData& data,
                                                      const QpStageStructure& stages,
                                                      int refinements,
                                                      DenseKernels kernels,
                                                      IpmMode mode = IpmMode::kRobust);

// The sparse KKT engine, analysed (AMD ordering, symbolic factorization).
// @return nullptr when AMD refuses K's pattern.
std::unique_ptr<IpmLinearEngine> MakeIpmKktEngine(const IpmData& data, int refinements);
// The sparse normal-equations engine, analysed by CHOLMOD on the normal matrix at
// ρ = rho, δ = delta_eq and Θ = 1 (its values do not change the pattern).
// @return nullptr when CHOLMOD's analysis fails.
std::unique_ptr<IpmLinearEngine> MakeIpmNormalEngine(const IpmData& data, double rho,
                                                     double delta_eq);

// Per row of A its index in the KKT matrix [x; equality and general rows], or −1; *nk is
// the matrix's order.
std::vector<int> IpmKktIndices(const IpmData& data, int* nk);

// The right-hand side b of the KKT system (KKT index space, size nk) from nt.
void IpmKktRhs(const IpmData& data, const std::vector<int>& kidx, const IpmNewton& nt,
               Eigen::VectorXd* b);
// dyw from the KKT solution sol and adx.
void IpmKktRowSteps(const IpmData& data, const std::vector<int>& kidx,
                    const Eigen::VectorXd& sol, IpmNewton* nt);
// The normal equations' right-hand side rhs_x + Aᵀt into *b (t_m: scratch, m).
void IpmNormalRhs(const IpmData& data, const IpmNewton& nt, Eigen::VectorXd* t_m,
                  Eigen::VectorXd* b);
// adx = A dx and dyw, after the normal equations gave dx.
void IpmNormalRowSteps(const IpmData& data, IpmNewton* nt);

}  // namespace internal
}  // namespace ampc

// --- issue 43: the per-phase profile (IpmProfile, ipm_solver.h) ---
#include "ampc/solvers/ipm/ipm_solver.h"

namespace ampc::internal {

// The profile that the method of the IpmSolver running on this thread fills (null
// outside its Setup and Solve): the engines count their solves and refinement steps
// into it and mark their phases with IpmPhase.
IpmProfile* CurrentIpmProfile();

// Makes `profile` current on this thread for its lifetime (the method's Setup and
// Solve), timed when `timed`; charges what no phase marks to IpmProfile::kOther.
class IpmProfileScope {
 public:
  IpmProfileScope(IpmProfile* profile, bool timed);
  ~IpmProfileScope();
  IpmProfileScope(const IpmProfileScope&) = delete;
  IpmProfileScope& operator=(const IpmProfileScope&) = delete;

 private:
  IpmProfile* previous_;
  bool previous_timed_;
  int previous_phase_;
};

// The dense engine; with `dense_products` (kSpeed) the residuals' P x is taken from its
// dense copy of P (a dense product, rounded otherwise than the sparse one).
std::unique_ptr<IpmLinearEngine> MakeIpmDenseEngine(const IpmData& data,
                                                    bool dense_products);

// Whether kAuto takes the dense engine before any analysis (P0 fills a quarter of n × n
// or more, at most n general rows, no equality rows, n ≤ dense_max_n, m·n ≤ 4e6); kSpeed
// also scales such a QP with fewer Ruiz passes (at most 5).
bool IpmClearlyDense(const IpmData& data, const IpmSettings& settings);

// Charges the time of its scope to `phase`, the time of a phase nested in it to that
// one alone; costs a test of a thread-local flag when the profile is not timed.
class IpmPhase {
 public:
  explicit IpmPhase(IpmProfile::Phase phase);
  ~IpmPhase();
  IpmPhase(const IpmPhase&) = delete;
  IpmPhase& operator=(const IpmPhase&) = delete;

 private:
  int outer_ = -1;  // The phase it interrupted; −1: not timed.
};

}  // namespace ampc::internal
