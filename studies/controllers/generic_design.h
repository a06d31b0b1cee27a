#pragma once

// What the generic controllers (lqg, mpc, ampc, nmpc, pid: generic_*.cc) share: the
// linear design model of a SystemContext in deviation variables, the steady-state
// target of a reference, the input limits around the equilibrium and the expansion of
// the per-channel weights. Not installed.

#include <string>
#include <vector>

#include <Eigen/Dense>

#include "ampc/core/systems/state_space.h"
#include "ampc/studies/controllers/controller_settings.h"
#include "ampc/studies/controllers/system_controller.h"

namespace ampc::generic {

/// The plant of a SystemContext linearized at its equilibrium, in deviation variables
/// δx = x − x_eq, δu = u − u_eq, δy = y − y_eq.
struct LinearDesign {
  StateSpace continuous;  ///< A, B, C at (x_eq, u_eq), D = 0.
  StateSpace discrete;    ///< `continuous` ZOH-discretized at the context's ts.
  Eigen::VectorXd x_eq;   ///< The operating point's state.
  Eigen::VectorXd u_eq;   ///< The operating point's input.
  Eigen::VectorXd y_eq;   ///< The operating point's outputs.
  /// The plant's lower input limits at the nominal parameters (−∞ for none).
  Eigen::VectorXd u_min;
  /// The plant's upper input limits at the nominal parameters (+∞ for none).
  Eigen::VectorXd u_max;
  /// (δx_s, δu_s) = target · (r − y_eq): the least-squares (minimum-norm) solution of
  /// [A B; C 0][δx; δu] = [0; r − y_eq] ((nx + nu) × ny).
  Eigen::MatrixXd target;
};

/// The linear design of `context`. @throws std::invalid_argument when the context has
/// no plant, sizes disagree, or the linearization is not finite.
LinearDesign MakeLinearDesign(const SystemContext& context);

/// The setting `key` (a list) as `n` entries: one entry applies to every channel, n
/// entries are taken as they are. @throws InputError("", key, ...) for another length.
Eigen::VectorXd Expand(const ControllerSettings& s, const std::string& key, int n,
                       const std::string& channels);

/// u clamped entry-wise into [u_min, u_max].
Eigen::VectorXd Saturate(const Eigen::VectorXd& u, const Eigen::VectorXd& u_min,
                         const Eigen::VectorXd& u_max);

/// The index of `name` in `names`, or −1.
int IndexOf(const std::vector<std::string>& names, const std::string& name);

/// The plant's output names.
std::vector<std::string> OutputNames(const Plant& plant);

/// The context's parameters with the stepping ones replaced by the measured `scheduling`
/// values (context.scheduling_names order; an empty vector leaves p nominal).
Eigen::VectorXd ScheduledParameters(const SystemContext& context,
                                    const Eigen::VectorXd& scheduling);

/// The names listed in `text` ("a, b,c"), trimmed, empty entries dropped.
std::vector<std::string> SplitList(const std::string& text);

/// The available QP backends (the `backend` field's choices).
std::vector<std::string> AvailableQpBackends();

}  // namespace ampc::generic
