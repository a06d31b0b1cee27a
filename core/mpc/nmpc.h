#pragma once

/// @file
/// Nonlinear MPC by direct multiple shooting. Over N intervals of length h (the
/// ShootingDynamics' interval) the decision variables are, stage by stage,
/// w = [s₀, u₀, ε₀, s₁, u₁, ε₁, …, s_{N−1}, u_{N−1}, ε_{N−1}, s_N, ε_N], and the NLP is
/// @f[ \min_w \sum_{k=0}^{N-1} \Big[ \|s_k - s^{ref}\|^2_Q + \|u_k\|^2_R +
///     \|u_k - u_{k-1}\|^2_{R_\Delta} \Big] + \|s_N - s^{ref}\|^2_{Q_N} +
///     \sum_{k=0}^{N} (\rho_\varepsilon \varepsilon_k^2 + \rho_1 \varepsilon_k) @f]
/// @f[ \text{s.t.}\; s_0 = \hat s,\; s_{k+1} = F(s_k, u_k; p),\;
///     u_{min} \le u_k \le u_{max} \text{ (hard)},\;
///     \underline{b} - \varepsilon_k \le s_{k,i} \le \bar b + \varepsilon_k,\;
///     \varepsilon_k \ge 0 \text{ (soft bound on state } i) @f]
/// with u_{−1} the input applied at the previous sample and Q, Q_N, R, R_Δ diagonal.
/// The Jacobian and the Lagrangian Hessian are sparse (block-banded) and exact.
/// NonlinearMpc solves it every sample with a persistent NlpSolver (Ipopt), warm-started
/// from the previous primal–dual solution shifted by one sample, or, in the real-time
/// iteration mode, takes one Gauss–Newton SQP step per sample through a QP backend.

#include <array>
#include <cstddef>
#include <limits>
#include <memory>
#include <string>
#include <string_view>

#include <Eigen/Dense>

#include "ampc/core/mpc/mpc_controller.h"
#include "ampc/core/mpc/shooting_dynamics.h"
#include "ampc/solvers/nlp/nlp_problem.h"
#include "ampc/solvers/nlp/nlp_solver.h"
#include "ampc/solvers/qp/qp_problem.h"
#include "ampc/solvers/qp/qp_solver.h"

namespace ampc {

class RtiStagewiseQp;  // nmpc_rti.h

/// How NonlinearMpc solves at each sample.
enum class NmpcMode {
  kIpopt,  ///< The NLP solved to convergence by Ipopt (persistent, warm-started).
  /// Real-time iteration: one Gauss–Newton SQP step from the shifted previous solution,
  /// its QP (NmpcSettings::rti_qp) solved by a QP backend.
  kRealTimeIteration,
};

/// Which QP the real-time iteration builds (nmpc_rti.h).
enum class NmpcRtiQp {
  /// The stage-wise QP (RtiStagewiseQp): set up once, values-only updates, fit for ipm's
  /// Riccati engine.
  kStagewise,
  /// The QP in Δw built sparse from the NLP's own Jacobian and Hessian, set up anew every
  /// sample.
  kSparse,
};

/// "stagewise" or "sparse".
/// @param form the QP form.
/// @return its name.
std::string_view to_string(NmpcRtiQp form);

/// "ipopt" or "rti".
/// @param mode the mode.
/// @return its name.
std::string_view to_string(NmpcMode mode);

/// Settings of the multiple-shooting NLP and of NonlinearMpc.
struct NmpcSettings {
  int horizon = 20;              ///< N, intervals (of the dynamics' interval h), ≥ 1.
  Eigen::VectorXd state_weight;  ///< diag Q (nx), ≥ 0.
  Eigen::VectorXd terminal_weight;    ///< diag Q_N (nx), ≥ 0.
  Eigen::VectorXd input_weight;       ///< diag R (nu), ≥ 0.
  Eigen::VectorXd input_rate_weight;  ///< diag R_Δ (nu), ≥ 0.
  Eigen::VectorXd u_min;              ///< Hard lower input bounds (nu), may be −∞.
  Eigen::VectorXd u_max;              ///< Hard upper input bounds (nu), may be +∞.
  int soft_state = -1;  ///< Index i of the softly bounded state, −1 for none.
  double soft_lower = -std::numeric_limits<double>::infinity();  ///< b̲ of state i.
  double soft_upper = std::numeric_limits<double>::infinity();   ///< b̄ of state i.
  double slack_weight = 1e5;         ///< ρ_ε > 0, quadratic slack weight.
  double slack_linear_weight = 0.0;  ///< ρ₁ ≥ 0, linear slack weight.
  NmpcMode mode = NmpcMode::kIpopt;  ///< Converged NLP or real-time iteration.
  NlpSettings nlp;                   ///< Ipopt: tolerance, iterations, wall-time limit.
  std::string qp_backend = "active_set";     ///< RTI: the QP backend (MakeQpSolver id).
  NmpcRtiQp rti_qp = NmpcRtiQp::kStagewise;  ///< RTI: the QP's form.
  QpSettings qp = QpSettings::ForMpc();  ///< RTI: the QP settings (its time limit too).

