#pragma once

/// @file
/// solvers/qp/: the QP seam that every backend implements and every caller uses: the
/// problem (qp_problem.h); the settings, statuses, results, the QpSolver life cycle and
/// the registry of backends (this file, qp_registry.cc); `.mat` problem files
/// (qp_mat_file.h); QPs built stage by stage (stage_qp.h). docs/qp-backends.md is the
/// user's guide.
///
/// The QP backend seam: status, settings, result, the QpSolver life cycle
/// (setup → update → warm start → solve) and the registry of backends.

#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Dense>

#include "ampc/solvers/qp/qp_problem.h"

namespace ampc {

/// Outcome of a solve. Infeasibility is an answer, never an exception.
enum class QpStatus {
  kNotSolved,         ///< Solve not called yet.
  kSolved,            ///< Converged to the requested tolerances.
  kSolvedInaccurate,  ///< Converged only to relaxed tolerances.
  kPrimalInfeasible,  ///< A certificate of primal infeasibility was found.
  kDualInfeasible,    ///< A certificate of dual infeasibility (unbounded) was found.
  kMaxIterations,     ///< Iteration limit reached.
  kTimeLimit,         ///< Time limit reached.
  kNumericalError,    ///< Factorization failed or iterates diverged.
  kInvalidInput,      ///< Problem data rejected at the seam (see QpResult::message).
  kUnsupported,       ///< This backend cannot take the problem (see message).
};

/// The snake_case name of a status, as in the qp-bench JSON ("solved", ...).
std::string_view to_string(QpStatus status);

/// The linear-algebra engine of the "ipm" backend's Newton systems.
enum class IpmEngine {
  kAuto,     ///< Chosen at Setup: Riccati for a QP with stages, else by size and cost.
  kKkt,      ///< The sparse quasi-definite KKT matrix, SuiteSparse LDLᵀ with AMD.
  kNormal,   ///< Sparse normal equations, CHOLMOD supernodal Cholesky.
  kDense,    ///< Dense normal equations, dense Cholesky (n ≤ 1000).
  kRiccati,  ///< A Riccati recursion over the stages (QpProblem::stages required).
};

/// The configuration name of an engine: "auto", "kkt", "normal", "dense", "riccati".
std::string_view to_string(IpmEngine engine);

/// The engine named `name` (as to_string gives it), for configuration files and
/// command lines.
/// @throws std::invalid_argument for any other name, listing the valid ones.
IpmEngine ParseIpmEngine(std::string_view name);

/// Settings of the "admm" backend (see admm_solver.h).
struct AdmmSettings {
  double rho = 0.1;             ///< Initial ADMM step size ρ (scaled problem), > 0.
  bool adaptive_rho = true;     ///< Adapt ρ from the ratio of the residuals.
  double alpha = 1.6;           ///< Over-relaxation, in (0, 2).
  bool polish = true;           ///< Polish the solution on the guessed active set.
  int scaling_iterations = 10;  ///< Ruiz equilibration passes, ≥ 0.

