#pragma once

/// @file
/// solvers/active_set/: the "active_set" backend, one class behind the QP seam
/// (MakeQpSolver("active_set")), for small dense QPs such as the condensed MPC.
///
/// The "active_set" QP backend: a dense dual active-set method (Goldfarb & Idnani,
/// Math. Programming 27, 1983) on a Cholesky factor of the Hessian, wrapped in a
/// proximal-point outer loop so that positive semidefinite (singular) P is accepted.
///
/// Problem: @f$ \min \tfrac12 x^T P x + q^T x + r @f$ s.t. @f$ l \le A x \le u @f$.
/// Each row is a two-sided constraint, active at most at one side; rows with l = u are
/// equalities (always kept once in the working set); rows with both bounds infinite are
/// ignored.
///
/// Proximal outer loop: with @f$ G = P + \delta I @f$ factored once as
/// @f$ G = L L^T @f$, each outer iteration k solves
/// @f[ x_{k+1} = \arg\min_{l \le Ax \le u} \tfrac12 x^T P x + q^T x
///     + \tfrac{\delta}{2}\lVert x - x_k \rVert^2 @f]
/// by Goldfarb–Idnani, warm-started from the working set of iteration k (only the
/// linear term q − δ x_k changes, so J and R stay valid). The multipliers y of the
/// inner problem satisfy @f$ P x + q + A^T y = -\delta (x_{k+1} - x_k) @f$, so the
/// outer loop stops as soon as the seam's residuals of the original problem,
/// ‖max(Ax − u, l − Ax, 0)‖∞ and ‖Px + q + Aᵀy‖∞, are both ≤ eps_abs, and the duality
/// gap |xᵀPx + qᵀx + support(y)| is ≤ eps_abs too or no longer halves from one outer
/// iteration to the next (at most 10 such extra iterations: on the working set the gap
/// is xᵀ times the dual residual, so a large ‖x‖ needs a smaller residual). The proximal
/// point iteration converges to a solution of the original QP whenever one exists
/// (Rockafellar 1976); for polyhedral problems (LPs and QPs) it terminates finitely.
/// δ = settings().active_set.proximal · max(1, max_ij |P_ij|), multiplied by 100 (at most
/// three times) if the Cholesky factorization of P + δI fails (P only numerically PSD).
/// That factorization is also the convexity test (the seam does not repeat it): when it
/// fails for a δ ≥ δc = ConvexityShift(P) = 1e-5·max(1, ‖P‖∞), P is not positive
/// semidefinite and Setup returns kInvalidInput with NotConvexMessage (when it only
/// succeeds beyond δc, P + δc I is factored once more to decide). Exact mode: when P
/// itself has a Cholesky factor whose smallest squared pivot is at least 1e-10 of its
/// largest (P positive definite, so convex, and not too badly conditioned), δ = 0 and one
/// inner solve is the answer (the common case of MPC Hessians, which are positive
/// definite by construction). If its residuals miss eps_abs (rounding), the solve
/// continues in the proximal loop above, from that working set and x as centre; the
/// factor stays proximal until the matrices change. Where P is flat along the optimal
/// face the proximal steps repeat (x moves by the same vector each outer iteration, the
/// dual residual stays constant); when two consecutive steps agree to 10 %, the next
/// centre is extrapolated along the step, x_k + β (x_k − x_{k−1}), with β = 1, 2, 4, ...
/// while they keep agreeing, and β = 0 otherwise. This only moves the centre; the
/// stopping test is unchanged.
///
/// Inner method: J = L⁻ᵀ Q with L⁻¹N = Q [R; 0] for the working-set normals N; adding
/// and dropping a constraint update J and R by Givens rotations. Most violated
/// constraint first, violation measured per unit row norm ‖a_i‖₂.
///
/// Tolerances (all documented, none user-tunable beyond QpSettings):
/// - a row counts as violated when its absolute violation exceeds 0.1 · eps_abs;
/// - a new normal is linearly dependent on the working set when the part of Jᵀn
///   outside the working set has norm ≤ 1e-12 · ‖Jᵀn‖ (then only a dual step is
///   taken, and if no multiplier can decrease the problem is primal infeasible);
/// - at the end of every inner solve x and the multipliers are recomputed from the
///   factors (one step of refinement) and the search resumes if that moved the point.
///
/// Status:
/// - kPrimalInfeasible: a violated constraint can be neither added (it is dependent on
///   the working set) nor made room for (no multiplier can be decreased): the dual of
///   the inner problem is unbounded, hence the original is infeasible, by the amount of
///   the violation v. Only reported when v > max(eps_abs, 1e-9·max(1, |b|, ‖a‖₁‖x‖∞));
///   a smaller v is rounding in a degenerate working set: that row is set aside for the
///   rest of the inner solve and the outer loop's residual test judges the result.
/// - kSolvedInaccurate: the outer loop stalled (20 outer iterations without a 10 %
///   decrease of the dual residual) with both residuals ≤ 1000 · eps_abs.
/// - kDualInfeasible: the proximal steps d = x_{k+1} − x_k certify unboundedness:
///   with d̂ = d/‖d‖∞, ‖P d̂‖∞ ≤ 1e-6·max(1,‖P‖max), qᵀd̂ ≤ −1e-6·max(1,‖q‖∞), and
///   (A d̂)_i ≤ 1e-6·‖a_i‖₁ on rows with finite u, ≥ −1e-6·‖a_i‖₁ on rows with finite l.
/// - kMaxIterations: settings().max_iterations working-set changes (adds and drops of
///   the dual iterations, summed over the outer loop; QpResult::iterations counts them;
///   the equalities put into the initial working set are not counted), or 200
///   proximal iterations.
/// - kTimeLimit: settings().time_limit_s elapsed (checked every working-set change).
/// - kInvalidInput (at Setup / UpdateMatrices): P is not positive semidefinite (above).
/// - kNumericalError: the Cholesky factorization of P + δI failed for every δ although
///   P + δc I has one, or the outer loop stalled with a residual above 1000 · eps_abs.
///
/// Warm start: when settings().warm_start, the working set (and, if P and A did not
/// change, the factors J and R) of the last Solve are kept and the next Solve starts
/// from them, with the last x as proximal centre; WarmStart(x, y) instead takes x as
/// the proximal centre and derives the working set from the sign pattern of y (y_i > 0:
/// upper bound active, y_i < 0: lower bound active). Multipliers that are negative for
/// the new data are dropped before the dual iterations start.
///
/// Set-up: A in compressed row storage (one pass over the data), P used in the storage
/// given (a sparse P at least 1/8 full is multiplied as dense from the strict upper
/// triangle of G's storage), G = P + δI factored in place (left-looking Cholesky,
/// n³/3 flops in vectorized matrix-vector products). The first Solve starts from the
/// unconstrained minimiser −G⁻¹q by two triangular solves with L, without re-factoring;
/// J0 = L⁻ᵀ (another n³/3 flops, forward substitution by column axpys) is formed only
/// when a constraint enters the working set or after 4 such solves, so that a problem
/// whose unconstrained minimiser is feasible never pays for it. Residuals inside the
/// solve sum Aᵀy over the working set only.
///
/// Capability: dense factors of size n × n; problems with n > 5000 or m > 20000 are
/// refused (kUnsupported). After Setup, Solve does not allocate.

