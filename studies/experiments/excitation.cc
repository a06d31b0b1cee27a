#include "ampc/studies/experiments/excitation.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

namespace ampc {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Taps of maximum-length Fibonacci LFSRs (bits counted from 1), orders 2…20.
const std::vector<std::vector<int>>& LfsrTaps() {
  static const std::vector<std::vector<int>> taps = {{},
                                                     {},
                                                     {2, 1},
                                                     {3, 2},
                                                     {4, 3},
                                                     {5, 3},
                                                     {6, 5},
                                                     {7, 6},
                                                     {8, 6, 5, 4},
                                                     {9, 5},
                                                     {10, 7},
                                                     {11, 9},
                                                     {12, 6, 4, 1},
                                                     {13, 4, 3, 1},
                                                     {14, 5, 3, 1},
                                                     {15, 14},
                                                     {16, 15, 13, 4},
                                                     {17, 14},
                                                     {18, 11},
                                                     {19, 6, 2, 1},
                                                     {20, 17}};
  return taps;
}

Eigen::VectorXd Prbs(const ExcitationSettings& s, int n, double ts) {
  const int clock =
      std::max(1, static_cast<int>(std::lround(1.0 / (2.5 * s.f_high * ts))));
  // Shortest register whose period (2^order − 1) clocks covers 1/f_low.
  int order = 2;
  while (order < 20 && ((1 << order) - 1) * clock * ts < 1.0 / s.f_low) ++order;
  const std::vector<int>& taps = LfsrTaps()[static_cast<std::size_t>(order)];
  const std::uint32_t mask = (1u << order) - 1u;
  std::uint32_t state = static_cast<std::uint32_t>(s.seed % mask) + 1u;  // never 0
  Eigen::VectorXd u(n);
  double level = 0.0;
  for (int k = 0; k < n; ++k) {
    if (k % clock == 0) {
      level = (state & 1u) ? s.amplitude : -s.amplitude;
      std::uint32_t bit = 0;
      for (int t : taps) bit ^= (state >> (order - t)) & 1u;
      state = ((state >> 1) | (bit << (order - 1))) & mask;
    }
    u(k) = level;
  }
  return u;
}

Eigen::VectorXd Multisine(const ExcitationSettings& s, int n, double ts) {
  const double df = 1.0 / (n * ts);
  std::vector<long> bins;
  const int count = 40;
  for (int i = 0; i < count; ++i) {
    const double f = s.f_low * std::pow(s.f_high / s.f_low, i / (count - 1.0));
    const long b = std::max(1L, std::lround(f / df));
    if (bins.empty() || b != bins.back()) bins.push_back(b);
  }
  std::mt19937_64 rng(s.seed);
  std::uniform_real_distribution<double> phase(0.0, 2.0 * kPi);
  Eigen::VectorXd u = Eigen::VectorXd::Zero(n);
  for (long b : bins) {
    const double phi = phase(rng);
    for (int k = 0; k < n; ++k) u(k) += std::sin(2.0 * kPi * b * df * k * ts + phi);
  }
  const double peak = u.cwiseAbs().maxCoeff();
  if (peak > 0.0) u *= s.amplitude / peak;
  return u;
}

class TorqueExcitedCascade final : public CascadeController {
 public:
  TorqueExcitedCascade(std::unique_ptr<CascadeController> inner, Eigen::VectorXd torque,
                       double ts, double limit)
      : inner_(std::move(inner)), torque_(std::move(torque)), ts_(ts), limit_(limit) {}

  std::string_view name() const override { return inner_->name(); }

  CascadeOutput Step(const CascadeMeasurement& m) override {
    CascadeOutput out = inner_->Step(m);
    const long k = std::lround(m.t / ts_);
    if (k >= 0 && k < torque_.size()) {
      out.torque = std::clamp(out.torque + torque_(k), -limit_, limit_);
    }
    return out;
  }

  void Reset() override { inner_->Reset(); }
  const QpProblem* last_qp() const override { return inner_->last_qp(); }

 private:
  std::unique_ptr<CascadeController> inner_;
  Eigen::VectorXd torque_;
  double ts_;
  double limit_;
};

}  // namespace

ExcitationKind ParseExcitationKind(const std::string& word) {
  if (word == "none") return ExcitationKind::kNone;
  if (word == "prbs") return ExcitationKind::kPrbs;
  if (word == "multisine") return ExcitationKind::kMultisine;
  throw std::invalid_argument("excitation must be none, prbs or multisine, got '" + word +
                              "'");
}

void ExcitationSettings::Validate(double ts) const {
  if (!(std::isfinite(ts) && ts > 0.0)) {
    throw std::invalid_argument("excitation: ts must be > 0");
  }
  if (!(std::isfinite(amplitude) && amplitude > 0.0)) {
    throw std::invalid_argument("amplitude: must be > 0");
  }
  if (!(std::isfinite(f_low) && f_low > 0.0)) {
    throw std::invalid_argument("band: the lowest frequency must be > 0 Hz");
  }
  if (!(std::isfinite(f_high) && f_high > f_low && f_high <= 0.5 / ts * (1 + 1e-12))) {
    throw std::invalid_argument(
        "band: the highest frequency must be above the lowest and at most the Nyquist "
        "frequency " +
        std::to_string(0.5 / ts) + " Hz");
  }
}

Eigen::VectorXd ExcitationSignal(const ExcitationSettings& s, int n, double ts) {
  if (n < 1) throw std::invalid_argument("ExcitationSignal: n must be >= 1");
  if (s.kind == ExcitationKind::kNone) return Eigen::VectorXd::Zero(n);
  s.Validate(ts);
  return s.kind == ExcitationKind::kPrbs ? Prbs(s, n, ts) : Multisine(s, n, ts);
}

HeldSchedule AddToSchedule(const HeldSchedule& base, const Eigen::VectorXd& signal,
                           double ts) {
  HeldSchedule out;
  out.points.reserve(static_cast<std::size_t>(signal.size()));
  for (Eigen::Index k = 0; k < signal.size(); ++k) {
    const double t = k * ts;
    out.points.emplace_back(t, base.At(t + 1e-9 * ts) + signal(k));
  }
  return out;
}

HeldSchedule PayloadSteps(const std::vector<double>& values, double duration) {
  if (values.empty()) throw std::invalid_argument("payload steps: no values");
  HeldSchedule out;
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!(std::isfinite(values[i]) && values[i] >= 0.0)) {
      throw std::invalid_argument("payload steps: value " + std::to_string(i) +
                                  " must be >= 0 kg");
    }
    out.points.emplace_back(duration * static_cast<double>(i) / values.size(), values[i]);
  }
  return out;
}

std::unique_ptr<CascadeController> WithTorqueExcitation(
    std::unique_ptr<CascadeController> inner, Eigen::VectorXd torque, double ts,
    double limit) {
  return std::make_unique<TorqueExcitedCascade>(std::move(inner), std::move(torque), ts,
                                                limit);
}

}  // namespace ampc