  /// @throws std::invalid_argument naming the first field out of range
  ///         ("settings.admm.rho must be > 0").
  void Validate() const;
};

/// What the "ipm" backend's iteration spends its work on, in the manner of HPIPM's
/// modes (Frison and Diehl 2020): kRobust refines every solve and checks every
/// safeguard; kSpeed does only what the iterate needs (ipm_solver.h says what each
/// mode does).
enum class IpmMode {
  kRobust,  ///< Refinement and safeguards on every iteration.
  kSpeed,   ///< Fewer refinements and checks per iteration, for MPC-sized problems.
};

/// The configuration name of a mode: "robust" or "speed".
std::string_view to_string(IpmMode mode);

/// The mode named `name` (as to_string gives it), for configuration files and command
/// lines.
/// @throws std::invalid_argument naming the value and the modes there are.
IpmMode ParseIpmMode(std::string_view name);

/// Which copy of the dense kernels the "ipm" backend's Riccati engine runs: an AVX2 +
/// FMA one and an SSE2 one, which round differently (each the same way on every run).
enum class IpmDenseKernels {
  kStartup,   ///< Chosen once at start-up: AVX2 + FMA where the CPU has it, unless the
              ///< environment variable AMPC_DENSE_KERNELS is "baseline".
  kBaseline,  ///< The SSE2 copy, on any CPU.
  kAvx2,      ///< The AVX2 + FMA copy (Setup: kUnsupported on a CPU without it).
};

/// Settings of the "ipm" backend (see ipm_solver.h). Weights ρ, δ and margins are on
/// the scaled problem.
struct IpmSettings {
  IpmEngine engine = IpmEngine::kAuto;  ///< The Newton-system engine.
  IpmMode mode = IpmMode::kRobust;      ///< What each iteration computes.
  int scaling_iterations = 10;          ///< Ruiz equilibration passes, ≥ 0.
  double rho_init = 1e-6;    ///< Primal proximal weight ρ at a cold start, > 0.
  double delta_init = 1e-4;  ///< Dual proximal weight δ at a cold start, > 0.
  /// Lower bound of ρ and of δ (of δ of the equality rows always, of the inequality
  /// rows until a stall lowers their floor), > 0.
  double reg_min = 1e-9;
  double delta_min = 1e-12;  ///< Lowest floor of δ of inequality rows, in (0, reg_min].
  double reg_max = 1e2;  ///< Upper bound of ρ, δ when raised after a failure, ≥ reg_min.
  double tau = 0.99;     ///< Fraction to the boundary of the step lengths, in (0, 1).
  double eps_infeasible = 1e-6;   ///< Relative tolerance of the certificates, > 0.
  int infeasible_iterations = 3;  ///< Iterations a certificate must hold in a row, ≥ 1.
  /// Factor on the tolerances below which an unfinished solve is "inaccurate", ≥ 1.
  double inaccurate_factor = 10.0;
  double warm_margin = 1e-3;  ///< Interior margin of the slacks of a warm start, > 0.
  int dense_max_n = 1000;     ///< Most variables of the dense engine, ≥ 1.
  int refinements = 3;        ///< Iterative refinement steps of a KKT solve, ≥ 0.
  /// kAuto takes the sparse normal equations over the KKT LDLᵀ when the KKT
  /// factorization costs more than normal_min_flops (≥ 0) and the normal matrix's
  /// Cholesky factor fewer than normal_flop_ratio (> 0) times as many flops; never when
  /// AᵀA could hold more than normal_max_entries (≥ 0) entries.
  ///@{
  double normal_min_flops = 1e8;
  double normal_flop_ratio = 2.0;
  double normal_max_entries = 3e7;
  ///@}
  /// The centring floor is raised, when the residuals stall, up to this times the
  /// relative gap tolerance, > 0.
  double mu_floor = 1e-3;
  /// Iterations a relative gap must hold (unless it stops halving) to be accepted, ≥ 1.
  int relative_gap_iterations = 5;
  /// Iterations without halving the primal residual that lower δ's floor, ≥ 1.
  int primal_stall_iterations = 10;
  /// Iterations without halving the dual residual of a primal-feasible iterate after
  /// which the Newton matrix takes the regularization of the unscaled cost (cρ, δ/c for
  /// a cost scaling c < 1), then ρ's floor goes a decade lower (to delta_min), ≥ 1.
  int dual_stall_iterations = 10;
  /// The Riccati engine's dense kernels.
  IpmDenseKernels dense_kernels = IpmDenseKernels::kStartup;

  /// @throws std::invalid_argument naming the first field out of range
  ///         ("settings.ipm.tau must be in (0, 1)").
  void Validate() const;
};

/// Settings of the "active_set" backend (see active_set_solver.h).
struct ActiveSetSettings {
  /// Proximal regularization δ > 0 added to P where P is not positive definite.
  double proximal = 1e-8;