#include <memory>
#include <string_view>
#include <vector>

#include <Eigen/Dense>
#include <Eigen/SparseCore>

#include "ampc/solvers/qp/qp_solver.h"

namespace ampc {

/// The Goldfarb–Idnani dual active-set backend with a proximal outer loop (see file
/// comment for the algorithm, tolerances and statuses).
class ActiveSetSolver final : public QpSolver {
 public:
  static constexpr int kMaxVariables = 5000;          ///< Largest n accepted.
  static constexpr int kMaxConstraints = 20000;       ///< Largest m accepted.
  static constexpr int kMaxProximalIterations = 200;  ///< Outer-loop limit.

  std::string_view id() const override { return "active_set"; }

  /// The proximal weight δ of the current factorization: 0 in exact mode, else
  /// ≥ settings().active_set.proximal.
  double proximal_weight() const { return delta_; }
  /// Number of proximal (outer) iterations of the last Solve.
  int proximal_iterations() const { return outer_iterations_; }

 protected:
  QpCapability DoCanSolve(const QpProblem& problem) const override;
  void DoSetup() override;
  void DoUpdateVectors() override;
  void DoUpdateMatrices() override;
  void DoWarmStart(const Eigen::VectorXd& x, const Eigen::VectorXd& y) override;
  void DoSolve(QpResult* result) override;

 private:
  using RowMatrix = Eigen::SparseMatrix<double, Eigen::RowMajor, int>;

  enum class InnerStatus {
    kOptimal,
    kInfeasible,
    kMaxIterations,
    kTimeLimit,
    kNumericalError
  };

