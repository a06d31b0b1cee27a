#include "ampc/core/estimation/extended_kalman_filter.h"

#include <stdexcept>
#include <string>
#include <utility>

namespace ampc {

void EkfSettings::Validate(int nx, int nu) const {
  const auto fail = [](const std::string& what) {
    throw std::invalid_argument("EkfSettings: " + what);
  };
  if (C.cols() != nx || C.rows() < 1) {
    fail("C must have nx = " + std::to_string(nx) + " columns and >= 1 row, has " +
         std::to_string(C.rows()) + " x " + std::to_string(C.cols()));
  }
  if (state_noise.size() != nx || !(state_noise.array() >= 0.0).all()) {
    fail("state_noise needs nx entries >= 0");
  }
  if (disturbance_noise.size() != nu || !(disturbance_noise.array() >= 0.0).all()) {
    fail("disturbance_noise needs nu entries >= 0");
  }
  if (measurement_noise.size() != C.rows() || !(measurement_noise.array() > 0.0).all()) {
    fail("measurement_noise needs ny entries > 0");
  }
  if (initial_variance.size() != nx + nu || !(initial_variance.array() > 0.0).all()) {
    fail("initial_variance needs nx + nu entries > 0");
  }
}

InputDisturbanceEkf::InputDisturbanceEkf(std::shared_ptr<const ShootingDynamics> dynamics,
                                         const EkfSettings& settings)
    : f_(std::move(dynamics)), settings_(settings) {
  if (!f_) throw std::invalid_argument("InputDisturbanceEkf: no dynamics");
  nx_ = f_->nx();
  nu_ = f_->nu();
  settings_.Validate(nx_, nu_);
  Initialize(Eigen::VectorXd::Zero(nx_));
}

void InputDisturbanceEkf::Initialize(const Eigen::VectorXd& s0) {
  if (s0.size() != nx_) {
    throw std::invalid_argument("InputDisturbanceEkf::Initialize: expected " +
                                std::to_string(nx_) + " states, got " +
                                std::to_string(s0.size()));
  }
  z_ = Eigen::VectorXd::Zero(nx_ + nu_);
  z_.head(nx_) = s0;
  P_ = settings_.initial_variance.asDiagonal();
}

void InputDisturbanceEkf::Update(const Eigen::VectorXd& y) {
  const Eigen::MatrixXd& C = settings_.C;
  if (y.size() != C.rows()) {
    throw std::invalid_argument("InputDisturbanceEkf::Update: expected " +
                                std::to_string(C.rows()) + " measurements, got " +
                                std::to_string(y.size()));
  }
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(C.rows(), nx_ + nu_);
  H.leftCols(nx_) = C;
  const Eigen::MatrixXd S =
      H * P_ * H.transpose() + Eigen::MatrixXd(settings_.measurement_noise.asDiagonal());
  const Eigen::MatrixXd K =
      P_ * H.transpose() * S.llt().solve(Eigen::MatrixXd::Identity(S.rows(), S.rows()));
  z_ += K * (y - C * z_.head(nx_));
  // Joseph form: stays symmetric positive semidefinite.
  const Eigen::MatrixXd I_KH = Eigen::MatrixXd::Identity(nx_ + nu_, nx_ + nu_) - K * H;
  P_ = I_KH * P_ * I_KH.transpose() +
       K * settings_.measurement_noise.asDiagonal() * K.transpose();
}

void InputDisturbanceEkf::Predict(const Eigen::VectorXd& u, const Eigen::VectorXd& p) {
  Eigen::VectorXd next;
  Eigen::MatrixXd J;
  const Eigen::VectorXd d = z_.tail(nu_);
  f_->Evaluate(z_.head(nx_), u + d, p, &next, &J);
  Eigen::MatrixXd A = Eigen::MatrixXd::Identity(nx_ + nu_, nx_ + nu_);
  A.topLeftCorner(nx_, nx_) = J.leftCols(nx_);
  A.topRightCorner(nx_, nu_) = J.rightCols(nu_);  // d enters like u
  z_.head(nx_) = next;
  Eigen::VectorXd q(nx_ + nu_);
  q << settings_.state_noise, settings_.disturbance_noise;
  P_ = A * P_ * A.transpose();
  P_.diagonal() += q;
}

}  // namespace ampc