  /// @throws std::invalid_argument when proximal is not > 0
  ///         ("settings.active_set.proximal must be > 0").
  void Validate() const;
};

/// Settings of a QP solve: those common to all backends, and each backend's own.
/// Defaults are deterministic.
struct QpSettings {
  double eps_abs = 1e-6;       ///< Absolute tolerance on primal and dual residuals, > 0.
  double eps_rel = 0.0;        ///< Relative tolerance (scaled by problem data), ≥ 0.
  int max_iterations = 10000;  ///< Iteration limit, ≥ 1 (backend's own iteration unit).
  double time_limit_s = std::numeric_limits<double>::infinity();  ///< Wall time, s, > 0.
  bool warm_start = true;  ///< Use the previous solution / warm start given.
  bool verbose = false;    ///< Backend prints its progress.
  /// Also test P ⪰ 0 at the seam, by CheckPositiveSemidefinite, before the backend's
  /// set-up (diagnosis). Off by default: every backend detects a P that is not positive
  /// semidefinite in its own factorization and refuses it (kInvalidInput) anyway.
  bool check_convexity = false;
  AdmmSettings admm;             ///< The "admm" backend's.
  IpmSettings ipm;               ///< The "ipm" backend's.
  ActiveSetSettings active_set;  ///< The "active_set" backend's.

  /// Validates the common fields, then admm, ipm and active_set.
  /// @throws std::invalid_argument naming the first field out of range.
  void Validate() const;

  static QpSettings ForMpc();        ///< Small QPs solved every sample: warm, fast.
  static QpSettings HighAccuracy();  ///< Tight tolerances for reference solutions.
};

/// What a solve produced. Residuals are always computed at the seam on the original
/// (unscaled) problem.
struct QpResult {
  QpStatus status = QpStatus::kNotSolved;  ///< The outcome.
  std::string message;  ///< Reason for kInvalidInput / kUnsupported, else details.
  Eigen::VectorXd x;    ///< n primal solution.
  Eigen::VectorXd y;    ///< m constraint multipliers (sign: see QpResiduals).
  double objective = std::numeric_limits<double>::quiet_NaN();  ///< Includes r.
  /// The residuals of (x, y) (QpResiduals), computed at the seam; NaN without x.
  ///@{
  double primal_residual = std::numeric_limits<double>::quiet_NaN();
  double dual_residual = std::numeric_limits<double>::quiet_NaN();
  double duality_gap = std::numeric_limits<double>::quiet_NaN();
  ///@}
  int iterations = 0;         ///< In the backend's own unit.
  double setup_time_s = 0.0;  ///< Time in Setup (scaling, factorization), s.
  double solve_time_s = 0.0;  ///< Time in the last Solve, s.
};

/// Whether a backend can take a problem, and if not, why.
struct QpCapability {
  bool ok = true;      ///< It can.
  std::string reason;  ///< Why not, when it cannot.
};

/// A QP backend. Public methods validate once and call the protected Do* methods, so
/// backends never re-check sizes. Life cycle: Setup, then any number of
/// Update*/WarmStart/Solve. After Setup the Solve path should not allocate.
class QpSolver {
 public:
  virtual ~QpSolver() = default;

  virtual std::string_view id() const = 0;  ///< The registry id ("active_set", ...).

  /// Whether this backend can take `problem` (e.g. dense only up to some size).
  QpCapability CanSolve(const QpProblem& problem) const;

  /// Validates `problem` (ValidateQpData: O(nnz)) and `settings`, then sets the backend
  /// up (structure, factorizations). Returns kNotSolved on success, or kInvalidInput /
  /// kUnsupported with the reason in result().message; a P that is not positive
  /// semidefinite is refused with kInvalidInput by the backend's factorization (with
  /// NotConvexMessage), or by the seam when settings.check_convexity.
  /// @throws std::invalid_argument for invalid settings.
  QpStatus Setup(const QpProblem& problem, const QpSettings& settings);