  /// @param nx number of states.
  /// @param nu number of inputs.
  /// @throws std::invalid_argument naming the first field that is out of range or does
  ///         not fit nx, nu.
  void Validate(int nx, int nu) const;
};

/// The multiple-shooting NLP of the file comment for one sample. Set the per-sample
/// data (initial state, reference, previous input, parameters) with SetData, then
/// solve it with any NlpSolver.
class MultipleShootingNlp final : public NlpProblem {
 public:
  /// @param dynamics F (kept by reference: must outlive the problem).
  /// @param settings weights, bounds, horizon.
  /// @throws std::invalid_argument as NmpcSettings::Validate.
  MultipleShootingNlp(const ShootingDynamics& dynamics, const NmpcSettings& settings);

  /// Sets the data of one sample.
  /// @param s0 ŝ, the initial state (nx).
  /// @param s_ref the state reference (nx).
  /// @param u_prev u_{−1}, the input applied at the previous sample (nu).
  /// @param p the parameters of F.
  /// @throws std::invalid_argument for wrong sizes.
  void SetData(const Eigen::VectorXd& s0, const Eigen::VectorXd& s_ref,
               const Eigen::VectorXd& u_prev, const Eigen::VectorXd& p);

  int num_variables() const override;
  int num_constraints() const override;
  void Bounds(Eigen::Ref<Eigen::VectorXd> x_lower, Eigen::Ref<Eigen::VectorXd> x_upper,
              Eigen::Ref<Eigen::VectorXd> g_lower,
              Eigen::Ref<Eigen::VectorXd> g_upper) const override;
  /// ŝ at every node, u_{−1} clipped to its bounds at every stage, zero slacks.
  /// @return the guess (n).
  Eigen::VectorXd InitialGuess() const override;
  double Objective(const Eigen::Ref<const Eigen::VectorXd>& x) const override;
  void Gradient(const Eigen::Ref<const Eigen::VectorXd>& x,
                Eigen::Ref<Eigen::VectorXd> gradient) const override;
  void Constraints(const Eigen::Ref<const Eigen::VectorXd>& x,
                   Eigen::Ref<Eigen::VectorXd> g) const override;
  NlpSparsity JacobianStructure() const override;
  void JacobianValues(const Eigen::Ref<const Eigen::VectorXd>& x,
                      Eigen::Ref<Eigen::VectorXd> values) const override;
  bool HasHessian() const override { return true; }
  NlpSparsity HessianStructure() const override;
  void HessianValues(const Eigen::Ref<const Eigen::VectorXd>& x, double sigma,
                     const Eigen::Ref<const Eigen::VectorXd>& lambda,
                     Eigen::Ref<Eigen::VectorXd> values) const override;

  /// Offset of s_k in w (k = 0 … N).
  /// @param k stage.
  /// @return index of its first state.
  int StateIndex(int k) const { return k * stage_; }
  /// Offset of u_k in w (k = 0 … N−1).
  /// @param k stage.
  /// @return index of its first input.
  int InputIndex(int k) const { return k * stage_ + nx_; }
  /// Offset of ε_k in w (k = 0 … N).
  /// @param k stage.
  /// @return index of the slack.
  int SlackIndex(int k) const {
    return k < n_ ? k * stage_ + nx_ + nu_ : n_ * stage_ + nx_;
  }
  /// Row of the first dynamics constraint of interval k (rows 0 … nx−1 are s₀ = ŝ).
  /// @param k interval.
  /// @return the row.
  int DynamicsRow(int k) const { return nx_ + k * nx_; }
  int horizon() const { return n_; }  ///< N.
  /// The settings the problem was built with.
  /// @return the settings.
  const NmpcSettings& settings() const { return settings_; }
  /// The dynamics F.
  /// @return F.
  const ShootingDynamics& dynamics() const { return f_; }
  /// The data of SetData: ŝ (nx), s^ref (nx), u_{−1} (nu) and the parameters p.
  ///@{
  const Eigen::VectorXd& initial_state() const { return s0_; }
  const Eigen::VectorXd& reference() const { return s_ref_; }
  const Eigen::VectorXd& previous_input() const { return u_prev_; }
  const Eigen::VectorXd& parameters() const { return p_; }
  ///@}

