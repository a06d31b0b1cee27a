#pragma once

/// @file
/// solvers/ipm/: the "ipm" backend. The method (set-up, update, the iteration) is
/// ipm_solver.cc; its linear algebra sits behind one engine interface
/// (ipm_engine_internal.h, chosen once at Setup), one file per engine: ipm_kkt_engine.cc,
/// ipm_normal_engine.cc, ipm_dense_engine.cc, ipm_riccati_engine.cc (with its block
/// arena, ipm_block_arena.cc); ipm_rows.cc sorts the rows of A.
///
/// The "ipm" QP backend: a proximal primal-dual interior-point method in the manner of
/// PIQP (Schwan, Jiang, Kuhn, Jones 2023, "PIQP: a proximal interior-point quadratic
/// programming solver"), written for ampc.
///
/// The rows of l ≤ Ax ≤ u are sorted once: equalities (l = u), variable bounds (rows
/// with one nonzero), general inequalities (a finite side), free rows (ignored, y = 0).
/// Every finite side of an inequality gets a slack s ≥ 0 and a multiplier z ≥ 0. Each
/// iteration is one step of the proximal method of multipliers whose centres are the
/// current iterate (ξ = x, λ = y, ν = z): the residuals are those of the original KKT
/// conditions, and the Newton matrix is the quasi-definite
/// @f[ K = \begin{bmatrix} P + \rho I + G_b^T \Theta_b G_b & A_e^T & A_g^T
///     \\ A_e & -\delta I & 0 \\ A_g & 0 & -\Theta_g^{-1} \end{bmatrix},\qquad
///     \Theta_i = \sum_{\text{sides}} (s_i / z_i + \delta)^{-1}, @f]
/// so that a singular P, free variables and redundant or degenerate constraints need
/// no special treatment (ρ, δ > 0). The step is Mehrotra's predictor–corrector with
/// separate primal and dual step lengths (fraction to the boundary 0.99); ρ and δ
/// shrink with the barrier parameter μ down to 1e-9 (δ of inequality rows down to 1e-12
/// while a feasible iterate's gap stalls) and grow again when a factorization
/// loses the inertia (n positive, the rest negative pivots). When the dual residual of a
/// primal-feasible iterate has not halved in settings().ipm.dual_stall_iterations, the
/// Newton matrix takes the regularization of the problem with its cost unscaled (cρ and
/// δ/c, c < 1 the cost scaling); at a further stall (at once when c ≥ 1) ρ's floor goes
/// a decade lower.
///
/// Engines (settings().ipm.engine; kAuto picks in this order):
/// - kRiccati, for a QP with stages (QpProblem::stages, see stage_qp.h) that fit: P has
///   only within-stage blocks (x_k, u_k with x_k, u_k), every row of A other than the
///   dynamics touches one stage, the dynamics rows of stage k are equalities touching
///   x_k, u_k and x_{k+1} only, with a diagonal x_{k+1} block M_k of nonzero entries.
///   The bound rows (Θ_b), the stage's own general rows (Θ_g) and equality rows (1/δ)
///   are eliminated into the stage block H_k = [Q_k S_kᵀ; S_k R_k] + ρI + …; the
///   dynamics rows [G_k M_k] (G_k on x_k, u_k) are taken without dual regularization
///   (0 on their diagonal of K, where the sparse engines put −δ: a Riccati recursion
///   needs none, since ρ > 0 keeps every P_k positive definite) and solved exactly:
///   x_{k+1} = M_k⁻¹(e_k − G_k w_k), and with the cost-to-go
///   P_{k+1} x_{k+1} + M_k λ_k = p_{k+1} of the later stages, λ_k = M_k⁻¹(p_{k+1} −
///   P_{k+1} x_{k+1}), so H_k + G_kᵀM_k⁻¹P_{k+1}M_k⁻¹G_k is the block to reduce
///   (Cholesky of H_uu, then P_k = the Schur complement on x_k, Cholesky). The step is
///   the Newton step of that K, the method of multipliers with δ = 0 on the dynamics
///   rows: the same fixed point as the other engines, not the same iterates. Backward
///   pass, forward pass, O(N (n_x + n_u)³); dense Eigen blocks sized at Setup. A factor
///   that is not positive definite is a lost inertia (as a wrong pivot count of the
///   LDLᵀ). The Cholesky factor L of P_{k+1} gives the update as VVᵀ, V = G_kᵀM_k⁻¹L;
///   the Cholesky factors of H_uu and P_k overwrite their blocks of H_k, and W =
///   L_u⁻¹H_ux is kept as Wᵀ (n_x × n_u): P_k = H_xx − WᵀW, and the passes need no
///   H_uu⁻¹H_ux.
///   A stage's rows of equal values (a two-sided bound written as two one-sided rows)
///   share one term of the rank update, with their weights summed. K is never
///   assembled: the iterative refinement's residual b − Kv is computed from the stage
///   blocks. The Ruiz scaling is diagonal and positive, so it keeps the
///   structure (M_k stays diagonal). The blocks' kernels run an AVX2 + FMA copy where
///   the CPU has both, else an SSE2 one; they round differently. The choice is made once
///   at start-up (the environment variable AMPC_DENSE_KERNELS=baseline selects the SSE2
///   copy on any CPU), or per solver by settings().ipm.dense_kernels.
///   Forced without fitting stages, Setup returns kUnsupported with the reason.
/// - kDense: n ≤ settings().ipm.dense_max_n (1000) and either dense storage or, stored
///   sparse, a P a quarter full or more with no equality rows and at most n general rows
///   (IpmMode::kSpeed: also where its flops are under 3 × the KKT LDLᵀ's): the bounds and
///   inequalities eliminated into the n × n normal matrix P + ρI + A_eᵀA_e/δ + Aᵀ Θ A,
///   factored in place by a dense Cholesky (Eigen LLT). Forced, sparse storage is
///   converted (n > dense_max_n: kUnsupported).
/// - kKkt: K factored by a sparse LDLᵀ (SuiteSparse LDL, AMD ordering): the symbolic
///   analysis once per Setup, a numeric factorization per iteration, two solves
///   (predictor, corrector) each with iterative refinement.
/// - kNormal: the same normal matrix in sparse form, factored by CHOLMOD's supernodal
///   Cholesky (symbolic analysis once). kAuto takes it over kKkt for large sparse
///   problems whose KKT factorization would cost more than
///   settings().ipm.normal_min_flops (1e8) flops, when its flop count is below
///   settings().ipm.normal_flop_ratio (2) times the KKT's and AᵀA stays sparse
///   (settings().ipm.normal_max_entries).
/// UpdateMatrices with values of the same nonzero pattern keeps the symbolic analysis of
/// the kKkt and kRiccati engines; the others set up again.
///
/// Data are Ruiz equilibrated (settings().ipm.scaling_iterations passes; none in
/// IpmMode::kSpeed on the Riccati engine) with cost scaling. Termination on the unscaled
/// problem: primal and dual residuals (QpResiduals) ≤ eps_abs + eps_rel·(data norms), and
/// duality gap ≤ eps_abs (absolute), or ≤ 0.2·eps_abs·max(1, |f|) once that has held 5
/// iterations or stopped halving; the centring target σμ is floored (0.1·eps_abs, raised
/// when the residuals stall). The dual regularization δ of inequality rows goes below its
/// floor 1e-9 (a decade at a time, to 1e-12) when the primal residual stalls or the gap
/// stalls at a feasible iterate. Primal infeasibility: the multiplier step δy satisfies
/// ‖Aᵀδy‖∞ ≤ ε‖δy‖∞ and uᵀδy₊ + lᵀδy₋ < −ε‖δy‖∞; dual infeasibility: the primal step δx
/// satisfies ‖Pδx‖∞ ≤ ε‖δx‖∞, qᵀδx < −ε‖δx‖∞ and Aδx in the recession cone of [l, u] (ε =
/// 1e-6 relative; each must hold on 3 consecutive iterations while the corresponding
/// residual exceeds its tolerance). Warm start (settings().warm_start): from the previous
/// solution or WarmStart(x, y), the slacks and multipliers pushed into the interior by a
/// margin 1e-3 (scaled). settings().time_limit_s bounds Solve. A P that the convexity
/// test of ConvexityShift refuses is rejected at Setup. The numbers above (1e-9, 1e-12,
/// 0.99, 1e-6, 3, 1e-3, 1000, …) are the defaults of settings().ipm (IpmSettings), where
/// each is a documented field.

