#pragma once

/// @file
/// The linear MPC problem (paper eq. 18–25) shared by the condensed, the sparse and the
/// stage-wise formulations: its description (horizons, move blocking, weights, bounds,
/// soft output constraints), the per-step data (stage models, state, references, measured
/// disturbances), the plan read back from a QP solution, and the builder interface that
/// turns the problem into a QpProblem for the QP seam.
///
/// Prediction model of stage i = 0 … p−1 (LTI: one model for all stages; LTV / frozen
/// LPV: one per stage):
/// @f[ x_{i+1} = A_i x_i + B_{u,i} u_i + B_{v,i} v_i,\qquad
///     y_{i+1} = C_i x_{i+1} + D_{v,i} v_{i+1}, @f]
/// with x_0 the current state estimate, u_{−1} the last applied input and v the measured
/// disturbances. The cost (paper eq. 23, with per-stage and per-channel weights w):
/// @f[ J = \sum_{i=0}^{p-1} \big\| W^y_i (y_{i+1} - r_{i+1}) \big\|^2
///       + \big\| W^u_i (u_i - u^r_i) \big\|^2 + \big\| W^{\Delta u}_i \Delta u_i
///       \big\|^2
///       + \sum_s \rho_\varepsilon \varepsilon_s^2 + \rho_{\varepsilon,1} \varepsilon_s,
/// @f]
/// with W diagonal, Δu_i = u_i − u_{i−1}, subject to eq. 24:
/// u_min ≤ u_i ≤ u_max, Δu_min ≤ Δu_i ≤ Δu_max, y_min − ε ≤ y_{i+1} ≤ y_max + ε (the
/// slack only on bounds declared soft), ε ≥ 0. Moves are blocked: the input is free at
/// the first step of each block and held inside it (control horizon m = number of
/// blocks).

#include <memory>
#include <string_view>
#include <vector>

#include <Eigen/Dense>

#include "ampc/solvers/qp/qp_problem.h"

namespace ampc {

/// How many slack variables soften the output bounds.
enum class MpcSlackMode {
  kPerConstraint,  ///< One ε per (stage, output) with a soft bound (the default).
  kPerOutput,      ///< One ε per output with a soft bound, shared by all stages.
  kSingle,         ///< One ε for all soft bounds (MATLAB's MPC Toolbox).
};

/// The description of a linear MPC problem: sizes, horizons, weights and constraints.
/// Fixed at set-up; what changes every sample is in MpcStepData. Weights are matrices
/// with one row per channel and either one column (all stages) or p columns (column i
/// for stage i); an empty weight means zero. Bounds are per channel, constant over the
/// horizon; an empty vector means unbounded, and ±∞ (or |v| ≥ kQpInfinity) entries mean
/// that side is unbounded.
struct MpcProblem {
  int nx = 0;  ///< Number of prediction-model states, ≥ 1.
  int nu = 0;  ///< Number of manipulated inputs, ≥ 1.
  int nv = 0;  ///< Number of measured disturbances, ≥ 0.
  int ny = 0;  ///< Number of controlled outputs, ≥ 1.

  int prediction_horizon = 10;  ///< p, ≥ 1 (paper Table 8: 10).
  /// m, 1 ≤ m ≤ p, used when move_blocks is empty: blocks of length 1, 1, …, p−m+1
  /// (paper Table 8: 2).
  int control_horizon = 2;
  /// Explicit move blocking: block lengths ≥ 1 summing to p (overrides control_horizon).
  std::vector<int> move_blocks;

  Eigen::MatrixXd output_weight;      ///< w^y: ny × 1 or ny × p, ≥ 0 (eq. 23 W_y).
  Eigen::MatrixXd input_weight;       ///< w^u: nu × 1 or nu × p, ≥ 0 (eq. 23 W_u).
  Eigen::MatrixXd input_rate_weight;  ///< w^Δu: nu × 1 or nu × p, ≥ 0 (eq. 23 W_Δu).

  Eigen::VectorXd u_min;         ///< nu or empty.
  Eigen::VectorXd u_max;         ///< nu or empty.
  Eigen::VectorXd du_min;        ///< nu or empty (Δu bound, per sample).
  Eigen::VectorXd du_max;        ///< nu or empty.
  Eigen::VectorXd y_min;         ///< ny or empty.
  Eigen::VectorXd y_max;         ///< ny or empty.
  std::vector<bool> y_min_soft;  ///< ny flags (or empty: all hard): soften y_min_j.
  std::vector<bool> y_max_soft;  ///< ny flags (or empty: all hard): soften y_max_j.

  MpcSlackMode slack_mode = MpcSlackMode::kPerConstraint;  ///< Slack granularity.
  double slack_weight = 1e5;  ///< ρ_ε > 0, quadratic penalty on each ε (eq. 23).
  double slack_linear_weight = 0.0;  ///< ρ_ε,1 ≥ 0, linear (exact) penalty on each ε.

  /// Checks sizes, signs, the horizons and the blocking.
  /// @throws std::invalid_argument naming the first bad field, with actual and expected
  ///         sizes.
  void Validate() const;

