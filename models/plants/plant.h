#pragma once

/// @file
/// models/plants/: the plant table. A plant is one row, as a controller is: its name,
/// its parameters (each with a default, what is valid, and whether it may step during a
/// run), the names and units of its states, inputs and outputs, its continuous dynamics
/// with exact Jacobians, input limits, an equilibrium for given parameters and a failure
/// predicate (the robot's "fell"). The simulator of `ampc study run`, the linearization
/// into an LPV model over any named parameter and the NMPC's prediction model all come
/// from the row. The robot (three fidelities), the cart-pole, the planar quadrotor with a
/// payload and the quadruple-tank process are built in; RegisterPlant adds more (C++, or
/// Python through `ampc.register_plant`).

#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Dense>

#include "ampc/core/mpc/shooting_dynamics.h"
#include "ampc/core/systems/linearize.h"

namespace ampc {

/// One parameter of a plant row: a finite number with a default and a valid range.
struct PlantParameterSpec {
  std::string name;  ///< Configuration key: `plant: {NAME: value}`.
  double value = 0;  ///< Default.
  std::string unit;  ///< SI unit ("kg", "m", "" for none).
  std::string doc;   ///< What it is.
  double min = -std::numeric_limits<double>::infinity();  ///< Lowest valid value.
  double max = std::numeric_limits<double>::infinity();   ///< Highest valid value.
  bool min_exclusive = false;  ///< `min` itself is invalid (a positive parameter).
  bool steps = false;          ///< May change during a run (a scenario event).
};

/// A named signal of a plant: a state, an input or an output.
struct SignalSpec {
  std::string name;  ///< As files and figures name it ("x", "theta", "h1").
  std::string unit;  ///< SI unit.
  std::string doc;   ///< What it is.
};

/// A plant with its structure fixed (a row built for one fidelity): the dynamics
/// ẋ = f(x, u; p), outputs y = g(x; p), with p the full parameter vector in the order
/// of the row's `parameters` (so a parameter event changes p, not the plant). A const
/// object: safe to share between threads.
class Plant {
 public:
  virtual ~Plant() = default;

  /// The row's name ("cart_pole").
  virtual const std::string& name() const = 0;
  /// Its parameters, in the order of p.
  virtual const std::vector<PlantParameterSpec>& parameters() const = 0;
  /// States, inputs, outputs (sizes nx, nu, ny).
  ///@{
  virtual const std::vector<SignalSpec>& states() const = 0;
  virtual const std::vector<SignalSpec>& inputs() const = 0;
  virtual const std::vector<SignalSpec>& outputs() const = 0;
  ///@}
  int nx() const { return static_cast<int>(states().size()); }   ///< States.
  int nu() const { return static_cast<int>(inputs().size()); }   ///< Inputs.
  int ny() const { return static_cast<int>(outputs().size()); }  ///< Outputs.

  /// Input limits (nu each; ±∞ for an unbounded side) at parameters p.
  virtual void InputLimits(const Eigen::VectorXd& p, Eigen::VectorXd* u_min,
                           Eigen::VectorXd* u_max) const = 0;

  /// ẋ = f(x, u; p). Inputs are taken as given (the simulator saturates them).
  virtual Eigen::VectorXd Derivative(const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                                     const Eigen::VectorXd& p) const = 0;
  /// The Jacobians of f at (x, u; p) (exact for C++ rows, by AutoDiff; by central
  /// differences for rows that give no derivatives, which `exact_jacobians` says).
  virtual Linearization Linearize(const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                                  const Eigen::VectorXd& p) const = 0;
  /// Whether Linearize is exact (false: finite differences).
  virtual bool exact_jacobians() const { return true; }

  /// y = g(x; p) (ny).
  virtual Eigen::VectorXd Outputs(const Eigen::VectorXd& x,
                                  const Eigen::VectorXd& p) const = 0;
  /// ∂g/∂x at (x; p) (ny × nx).
  virtual Eigen::MatrixXd OutputJacobian(const Eigen::VectorXd& x,
                                         const Eigen::VectorXd& p) const = 0;

  /// An equilibrium (x, u) with f(x, u; p) = 0 at parameters p (for the outputs at
  /// their defaults: the row says which, e.g. the tank levels of its operating point).
  /// @throws std::invalid_argument when the row has none for p.
  virtual std::pair<Eigen::VectorXd, Eigen::VectorXd> Equilibrium(
      const Eigen::VectorXd& p) const = 0;

  /// Empty while x is admissible, else why the run stops ("|theta| > 60 deg", "tank 2
  /// empty"): a failure ends a closed-loop run as data (the robot's fall).
  virtual std::string Failure(const Eigen::VectorXd& x,
                              const Eigen::VectorXd& p) const = 0;

  /// F(s, u; p) over `interval` by `substeps` RK4 steps with exact first and second
  /// derivatives (the NMPC's prediction model), parameters passed as p.
  /// @throws std::invalid_argument when the row offers no shooting model.
  virtual std::shared_ptr<const ShootingDynamics> Shooting(double interval,
                                                           int substeps) const = 0;

  /// The default parameter vector.
  Eigen::VectorXd DefaultParameters() const;
  /// Index of parameter / state / input / output `name`, or −1.
  ///@{
  int ParameterIndex(std::string_view name) const;
  int StateIndex(std::string_view name) const;
  int InputIndex(std::string_view name) const;
  int OutputIndex(std::string_view name) const;
  ///@}
};

/// A row of the plant table.
struct PlantDefinition {
  std::string name;         ///< `plant: {model: NAME}`, `--plant NAME`.
  std::string description;  ///< One line: what it is.
  std::string source;       ///< Where its equations and default parameters come from.
  /// Its fidelities ("full", "rigid", "pendulum" for the robot); empty for a row with
  /// one. The first is the default; `plant: {fidelity: F}` chooses.
  std::vector<std::string> fidelities;
  /// Builds the plant for a fidelity ("" for the default).
  /// @throws std::invalid_argument for an unknown fidelity.
  std::function<std::shared_ptr<const Plant>(const std::string& fidelity)> build;
};

/// Adds a row to the plant table (after the built-in ones).
/// @throws std::invalid_argument for an empty or taken name or a missing factory.
void RegisterPlant(PlantDefinition definition);

/// Replaces or adds the row `definition.name` (Python's register_plant re-registers).
/// @throws std::invalid_argument for a built-in name, an empty name or a missing factory.
void ReplacePlant(PlantDefinition definition);

/// The row named `name`, or null.
std::shared_ptr<const PlantDefinition> FindPlant(std::string_view name);

/// The plant `name` at `fidelity` ("" for the row's default).
/// @throws InputError("", field, "unknown plant ... (known: ...)") naming `field`, or
///         for an unknown fidelity.
std::shared_ptr<const Plant> GetPlant(std::string_view name, const std::string& fidelity,
                                      const std::string& field);

/// Every registered name, built-in ones first, in table order.
std::vector<std::string> RegisteredPlants();

/// p of `plant` with the named values replaced (`values`: name → value), each checked
/// against its spec. @throws InputError(file, field_prefix + "." + NAME, problem) for an
/// unknown name or an invalid value.
Eigen::VectorXd PlantParametersFrom(
    const Plant& plant, const std::vector<std::pair<std::string, double>>& values,
    const std::string& file, const std::string& field_prefix);

}  // namespace ampc