#include <array>
#include <memory>
#include <string_view>

#include <Eigen/Dense>

#include "ampc/solvers/qp/qp_solver.h"

namespace ampc {

/// Where the last Setup and Solve of an IpmSolver spent their time, per phase (when
/// IpmSolver::set_profiling is on; else every time is 0 and no clock is read), and what
/// they counted (always).
struct IpmProfile {
  /// The phases: every moment of Setup and Solve is charged to exactly one (a phase
  /// inside another, as the engine's factorization inside the starting point's, is
  /// charged to the inner one alone).
  enum Phase : int {
    kScaling,        ///< Ruiz equilibration and the scaled vectors (set-up).
    kAnalysis,       ///< The engine's choice and symbolic analysis (set-up).
    kConvexity,      ///< The convexity test (set-up).
    kStart,          ///< The starting point, besides its factorization and solve.
    kResiduals,      ///< Residuals, their norms, the termination and stall checks.
    kAssembly,       ///< The Newton matrix's values (KKT or normal matrix).
    kFactorization,  ///< Its numeric factorization.
    kSolve,          ///< The Newton systems' right-hand sides and solves.
    kRefinement,     ///< Iterative refinement: residuals of K and correction solves.
    kStep,           ///< Weights, step recovery, step lengths and the update.
    kCertificates,   ///< The infeasibility certificates.
    kOther,          ///< The rest (copies, the seam's own work inside the calls).
    kPhaseCount,     ///< The number of phases.
  };
  std::array<double, kPhaseCount> seconds{};  ///< Time per phase, s.
  int factorizations = 0;  ///< Numeric factorizations of the Newton matrix (Solve).
  int solves = 0;          ///< Solves with a factor, refinement steps not counted.
  int refinements = 0;     ///< Iterative refinement steps (a correction solve each).
  /// Residuals b − Kv computed to decide on refinement (the Riccati engine's; 0 in
  /// IpmMode::kSpeed, where it computes none).
  int residuals = 0;
  /// Ruiz equilibration passes of the last Setup or matrix update (0 in IpmMode::kSpeed
  /// on the Riccati engine, which scales nothing).
  int scaling_passes = 0;
  /// The phase's name ("factorization").
  static std::string_view name(Phase phase);
};

/// The proximal interior-point backend (id "ipm"); takes dense or sparse storage.
class IpmSolver : public QpSolver {
 public:
  IpmSolver();
  ~IpmSolver() override;
  IpmSolver(const IpmSolver&) = delete;
  IpmSolver& operator=(const IpmSolver&) = delete;

