#pragma once

/// @file
/// The paper's AMPC/LQG cascade (§VII): the adaptive MPC on an LPV model of the lean
/// dynamics makes the torque, scheduled on ρ at every sample; an LQG position loop makes
/// θ_ref. With a single-point LPV model the same class is the plain (non-adaptive) MPC.

#include <memory>
#include <optional>
#include <string>

#include "ampc/core/loops/lqg_loop.h"
#include "ampc/core/mpc/mpc_controller.h"
#include "ampc/core/systems/lpv_model.h"
#include "ampc/studies/controllers/cascade.h"
#include "ampc/studies/controllers/payload_estimator.h"

namespace ampc {

/// Settings of MpcCascade.
struct MpcCascadeSettings {
  std::string name = "ampc_lqg";  ///< Reported name ("ampc_lqg" or "mpc_lqg").
  /// Prediction model: nx states, inputs [torque; unmeasured disturbances], one output θ.
  LpvModel model;
  /// Schedule the model on the measured ρ (the adaptive MPC); false: a fixed model, the
  /// first grid point's, whatever ρ is.
  bool schedule = true;
  /// Schedule on the estimate of this payload estimator instead of the measured ρ
  /// (ampc_est_lqg); unset: the measured ρ.
  std::optional<PayloadEstimatorSettings> estimator;
  AdaptiveMpcSettings mpc = AdaptiveMpcSettings::PaperTable8();  ///< Inner loop.
  StateSpace outer_model;      ///< θ_ref (rad) → x (m), continuous.
  LqgLoopSettings outer;       ///< Outer loop weights; output_limit bounds |θ_ref|.
  double torque_limit = 15.0;  ///< |τ| bound, N·m (also the MPC's u bounds).
  double ts = 0.01;            ///< Sample time, s.
};

/// AMPC/LQG (or MPC/LQG) cascade controller.
class MpcCascade final : public CascadeController {
 public:
  /// @throws std::invalid_argument for invalid settings or a failed design.
  explicit MpcCascade(const MpcCascadeSettings& settings);

  std::string_view name() const override { return name_; }
  CascadeOutput Step(const CascadeMeasurement& measurement) override;
  void Reset() override;
  const QpProblem* last_qp() const override;

  const AdaptiveMpcController& mpc() const { return *mpc_; }  ///< The inner MPC.
  const LqgLoop& outer() const { return outer_; }             ///< The position loop.
  /// The payload estimator, or null when the measured ρ is used.
  const PayloadEstimator* estimator() const {
    return estimator_ ? &*estimator_ : nullptr;
  }

 private:
  std::string name_;
  double torque_limit_;
  std::optional<double> fixed_rho_;  // the model's ρ when not scheduled
  std::unique_ptr<AdaptiveMpcController> mpc_;
  std::optional<PayloadEstimator> estimator_;
  double last_torque_ = 0.0;  // the command held since the previous sample, N·m
  LqgLoop outer_;
  Eigen::VectorXd y_;
  Eigen::MatrixXd reference_;
};

}  // namespace ampc
