#pragma once

/// @file
/// core/mpc/: the linear MPC problem, its condensed, sparse and stage-wise QP builders,
/// and the MPC controllers on the QP seam.
///
/// MPC controllers on the QP seam: MpcSolver (one MPC problem solved every sample
/// through a registry backend, warm-started, with a fallback on failure) and
/// AdaptiveMpcController (paper §VII, Table 8: an LPV model frozen at the current ρ
/// every sample, augmented with integrated-white-noise input disturbances for
/// offset-free tracking, and the time-varying Kalman filter of eq. 26 on that model).
/// A plain (non-adaptive) MPC is AdaptiveMpcController with a one-point LPV model.

#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Dense>

#include "ampc/core/estimation/kalman.h"
#include "ampc/core/mpc/mpc_problem.h"
#include "ampc/core/systems/lpv_model.h"
#include "ampc/core/systems/state_space.h"
#include "ampc/solvers/qp/qp_solver.h"

namespace ampc {

/// What was applied at a sample.
enum class MpcFallback {
  kNone,         ///< The QP solved: the first move of the new plan.
  kShiftedPlan,  ///< QP failed: the next input of the last successful plan.
  kHoldInput,    ///< QP failed and no plan is left: u(k) = u(k−1).
};

/// "none", "shifted_plan" or "hold_input".
std::string_view to_string(MpcFallback fallback);

/// How MpcSolver solves its QP.
struct MpcSolverSettings {
  MpcFormulation formulation = MpcFormulation::kCondensed;  ///< QP formulation.
  std::string backend = "active_set";    ///< Registry id (MakeQpSolver).
  QpSettings qp = QpSettings::ForMpc();  ///< Backend settings.
  bool warm_start = true;  ///< Warm-start from the shifted previous solution.
  /// Accept kSolvedInaccurate as a solution (else it triggers the fallback).
  bool accept_inaccurate = true;

  /// @throws std::invalid_argument naming the bad field (backend empty, or qp's).
  void Validate() const;
};

/// What one sample reports (the paper's Figure 24 plots `cost`).
struct MpcStepReport {
  QpStatus status = QpStatus::kNotSolved;  ///< The backend's status this sample.
  int iterations = 0;                      ///< Backend iterations this sample.
  double solve_time_s = 0.0;               ///< Time in the backend's Solve, s.
  double step_time_s = 0.0;  ///< Time of the whole step (update, solve, plan), s.
  /// Largest slack ε of the plan applied (0 without soft bounds; NaN on a fallback).
  double slack = 0.0;
  /// J of eq. 23 at the new plan (NaN on a fallback).
  double cost = std::numeric_limits<double>::quiet_NaN();
  bool model_changed = false;  ///< The QP matrices were rewritten this sample.
  MpcFallback fallback = MpcFallback::kNone;  ///< What was applied.
  int fallback_count = 0;  ///< Fallbacks since construction (or Reset).
  /// The scheduling parameter was outside the LPV grid and the model of the nearest end
  /// point was used (AdaptiveMpcController with Extrapolation::kClamp).
  bool rho_clamped = false;
  int rho_clamped_count = 0;  ///< Clamped samples since construction (or Reset).
  Eigen::VectorXd u;          ///< nu input applied u(k).
};

/// One MPC problem solved at every sample. Set up on the first Solve (the builder,
/// the backend and all buffers); afterwards a step updates the QP in place, warm
/// starts from the shifted previous solution and solves. On a failed solve (any status
/// but kSolved, or kSolvedInaccurate when not accepted; also non-finite step data) it
/// never throws: it applies the next input of the last successful plan while that plan
/// has inputs left (u(k+j|k−j), j ≤ p−1), else holds u(k−1); each such sample is
/// counted in MpcStepReport::fallback_count.
class MpcSolver {
 public:
  /// @throws std::invalid_argument as MpcProblem::Validate, MpcSolverSettings::Validate,
  ///         or MakeQpSolver (unknown or unavailable backend).
  MpcSolver(MpcProblem problem, MpcSolverSettings settings);