  /// Block lengths (move_blocks, or the default from control_horizon), summing to p.
  std::vector<int> Blocks() const;
};

/// The prediction model of one stage (see the file comment). No feedthrough from u.
struct MpcStageModel {
  Eigen::MatrixXd A;   ///< nx × nx.
  Eigen::MatrixXd Bu;  ///< nx × nu.
  Eigen::MatrixXd Bv;  ///< nx × nv (nx × 0 without measured disturbances).
  Eigen::MatrixXd C;   ///< ny × nx.
  Eigen::MatrixXd Dv;  ///< ny × nv.

  /// Whether every matrix equals `other`'s exactly (same sizes, same values).
  bool operator==(const MpcStageModel& other) const;
};

/// What changes at every sample. Sizes are fixed after set-up.
struct MpcStepData {
  /// One model for all stages (LTI, or LPV frozen at the current ρ) or p models (LTV).
  std::vector<MpcStageModel> models;
  Eigen::VectorXd x0;      ///< nx current state (estimate) x(k|k).
  Eigen::VectorXd u_prev;  ///< nu last applied input u(k−1).
  Eigen::MatrixXd y_ref;   ///< ny × p (column i: r(k+i+1)) or ny × 1 (held).
  Eigen::MatrixXd u_ref;   ///< nu × p or nu × 1 (u^r in eq. 23), or empty for zero.
  Eigen::MatrixXd v;       ///< nv × (p+1) (column i: v(k+i)) or nv × 1, empty if nv=0.

  /// Checks the sizes against `problem`.
  /// @throws std::invalid_argument naming the field, its size and the expected size.
  void Validate(const MpcProblem& problem) const;
};

/// The optimal plan read back from a QP solution.
struct MpcPlan {
  Eigen::MatrixXd u;       ///< nu × p inputs u(k+i|k).
  Eigen::MatrixXd du;      ///< nu × p moves Δu(k+i|k) (zero inside a block).
  Eigen::MatrixXd y;       ///< ny × p predicted outputs y(k+i+1|k).
  Eigen::VectorXd slack;   ///< ns slack values ε (empty without soft bounds).
  double cost = 0.0;       ///< J of eq. 23 at this plan, constants included.
  double max_slack = 0.0;  ///< max ε (0 without soft bounds).
};

/// The formulations of the same problem.
enum class MpcFormulation {
  kCondensed,  ///< Dense QP over the moves and the slacks (eq. 21–22).
  kSparse,     ///< States as variables, dynamics as equalities (banded KKT).
  /// A StageQp over x̃ = [x; u_{−1}], flattened with its QpStageStructure
  /// (mpc_stagewise.h): for backends that exploit the stages.
  kStagewise,
};

/// "condensed", "sparse" or "stagewise".
std::string_view to_string(MpcFormulation formulation);

/// The formulation named `name` ("condensed", "sparse" or "stagewise").
/// @return false (and `formulation` untouched) for an unknown name.
bool ParseMpcFormulation(std::string_view name, MpcFormulation* formulation);

/// Turns an MpcProblem plus per-step data into a QpProblem and keeps it up to date.
/// Set up once (all allocation happens there); Update then rewrites only what changed
/// in place: the vectors (q, l, u, r) every step, the matrix values only when a stage
/// model differs from the one seen last. The QP's sparsity pattern never changes.
class MpcQpBuilder {
 public:
  virtual ~MpcQpBuilder() = default;

  /// The formulation implemented.
  virtual MpcFormulation formulation() const = 0;

  /// Validates `problem` and `data` and builds the QP.
  /// @throws std::invalid_argument as MpcProblem::Validate / MpcStepData::Validate.
  virtual void Setup(const MpcProblem& problem, const MpcStepData& data) = 0;

  /// Rewrites the QP for new data of the set-up sizes, without allocating.
  /// @return true when the matrices (P or A) changed, i.e. a model changed.
  /// @throws std::invalid_argument on a size mismatch or before Setup.
  virtual bool Update(const MpcStepData& data) = 0;

  /// The QP as built: ½zᵀPz + qᵀz + r with r such that the objective equals J.
  virtual const QpProblem& qp() const = 0;

  /// Reads the plan from a QP primal solution z (size qp().n()), without allocating
  /// once `plan` has the right sizes.
  virtual void ExtractPlan(const Eigen::VectorXd& z, MpcPlan* plan) const = 0;

  /// The warm start for the next sample from this sample's solution (z, y): variables
  /// and constraint rows shifted by one stage (the last repeated, the last move zero).
  /// Either input may be empty, which leaves that output empty.
  virtual void ShiftSolution(const Eigen::VectorXd& z, const Eigen::VectorXd& y,
                             Eigen::VectorXd* z_next, Eigen::VectorXd* y_next) const = 0;

  /// Number of slack variables ε.
  virtual int num_slacks() const = 0;
};

/// Creates the builder of `formulation` (CondensedMpcBuilder, SparseMpcBuilder or
/// StagewiseMpcBuilder).
std::unique_ptr<MpcQpBuilder> MakeMpcQpBuilder(MpcFormulation formulation);

}  // namespace ampc
