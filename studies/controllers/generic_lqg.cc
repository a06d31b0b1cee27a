// The row `lqg`: LQR with integral action (LQI) and a steady-state Kalman filter on the
// plant's linearization at its equilibrium, for any plant of the plant table.

#include <memory>
#include <string>
#include <vector>

#include "ampc/common/input_error.h"
#include "ampc/core/design/lqr.h"
#include "ampc/core/estimation/kalman.h"
#include "ampc/studies/controllers/builtin_controllers_internal.h"
#include "ampc/studies/controllers/cascade_design.h"
#include "ampc/studies/controllers/generic_design.h"

namespace ampc {

namespace {

// u = u_eq + δu_s − K_x (x̂ − δx_s) − K_i x_i: the Kalman filter estimates δx from
// δy = y − y_eq, (δx_s, δu_s) is the steady-state target of r, and x_i integrates
// ts·(r − y) of the integrated outputs (not while the input saturates).
class GenericLqg final : public SystemController {
 public:
  GenericLqg(generic::LinearDesign design, std::vector<int> integrated, Eigen::MatrixXd K,
             SteadyStateKalmanFilter filter, double ts)
      : d_(std::move(design)),
        integrated_(std::move(integrated)),
        K_(std::move(K)),
        filter_(std::move(filter)),
        ts_(ts) {
    Reset();
  }

  std::string_view name() const override { return "lqg"; }

  const SystemControlOutput& Step(double /*t*/, const Eigen::VectorXd& y,
                                  const Eigen::VectorXd& r,
                                  const Eigen::VectorXd& /*scheduling*/) override {
    const int nx = d_.continuous.nx(), nu = d_.continuous.nu();
    const Eigen::VectorXd x_hat = filter_.Correct(y - d_.y_eq);
    const Eigen::VectorXd target = d_.target * (r - d_.y_eq);
    Eigen::VectorXd du = target.tail(nu) - K_.leftCols(nx) * (x_hat - target.head(nx));
    if (!integrated_.empty()) du -= K_.rightCols(xi_.size()) * xi_;
    out_.u = generic::Saturate(d_.u_eq + du, d_.u_min, d_.u_max);
    const bool saturated = (out_.u - d_.u_eq - du).cwiseAbs().maxCoeff() > 0.0;
    if (!saturated) {
      for (std::size_t i = 0; i < integrated_.size(); ++i) {
        const int j = integrated_[i];
        xi_(static_cast<Eigen::Index>(i)) += ts_ * (r(j) - y(j));
      }
    }
    filter_.Predict(out_.u - d_.u_eq);
    return out_;
  }

  void Reset() override {
    filter_.Reset(Eigen::VectorXd::Zero(d_.continuous.nx()));
    xi_ = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(integrated_.size()));
    out_ = SystemControlOutput{};
    out_.u = d_.u_eq;
  }

 private:
  generic::LinearDesign d_;
  std::vector<int> integrated_;
  Eigen::MatrixXd K_;
  SteadyStateKalmanFilter filter_;
  double ts_;
  Eigen::VectorXd xi_;
  SystemControlOutput out_;
};

// The outputs integrated: "auto" (all when ny ≤ nu, else none), "none", or names.
std::vector<int> IntegratedOutputs(const std::string& text, const Plant& plant) {
  std::vector<int> out;
  if (text == "none") return out;
  if (text == "auto") {
    if (plant.ny() <= plant.nu()) {
      for (int i = 0; i < plant.ny(); ++i) out.push_back(i);
    }
    return out;
  }
  const std::vector<std::string> names = generic::OutputNames(plant);
  for (const std::string& n : generic::SplitList(text)) {
    const int i = generic::IndexOf(names, n);
    if (i < 0) {
      throw InputError("", "integral_outputs",
                       "plant " + plant.name() + " has no output '" + n + "'");
    }
    out.push_back(i);
  }
  if (static_cast<int>(out.size()) > plant.nu()) {
    throw InputError("", "integral_outputs",
                     "at most " + std::to_string(plant.nu()) +
                         " outputs (one per input) can be integrated");
  }
  return out;
}

}  // namespace

