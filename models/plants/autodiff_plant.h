#pragma once

/// @file
/// A Plant from a continuous right-hand side templated on the scalar: the double
/// evaluation, exact Jacobians by forward-mode AutoDiff (linearize.h), and the NMPC's
/// shooting model (AutoDiffRk4Dynamics) all from one callable. The built-in rows are
/// made with it; outputs are a selection of states.

#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Dense>

#include "ampc/core/mpc/shooting_dynamics.h"
#include "ampc/core/systems/linearize.h"
#include "ampc/models/plants/plant.h"

namespace ampc {

/// What a row made with AutoDiffPlant states besides its dynamics.
struct PlantRowInfo {
  std::string name;                            ///< Row name.
  std::vector<PlantParameterSpec> parameters;  ///< In the order of p.
  std::vector<SignalSpec> states;              ///< nx.
  std::vector<SignalSpec> inputs;              ///< nu.
  std::vector<SignalSpec> outputs;             ///< ny.
  std::vector<int> output_states;  ///< y_i = x(output_states[i]) (ny entries).
  /// Input limits at p (nu each).
  std::function<void(const Eigen::VectorXd& p, Eigen::VectorXd* u_min,
                     Eigen::VectorXd* u_max)>
      input_limits;
  /// An equilibrium (x, u) at p. @throws std::invalid_argument when there is none.
  std::function<std::pair<Eigen::VectorXd, Eigen::VectorXd>(const Eigen::VectorXd& p)>
      equilibrium;
  /// Empty while x is admissible, else why the run stops.
  std::function<std::string(const Eigen::VectorXd& x, const Eigen::VectorXd& p)> failure;
};

/// A Plant from `Rhs`, a copyable callable with a call operator templated on the scalar
/// T: `Eigen::Matrix<T, NX, 1> operator()(const Eigen::Matrix<T, NX, 1>& x,
///  const Eigen::Matrix<T, NU, 1>& u, const Eigen::VectorXd& p) const` (the form
/// AutoDiffRk4Dynamics takes), with p the parameter vector in row order.
template <typename Rhs, int NX, int NU>
class AutoDiffPlant final : public Plant {
 public:
  /// @throws std::invalid_argument when the sizes of `info` are not NX, NU, or the
  ///         outputs and output_states differ in number or name states out of range.
  AutoDiffPlant(PlantRowInfo info, Rhs rhs)
      : info_(std::move(info)), rhs_(std::move(rhs)) {
    if (static_cast<int>(info_.states.size()) != NX ||
        static_cast<int>(info_.inputs.size()) != NU) {
      throw std::invalid_argument("plant " + info_.name +
                                  ": state or input names do not match the dynamics");
    }
    if (info_.outputs.size() != info_.output_states.size()) {
      throw std::invalid_argument("plant " + info_.name +
                                  ": one output state per output");
    }
    for (int i : info_.output_states) {
      if (i < 0 || i >= NX)
        throw std::invalid_argument("plant " + info_.name +
                                    ": output state out of range");
    }
    if (!info_.input_limits || !info_.equilibrium || !info_.failure) {
      throw std::invalid_argument("plant " + info_.name +
                                  ": input limits, equilibrium and failure are required");
    }
  }

  const std::string& name() const override { return info_.name; }
  const std::vector<PlantParameterSpec>& parameters() const override {
    return info_.parameters;
  }
  const std::vector<SignalSpec>& states() const override { return info_.states; }
  const std::vector<SignalSpec>& inputs() const override { return info_.inputs; }
  const std::vector<SignalSpec>& outputs() const override { return info_.outputs; }

  void InputLimits(const Eigen::VectorXd& p, Eigen::VectorXd* u_min,
                   Eigen::VectorXd* u_max) const override {
    info_.input_limits(p, u_min, u_max);
  }

  Eigen::VectorXd Derivative(const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                             const Eigen::VectorXd& p) const override {
    const Eigen::Matrix<double, NX, 1> xs = x;
    const Eigen::Matrix<double, NU, 1> us = u;
    return rhs_(xs, us, p);
  }

  Linearization Linearize(const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                          const Eigen::VectorXd& p) const override {
    const auto f = [this, &p](const auto& xa, const auto& ua) {
      using T = typename std::decay_t<decltype(xa)>::Scalar;
      const Eigen::Matrix<T, NX, 1> xs = xa;
      const Eigen::Matrix<T, NU, 1> us = ua;
      const Eigen::Matrix<T, NX, 1> d = rhs_(xs, us, p);
      return Eigen::Matrix<T, Eigen::Dynamic, 1>(d);
    };
    return ampc::Linearize(f, x, u);
  }

  Eigen::VectorXd Outputs(const Eigen::VectorXd& x,
                          const Eigen::VectorXd& /*p*/) const override {
    Eigen::VectorXd y(info_.output_states.size());
    for (std::size_t i = 0; i < info_.output_states.size(); ++i) {
      y(static_cast<Eigen::Index>(i)) = x(info_.output_states[i]);
    }
    return y;
  }

  Eigen::MatrixXd OutputJacobian(const Eigen::VectorXd& /*x*/,
                                 const Eigen::VectorXd& /*p*/) const override {
    Eigen::MatrixXd c = Eigen::MatrixXd::Zero(info_.output_states.size(), NX);
    for (std::size_t i = 0; i < info_.output_states.size(); ++i) {
      c(static_cast<Eigen::Index>(i), info_.output_states[i]) = 1.0;
    }
    return c;
  }

  std::pair<Eigen::VectorXd, Eigen::VectorXd> Equilibrium(
      const Eigen::VectorXd& p) const override {
    return info_.equilibrium(p);
  }

  std::string Failure(const Eigen::VectorXd& x, const Eigen::VectorXd& p) const override {
    return info_.failure(x, p);
  }

  std::shared_ptr<const ShootingDynamics> Shooting(double interval,
                                                   int substeps) const override {
    return std::make_shared<AutoDiffRk4Dynamics<Rhs, NX, NU>>(rhs_, interval, substeps);
  }

  /// The right-hand side.
  const Rhs& rhs() const { return rhs_; }

 private:
  PlantRowInfo info_;
  Rhs rhs_;
};

}  // namespace ampc