  /// Solves the MPC problem for this sample's data.
  /// @throws std::invalid_argument when `data` has sizes other than the problem's (or,
  ///         after the first call, a different number of stage models).
  const MpcStepReport& Solve(const MpcStepData& data);

  /// Forgets the previous plan and warm start (the set-up is kept).
  void Reset();

  const MpcProblem& problem() const { return problem_; }           ///< As constructed.
  const MpcSolverSettings& settings() const { return settings_; }  ///< As constructed.
  const MpcStepReport& report() const { return report_; }  ///< The last step's report.

  /// Records in the last step's report whether its model was scheduled on a clamped ρ
  /// (called by AdaptiveMpcController after each Solve).
  void MarkScheduleClamped(bool clamped) {
    report_.rho_clamped = clamped;
    if (clamped) ++report_.rho_clamped_count;
  }
  /// The last successful plan (valid after a successful Solve).
  const MpcPlan& plan() const { return plan_; }
  /// The builder (its QP), valid after the first Solve.
  const MpcQpBuilder& builder() const { return *builder_; }
  const QpSolver& qp_solver() const { return *solver_; }  ///< The backend.

 private:
  void Fallback(const MpcStepData& data);

  MpcProblem problem_;
  MpcSolverSettings settings_;
  std::unique_ptr<MpcQpBuilder> builder_;
  std::unique_ptr<QpSolver> solver_;
  bool is_setup_ = false;
  MpcStepReport report_;
  MpcPlan plan_;
  bool have_plan_ = false;
  int plan_age_ = 0;
  bool have_warm_ = false;
  Eigen::VectorXd z_prev_, y_prev_, z_warm_, y_warm_;
};

/// How AdaptiveMpcController makes the discrete model at ρ(k) from a continuous LPV grid.
enum class LpvDiscretization {
  /// The grid points ZOH-discretized once at construction and the discrete models
  /// interpolated at ρ(k) (eq. 27 on A_d, B_d): no matrix exponential and no allocation
  /// per sample. Differs from kExact by O(Δρ² Ts) between grid points, equal on them.
  kInterpolateDiscrete,
  /// The continuous model interpolated at ρ(k) and ZOH-discretized every sample (a
  /// matrix exponential per step; allocates). For a discrete LPV grid the same as
  /// kInterpolateDiscrete (there is nothing to discretize).
  kExact,
};

/// "interpolate" or "exact".
std::string_view to_string(LpvDiscretization discretization);

/// The adaptive MPC of paper §VII. The LPV model's inputs are the manipulated inputs
/// and the unmeasured disturbance inputs (`disturbance_inputs`); all its outputs are
/// measured and controlled. Prediction and estimation use the model augmented with
/// integrated white noise on the disturbance inputs
/// (AugmentInputDisturbance: states [x; x_d]).
struct AdaptiveMpcSettings {
  double ts = 0.01;  ///< Sample time, s, > 0; continuous LPV points are ZOH-discretized.
  /// Horizons, weights and bounds of the MPC; nx, nu, nv, ny are filled in from the
  /// (augmented) model (nv = 0).
  MpcProblem mpc;
  /// Columns of the LPV model's B that are unmeasured disturbances (≥ 1 entry).
  std::vector<int> disturbance_inputs = {1};
  /// Covariance of white noise on the plant states, nx × nx (empty: zero).
  Eigen::MatrixXd state_noise;
  /// Covariance of the white noise integrated into x_d, nd × nd (empty: identity).
  Eigen::MatrixXd disturbance_noise;
  /// Measurement-noise covariance, ny × ny positive definite (empty: identity).
  Eigen::MatrixXd measurement_noise;
  double initial_covariance = 1.0;  ///< P_{0|−1} = σ I, σ > 0.
  /// ρ outside the grid: an error (std::out_of_range from Step) unless clamping is asked
  /// for; each clamped sample is marked in the step report.
  Extrapolation extrapolation = Extrapolation::kError;
  /// Discrete model at ρ(k) from a continuous grid: interpolated discrete models (the
  /// default) or the exact ZOH discretization of the interpolated continuous model.
  LpvDiscretization discretization = LpvDiscretization::kInterpolateDiscrete;
  MpcSolverSettings solver;  ///< Formulation and backend.