  // A_ in row storage, its row norms, δ and the factorization of P + δI, from the
  // problem's P and A (sizes as set up; no allocation after the first call). An
  // update of a dense A refreshes the values in the row pattern it already has.
  void LoadMatrices(bool update);
  // Exact mode (factor of P, δ = 0) when P is well-conditioned positive definite, the
  // proximal factorization (FactorProximal) otherwise.
  void Factorize();
  // G_ ← factor of P + δI with the proximal δ; the convexity test; may reject.
  void FactorProximal();
  // J0 to be formed anew from the current factor (lazily, FormJ).
  void ResetInverseFactor();
  // Exact mode missed the residuals: proximal factor, working set kept, x as centre.
  // False when the working set could not be rebuilt.
  bool LeaveExactMode();
  // Lower triangle of *g ← Cholesky factor of P + delta·I (n × n, sized by the caller;
  // for sparse P its strict upper triangle ← P's); false when P + delta·I is not
  // numerically positive definite.
  bool FactorShifted(double delta, Eigen::MatrixXd* g);
  // y = P x (n), for either storage, without allocation.
  void MultiplyP(const Eigen::VectorXd& x, Eigen::VectorXd* y) const;
  void ResetFactors();
  void ClassifyRows();
  bool AddToFactors(int row, int sign, bool equality);
  void DropFromFactors(int position);
  // d = Jᵀ(sign·a_row), forming J first if needed; false when J0 is not finite.
  bool ComputeNormalProduct(int row, int sign);
  // Forms J0 = L⁻ᵀ if not yet done and sets J = J0 if a reset is pending; false when
  // J0 is not finite.
  bool FormJ();
  void ComputeEqpSolution();
  bool DropNegativeMultipliers();
  // False when J could not be formed (kNumericalError).
  bool RebuildWorkingSet(const std::vector<int>& rows, const std::vector<int>& signs);
  InnerStatus SolveInner();
  double Bound(int row, int sign) const;
  void MultipliersToY(Eigen::VectorXd* y) const;
  void Residuals(const Eigen::VectorXd& y, double* primal, double* dual, double* gap);
  bool UnboundedDirection();
  bool OutOfTime() const;

  // Problem data in the backend's own form.
  int n_ = 0;
  int m_ = 0;
  RowMatrix A_;                // m × n, row access for the normals.
  Eigen::VectorXd row_norm_;   // ‖a_i‖₂.
  Eigen::VectorXd row_norm1_;  // ‖a_i‖₁.
  Eigen::VectorXi row_kind_;   // 0 ignored, 1 inequality, 2 equality.
  double delta_ = 0.0;
  bool exact_ = false;  // δ = 0: one inner solve per Solve (see Factorize).
  double p_max_ = 0.0;
  double feasibility_tol_ = 0.0;

  // Factors: G = L Lᵀ (L in the lower triangle of G_), J0 = L⁻ᵀ, J = L⁻ᵀ Q, R (q × q
  // upper triangular in the top-left corner).
  Eigen::MatrixXd G_;
  Eigen::VectorXd p_diag_;  // diag(P) for MultiplyP when p_in_g_.
  bool p_in_g_ = false;     // Sparse P multiplied from G_'s strict upper triangle.
  Eigen::MatrixXd J0_;
  Eigen::MatrixXd J_;
  Eigen::MatrixXd R_;
  bool factors_ok_ = false;
  bool factors_valid_ = false;  // J, R match the working set below.
  bool j0_formed_ = false;      // J0_ holds L⁻ᵀ of the current factor.
  bool j0_finite_ = false;      // ... and it is finite.
  bool j_pending_ = true;       // J_ must be reset to J0 before use (q_ = 0 then).
  int lazy_solves_ = 0;         // Solves by L alone since the factorization.

  // Working set: positions 0..q_-1.
  int q_ = 0;
  Eigen::VectorXi active_row_;
  Eigen::VectorXi active_sign_;  // +1: n = a_i, b = l_i; −1: n = −a_i, b = −u_i.
  Eigen::VectorXi active_eq_;    // 1 for equalities (never dropped).
  Eigen::VectorXd u_;            // Multipliers of the working set (GI sign, ≥ 0 ineq).
  Eigen::VectorXi position_;     // m: position in the working set or −1.
  Eigen::VectorXi set_aside_;    // m: 1 for rows skipped in this inner solve.

  // Iterates and workspaces (sized in DoSetup).
  Eigen::VectorXd x_;
  Eigen::VectorXd center_;
  Eigen::VectorXd a_;  // Linear term q − δ x_k.
  Eigen::VectorXd d_;
  Eigen::VectorXd z_;
  Eigen::VectorXd r_;
  Eigen::VectorXd w_;
  Eigen::VectorXd v_;
  Eigen::VectorXd ax_;
  bool ax_fresh_ = false;  // ax_ = A x_ for the current x_.
  Eigen::VectorXd px_;
  Eigen::VectorXd grad_;
  Eigen::VectorXd y_;
  Eigen::VectorXd step_;       // x_{k+1} − x_k (centre).
  Eigen::VectorXd step_prev_;  // The step before.
  Eigen::VectorXd direction_;
  Eigen::VectorXd ad_;
  std::vector<int> warm_rows_;
  std::vector<int> warm_signs_;

  // Warm-start state.
  bool have_center_ = false;
  bool pending_working_set_ = false;

  // Per-solve counters.
  int iterations_ = 0;
  int outer_iterations_ = 0;
  double deadline_ = 0.0;  // steady_clock seconds.
};

/// Creates the "active_set" backend (registry factory).
std::unique_ptr<QpSolver> MakeActiveSetSolver();

}  // namespace ampc
