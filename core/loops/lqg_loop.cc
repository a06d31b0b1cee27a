#include "ampc/core/loops/lqg_loop.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "ampc/core/systems/discretize.h"

namespace ampc {

namespace {

Eigen::MatrixXd DiagonalOf(const Eigen::VectorXd& v, int n, const char* name) {
  if (v.size() == 1) return Eigen::MatrixXd::Identity(n, n) * v(0);
  if (v.size() != n) {
    throw std::invalid_argument(std::string("LqgLoopSettings: ") + name + " has " +
                                std::to_string(v.size()) + " entries, expected 1 or " +
                                std::to_string(n));
  }
  return v.asDiagonal();
}

StateSpace CheckedDiscrete(const StateSpace& model, double ts) {
  model.Validate();
  if (model.IsDiscrete())
    throw std::invalid_argument("LqgLoop: the model must be continuous");
  if (model.nu() != 1 || model.ny() != 1) {
    throw std::invalid_argument("LqgLoop: the model must have one input and one output");
  }
  return DiscretizeZoh(model, ts);
}

}  // namespace

void LqgLoopSettings::Validate() const {
  const auto fail = [](const std::string& what) {
    throw std::invalid_argument("LqgLoopSettings: " + what);
  };
  if (q.size() == 0 || (q.array() < 0.0).any() || !q.allFinite()) fail("q must be >= 0");
  if (!(qi >= 0.0)) fail("qi must be >= 0");
  if (!(r > 0.0)) fail("r must be > 0");
  if (qn.size() == 0 || (qn.array() < 0.0).any() || !qn.allFinite())
    fail("qn must be >= 0");
  if (!(rn > 0.0)) fail("rn must be > 0");
  if (!(output_limit > 0.0)) fail("output_limit must be > 0");
}

LqgLoop::LqgLoop(const StateSpace& model, double ts, const LqgLoopSettings& settings)
    : discrete_(CheckedDiscrete(model, ts)),
      settings_((settings.Validate(), settings)),
      ts_(ts),
      lqr_([&] {
        const int n = discrete_.nx();
        Eigen::MatrixXd q = Eigen::MatrixXd::Zero(n + 1, n + 1);
        q.topLeftCorner(n, n) = DiagonalOf(settings.q, n, "q");
        q(n, n) = settings.qi;
        return Lqi(discrete_, q, Eigen::MatrixXd::Constant(1, 1, settings.r));
      }()),
      filter_(discrete_, Eigen::MatrixXd::Identity(discrete_.nx(), discrete_.nx()),
              DiagonalOf(settings.qn, discrete_.nx(), "qn"),
              Eigen::MatrixXd::Constant(1, 1, settings.rn)),
      u_(Eigen::VectorXd::Zero(1)),
      y_(Eigen::VectorXd::Zero(1)) {}

double LqgLoop::Step(double reference, double measurement) {
  const int n = discrete_.nx();
  y_(0) = measurement;
  const Eigen::VectorXd& x = filter_.Correct(y_);
  const double unsaturated = -(lqr_.K.leftCols(n) * x)(0) - lqr_.K(0, n) * integral_;
  const double limit = settings_.output_limit;
  const double u = std::clamp(unsaturated, -limit, limit);
  // Conditional integration: integrate unless that pushes further into saturation.
  const double error = reference - measurement;
  const double du_dz = -lqr_.K(0, n);  // effect of the integrator on u
  const bool saturated_high = unsaturated > limit && du_dz * error > 0.0;
  const bool saturated_low = unsaturated < -limit && du_dz * error < 0.0;
  if (!saturated_high && !saturated_low) integral_ += ts_ * error;
  u_(0) = u;
  filter_.Predict(u_);
  return u;
}

void LqgLoop::Reset() {
  integral_ = 0.0;
  filter_.Reset(Eigen::VectorXd::Zero(discrete_.nx()));
}

}  // namespace ampc