ControllerDefinition GenericLqgController() {
  ControllerDefinition d;
  d.name = "lqg";
  d.label = "LQG";
  d.description =
      "LQR with integral action and a steady-state Kalman filter on the plant's "
      "linearization at its equilibrium (any plant)";
  auto& f = d.settings;
  f.push_back(SearchDecades(NumbersSetting("output_weight", {10.0},
                                           "W_y: weight on each output (Q = Cᵀ W_y C + "
                                           "state_weight·I); one entry for all")
                                .NonNegative()
                                .AnyLength(),
                            2));
  f.push_back(SearchDecades(
      NumberSetting("state_weight", 1e-2, "weight added on every state (Q's diagonal)")
          .NonNegative(),
      2));
  f.push_back(SearchDecades(NumbersSetting("integral_weight", {1.0},
                                           "weight on the integral of each integrated "
                                           "output's error; one entry for all")
                                .NonNegative()
                                .AnyLength(),
                            2));
  f.push_back(TextSetting("integral_outputs", "auto", {},
                          "outputs with integral action: auto (all when there are no "
                          "more outputs than inputs, else none), none, or names "
                          "\"y1, y2\""));
  f.push_back(SearchDecades(
      NumbersSetting("input_weight", {1.0}, "R: weight on each input; one entry for all")
          .Positive()
          .AnyLength(),
      2));
  f.push_back(SearchDecades(
      NumberSetting("process_noise", 1e-4, "Kalman: variance of the noise on each state")
          .Positive(),
      2));
  f.push_back(SearchDecades(
      NumberSetting("measurement_noise", 1e-4, "Kalman: variance of each output's noise")
          .Positive(),
      2));
  d.build_system = [](const ControllerSettings& s, const SystemContext& c) {
    generic::LinearDesign design = generic::MakeLinearDesign(c);
    const Plant& plant = *c.plant;
    const int nx = plant.nx(), nu = plant.nu(), ny = plant.ny();
    const std::vector<int> integrated =
        IntegratedOutputs(s.Text("integral_outputs"), plant);
    const int ni = static_cast<int>(integrated.size());
    const Eigen::VectorXd wy = generic::Expand(s, "output_weight", ny, "output");
    const Eigen::VectorXd wu = generic::Expand(s, "input_weight", nu, "input");
    const Eigen::VectorXd wi =
        generic::Expand(s, "integral_weight", ni > 0 ? ni : 1, "integrated output");
    const StateSpace& m = design.discrete;
    Eigen::MatrixXd K;
    Eigen::MatrixXd Qx = m.C.transpose() * wy.asDiagonal() * m.C +
                         s.Number("state_weight") * Eigen::MatrixXd::Identity(nx, nx);
    const Eigen::MatrixXd R = wu.asDiagonal();
    if (ni == 0) {
      K = Dlqr(m.A, m.B, Qx, R).K;
    } else {
      StateSpace sys = m;
      sys.C.resize(ni, nx);
      sys.D = Eigen::MatrixXd::Zero(ni, nu);
      for (int i = 0; i < ni; ++i) sys.C.row(i) = m.C.row(integrated[i]);
      Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(nx + ni, nx + ni);
      Q.topLeftCorner(nx, nx) = Qx;
      Q.bottomRightCorner(ni, ni) = wi.asDiagonal();
      K = Lqi(sys, Q, R).K;
    }
    SteadyStateKalmanFilter filter(
        m, Eigen::MatrixXd::Identity(nx, nx),
        s.Number("process_noise") * Eigen::MatrixXd::Identity(nx, nx),
        s.Number("measurement_noise") * Eigen::MatrixXd::Identity(ny, ny));
    return std::unique_ptr<SystemController>(std::make_unique<GenericLqg>(
        std::move(design), integrated, std::move(K), std::move(filter), c.ts));
  };
  return d;
}

}  // namespace ampc