  std::string_view id() const override { return "ipm"; }

  /// Whether the last Setup chose the dense normal-equations path.
  /// @return false before Setup.
  bool uses_dense_path() const;
  /// Whether the last Setup chose the sparse normal equations (CHOLMOD supernodal).
  /// @return false before Setup, for dense problems and for the KKT LDLᵀ engine.
  bool uses_normal_equations() const;
  /// Whether the last Setup chose the Riccati recursion over the stages.
  /// @return false before Setup and for a QP without (fitting) stages.
  bool uses_riccati() const;
  /// Number of numeric factorizations in the last Solve.
  /// @return 0 before the first Solve.
  int factorizations() const;
  /// Whether the next Setups and Solves time their phases (profile()); off by default,
  /// when no clock is read.
  void set_profiling(bool on);
  /// Phase times (set_profiling) and counts of the last Setup and Solve: the
  /// set-up phases are reset by Setup and the matrix update, the others by Solve.
  const IpmProfile& profile() const;

 protected:
  /// Refuses (kUnsupported) a forced settings().ipm.engine the problem cannot take:
  /// kRiccati without fitting stages, kDense beyond 1000 variables. (CanSolve outside
  /// Setup judges by the settings of the last Setup.)
  QpCapability DoCanSolve(const QpProblem& problem) const override;
  void DoSetup() override;
  void DoUpdateVectors() override;
  /// Values only: keeps the symbolic analysis of the KKT and Riccati engines (same
  /// nonzero pattern); the other engines are set up again.
  void DoUpdateMatrices() override;
  void DoWarmStart(const Eigen::VectorXd& x, const Eigen::VectorXd& y) override;
  void DoSolve(QpResult* result) override;

 private:
  struct Workspace;
  // The end of a set-up or matrix update: the convexity test, then ready to solve.
  void FinishSetup();
  std::unique_ptr<Workspace> w_;
};

/// Creates the "ipm" backend (the registry's factory).
/// @return a new IpmSolver.
std::unique_ptr<QpSolver> MakeIpmSolver();

}  // namespace ampc