  /// @throws std::invalid_argument naming the bad field.
  void Validate() const;

  /// Paper Table 8: Ts 0.01 s, p 10, m 2, one manipulated input (column 0), one
  /// unmeasured disturbance (column 1). The paper gives no weights; these are the MPC
  /// Toolbox defaults (w^y = 1, w^u = 0, w^Δu = 0.1), no bounds.
  static AdaptiveMpcSettings PaperTable8();
};

/// The adaptive MPC controller: per sample, freeze the LPV model at ρ(k), correct the
/// state estimate with y(k), solve the MPC from x(k|k), apply u(k), predict. After the
/// first Step, Step does not allocate (with settings.discretization
/// kInterpolateDiscrete and a backend whose updates do not allocate, e.g. active_set),
/// also when ρ changes every sample.
class AdaptiveMpcController {
 public:
  /// @param model LPV grid (continuous or discrete at settings.ts) with inputs
  ///        [manipulated, disturbances] in any column order and no feedthrough from the
  ///        manipulated inputs.
  /// @param settings sample time, MPC problem, disturbance inputs, noise, backend.
  /// @throws std::invalid_argument for invalid settings, a discrete model at another
  ///         sample time, a feedthrough from the manipulated inputs, or bad indices.
  AdaptiveMpcController(const LpvModel& model, AdaptiveMpcSettings settings);

  /// One sample: y (ny) measured at k, ρ(k), the output reference r(k+1 … k+p)
  /// (ny × p, or ny × 1 held). Returns the report; report().u is u(k).
  /// @throws std::invalid_argument on size mismatch or a non-finite y, ρ or reference
  ///         (refused before the estimate changes); std::out_of_range as LpvModel::At
  ///         when ρ is off the grid and extrapolation is kError.
  const MpcStepReport& Step(const Eigen::VectorXd& y, double rho,
                            const Eigen::MatrixXd& reference);

  /// Restarts the estimator at x_{0|−1} = x0 (augmented size, or plant size with
  /// x_d = 0, or empty: zeros) with u(−1) = u_prev (or zero), and forgets the plan.
  void Reset(const Eigen::VectorXd& x0 = {}, const Eigen::VectorXd& u_prev = {});

  /// The augmented LPV model used for prediction and estimation.
  const LpvModel& augmented_model() const { return augmented_; }
  const StateSpace& current_model() const { return model_; }  ///< Frozen at ρ(k).
  /// x(k|k) of the last step (augmented: [x; x_d]).
  const Eigen::VectorXd& state_estimate() const { return filter_->x_filtered(); }
  const TimeVaryingKalmanFilter& filter() const { return *filter_; }  ///< The estimator.
  const MpcSolver& mpc() const { return *mpc_; }                      ///< The MPC.
  const AdaptiveMpcSettings& settings() const { return settings_; }   ///< As constructed.
  int nx_plant() const { return nx_plant_; }  ///< States of the LPV model.

 private:
  AdaptiveMpcSettings settings_;
  LpvModel augmented_;
  LpvModel continuous_;       // The continuous grid (kExact only; else empty).
  StateSpace continuous_at_;  // continuous_ at ρ(k) (kExact).
  int nx_plant_ = 0;
  Eigen::MatrixXd G_;
  Eigen::MatrixXd Q_;  // process covariance on [x; x_d]
  std::unique_ptr<TimeVaryingKalmanFilter> filter_;
  std::unique_ptr<MpcSolver> mpc_;
  StateSpace model_;
  MpcStepData data_;
  Eigen::VectorXd u_prev_;
};

}  // namespace ampc