 private:
  const ShootingDynamics& f_;
  NmpcSettings settings_;
  int nx_, nu_, n_, stage_;
  bool soft_;
  Eigen::VectorXd s0_, s_ref_, u_prev_, p_;
};

/// What one NonlinearMpc step did.
struct NmpcStepReport {
  Eigen::VectorXd u;                       ///< The input to apply (nu).
  QpStatus status = QpStatus::kNotSolved;  ///< The NLP's (Ipopt) or the QP's (RTI).
  int iterations = 0;                      ///< Ipopt or QP iterations.
  double solve_time_s = 0.0;               ///< Wall time of the solve, s.
  double cost = std::numeric_limits<double>::quiet_NaN();  ///< NLP objective.
  double slack = 0.0;                         ///< Largest slack ε of the plan.
  MpcFallback fallback = MpcFallback::kNone;  ///< Which input was applied.
};

/// Nonlinear MPC on multiple shooting (the file comment), a controller with state: the
/// persistent NLP solver (one IpoptApplication for every solve) or QP backend, the last
/// successful plan with its multipliers and its age. At each sample the guess is that
/// plan shifted by its age (interpolated on the grid when the sample time is not the
/// interval). A failed solve (any status but solved or solved-inaccurate, including the
/// wall-time and the iteration limit) applies the linear MPC's fallback: the input of
/// the last successful plan at the current time, and once the plan is used up, the
/// previous input held.
class NonlinearMpc {
 public:
  /// @param dynamics F (shared: the controller keeps it).
  /// @param settings the NLP and solver settings.
  /// @param ts the sample time, s, > 0 (the plan is shifted by ts per sample).
  /// @throws std::invalid_argument for invalid settings or an unknown QP backend.
  NonlinearMpc(std::shared_ptr<const ShootingDynamics> dynamics,
               const NmpcSettings& settings, double ts);
  ~NonlinearMpc();  ///< Defined where RtiStagewiseQp is complete (nmpc_rti.cc).
  NonlinearMpc(const NonlinearMpc&) = delete;             ///< Not copyable.
  NonlinearMpc& operator=(const NonlinearMpc&) = delete;  ///< Not copyable.

  /// One sample.
  /// @param s0 the estimated state (nx).
  /// @param s_ref the state reference (nx).
  /// @param u_prev the input applied at the previous sample (nu).
  /// @param p the parameters of F.
  /// @return the report, its u to apply.
  /// @throws std::invalid_argument for wrong sizes.
  const NmpcStepReport& Step(const Eigen::VectorXd& s0, const Eigen::VectorXd& s_ref,
                             const Eigen::VectorXd& u_prev, const Eigen::VectorXd& p);

  /// Forgets the plan and the counts (a new run).
  void Reset();

  /// The problem as last set up (for derivative checks and tests).
  /// @return the NLP.
  const MultipleShootingNlp& problem() const { return problem_; }
  /// The last successful primal solution w (empty before the first).
  /// @return w.
  const Eigen::VectorXd& plan() const { return plan_; }
  /// Samples since the plan was computed (0: at this sample).
  /// @return the age.
  int plan_age() const { return age_; }
  /// Samples that ended with `status` since construction or Reset.
  /// @param status a status.
  /// @return the count.
  std::size_t status_count(QpStatus status) const;
  /// Samples that applied each fallback (kNone: solved).
  /// @param fallback a fallback.
  /// @return the count.
  std::size_t fallback_count(MpcFallback fallback) const;
  /// The settings in use.
  /// @return the settings.
  const NmpcSettings& settings() const { return settings_; }
  /// Replaces the Ipopt settings (e.g. a tighter wall-time limit), kept until changed.
  /// @param nlp the new settings.
  /// @throws std::invalid_argument as NlpSettings::Validate.
  void set_nlp_settings(const NlpSettings& nlp);
  /// The RTI's QP backend (null in the Ipopt mode).
  /// @return the backend.
  const QpSolver* rti_qp_solver() const { return qp_solver_.get(); }
  /// The RTI's stage-wise QP (null before the first RTI sample or with rti_qp sparse).
  /// @return the QP builder.
  const RtiStagewiseQp* rti_stagewise_qp() const { return rti_qp_.get(); }

 private:
  // w shifted by `samples` samples (interpolated on the grid) into *out (resized only
  // when its size differs; out must not alias w).
  void ShiftPrimal(const Eigen::VectorXd& w, int samples, Eigen::VectorXd* out) const;
  Eigen::VectorXd ShiftStages(const Eigen::VectorXd& v, int samples,
                              bool constraints) const;
  void SolveIpopt();
  void SolveRti();  // nmpc_rti.cc, with the two below
  void SolveRtiSparse();
  void SolveRtiStagewise();

  std::shared_ptr<const ShootingDynamics> dynamics_;
  NmpcSettings settings_;
  double ts_;
  MultipleShootingNlp problem_;
  std::unique_ptr<NlpSolver> nlp_solver_;
  std::unique_ptr<QpSolver> qp_solver_;
  QpProblem qp_;                            // RTI, sparse form
  std::unique_ptr<RtiStagewiseQp> rti_qp_;  // RTI, stage-wise form
  NmpcStepReport report_;
  Eigen::VectorXd plan_, plan_lambda_, plan_z_;  // last successful solution
  int age_ = 0;
  Eigen::VectorXd guess_;     // this sample's guess (shifted plan)
  Eigen::VectorXd solution_;  // this sample's solution (if solved)
  Eigen::VectorXd solution_lambda_, solution_z_;
  Eigen::VectorXd u_prev_;
  std::array<std::size_t, 16> status_counts_{};
  std::array<std::size_t, 3> fallback_counts_{};
};

}  // namespace ampc
