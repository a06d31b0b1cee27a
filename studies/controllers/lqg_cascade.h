#pragma once

/// @file
/// The paper's LQG/LQG cascade (§V): an LQI + Kalman inner loop on the lean angle and
/// an LQG loop with integral action on the position, each on its own design model.

#include "ampc/core/loops/lqg_loop.h"
#include "ampc/studies/controllers/cascade.h"

namespace ampc {

/// The design models and settings of an LqgCascade.
struct LqgCascadeSettings {
  /// Inner design model: continuous SISO, input torque (N·m), output lean θ (rad).
  StateSpace inner_model;
  /// Outer design model: continuous SISO, input θ_ref (rad), output position x (m).
  StateSpace outer_model;
  LqgLoopSettings inner;  ///< Inner loop weights; output_limit is the torque limit.
  LqgLoopSettings outer;  ///< Outer loop weights; output_limit is the |θ_ref| bound.
  double ts = 0.01;       ///< Sample time of both loops, s.
};

/// LQG/LQG cascade controller: θ_ref = outer(x_ref, x), torque = inner(θ_ref, θ).
class LqgCascade final : public CascadeController {
 public:
  /// @throws std::invalid_argument as LqgLoop for either loop.
  explicit LqgCascade(const LqgCascadeSettings& settings);

  std::string_view name() const override { return "lqg_lqg"; }
  CascadeOutput Step(const CascadeMeasurement& measurement) override;
  void Reset() override;

  const LqgLoop& inner() const { return inner_; }  ///< The lean loop.
  const LqgLoop& outer() const { return outer_; }  ///< The position loop.

 private:
  LqgLoop inner_;
  LqgLoop outer_;
};

}  // namespace ampc