  /// Replaces q, l and u (sizes must match the problem set up). Empty vectors are kept.
  /// Vectors with NaN/Inf in q, NaN in l or u, or l > u make the next Solve return
  /// kInvalidInput; a later valid update makes the solver usable again.
  /// @throws std::invalid_argument on a size mismatch or before Setup.
  void UpdateVectors(const Eigen::VectorXd& q, const Eigen::VectorXd& l,
                     const Eigen::VectorXd& u);

  /// Replaces P and A by matrices of the same sizes (and, for sparse storage, the same
  /// sparsity pattern); an empty QpMatrix leaves that matrix unchanged. On a problem set
  /// up on valid data only what an update can change is checked (ValidateQpMatrixValues:
  /// NaN/Inf, symmetry of P; O(nnz), no allocation), and the backend updates in place
  /// (DoUpdateMatrices); else the whole problem is validated and set up again. The next
  /// Solve returns kInvalidInput when the values are refused (also a P the backend's
  /// factorization finds not positive semidefinite).
  /// @throws std::invalid_argument on a size or pattern mismatch or before Setup.
  void UpdateMatrices(const QpMatrix& P, const QpMatrix& A);

  /// Starts the next solve from (x, y); either may be empty.
  /// @throws std::invalid_argument on a size mismatch.
  void WarmStart(const Eigen::VectorXd& x, const Eigen::VectorXd& y);

  /// Solves the problem as set up and updated; the result stays owned by the solver.
  const QpResult& Solve();

  /// One-shot convenience: Setup then Solve.
  QpResult Solve(const QpProblem& problem, const QpSettings& settings);

  const QpResult& result() const { return result_; }        ///< The last solve's result.
  const QpProblem& problem() const { return problem_; }     ///< As set up and updated.
  const QpSettings& settings() const { return settings_; }  ///< As set up.

 protected:
  /// Backend capability; the default accepts every valid problem.
  virtual QpCapability DoCanSolve(const QpProblem& problem) const;
  /// Prepare for problem() and settings() (already validated).
  virtual void DoSetup() = 0;
  /// problem() has new q, l, u. The default does nothing.
  virtual void DoUpdateVectors() {}
  /// problem() has new P and/or A values. The default calls DoSetup().
  virtual void DoUpdateMatrices() { DoSetup(); }
  /// Warm start (x, y), sizes checked; either may be empty.
  virtual void DoWarmStart(const Eigen::VectorXd& x, const Eigen::VectorXd& y) = 0;
  /// Fill status, x, y, iterations (and message); the seam computes objective,
  /// residuals and timing afterwards.
  virtual void DoSolve(QpResult* result) = 0;

  /// The problem, for a backend that rewrites it in place (e.g. scaling).
  QpProblem& mutable_problem() { return problem_; }

  /// Called from DoSetup or DoUpdateMatrices: the data are refused (kInvalidInput with
  /// `reason`, e.g. NotConvexMessage when the backend's factorization shows that P is
  /// not positive semidefinite); Solve returns that until a valid update.
  void RejectProblem(std::string reason);

 private:
  // After DoSetup / DoUpdateMatrices: a RejectProblem becomes the kInvalidInput result.
  bool TakeRejection();

  QpProblem problem_;
  QpSettings settings_;
  QpResult result_;
  QpResidualWorkspace residual_workspace_;  // So that Solve does not allocate.
  bool is_setup_ = false;
  bool setup_ok_ = false;
  bool vectors_invalid_ = false;  // Set up on valid data, then given invalid vectors.
  bool rejected_ = false;         // The backend called RejectProblem.
  std::string rejection_;
};

/// One entry of the registry.
struct QpSolverInfo {
  std::string id;           ///< "active_set", "admm", "ipopt".
  std::string description;  ///< One line.
  bool available = false;   ///< Compiled into this build.
};

/// Every backend the toolkit knows, also those not compiled in (available = false).
std::vector<QpSolverInfo> ListQpSolvers();

/// Creates the backend `id`.
/// @throws std::invalid_argument for an unknown id (listing the known ones), or when
///         the backend is not available in this build.
std::unique_ptr<QpSolver> MakeQpSolver(std::string_view id);

}  // namespace ampc
