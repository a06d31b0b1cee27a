// Black-box identification of the quadruple-tank process (Johansson 2000) from a log of
// its nonlinear equations around an equilibrium: the identified discrete poles, as
// continuous poles log(z)/Ts, within 5 % of the linearization's −1/T_i.

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "ampc/identification/identify_log.h"

namespace ampc {
namespace {

// K. H. Johansson, "The quadruple-tank process: a multivariable laboratory process with
// an adjustable zero", IEEE Trans. Control Syst. Technol. 8(3), 2000: Tables 1 and 2.
struct Tank {
  std::array<double, 4> A = {28, 32, 28, 32};              // cross sections, cm²
  std::array<double, 4> a = {0.071, 0.057, 0.071, 0.057};  // outlet holes, cm²
  double g = 981;                                          // cm/s²
  std::array<double, 2> k = {3.33, 3.35};                  // pump gains, cm³/(V s)
  std::array<double, 2> gamma = {0.70, 0.60};              // valve splits (P−)
  std::array<double, 2> v0 = {3.0, 3.0};                   // operating voltages, V
};

Tank MinimumPhase() { return Tank{}; }

Tank NonMinimumPhase() {
  Tank t;
  t.k = {3.14, 3.29};
  t.gamma = {0.43, 0.34};
  t.v0 = {3.15, 3.15};
  return t;
}

std::array<double, 4> Derivative(const Tank& p, const std::array<double, 4>& h,
                                 const std::array<double, 2>& v) {
  std::array<double, 4> q;
  for (int i = 0; i < 4; ++i) q[i] = p.a[i] * std::sqrt(2 * p.g * std::max(h[i], 0.0));
  return {(-q[0] + q[2] + p.gamma[0] * p.k[0] * v[0]) / p.A[0],
          (-q[1] + q[3] + p.gamma[1] * p.k[1] * v[1]) / p.A[1],
          (-q[2] + (1 - p.gamma[1]) * p.k[1] * v[1]) / p.A[2],
          (-q[3] + (1 - p.gamma[0]) * p.k[0] * v[0]) / p.A[3]};
}

// The levels where the outflows balance the pumps at v0.
std::array<double, 4> Equilibrium(const Tank& p) {
  const auto level = [&](double flow, int i) {
    const double s = flow / p.a[i];
    return s * s / (2 * p.g);
  };
  const double q3 = (1 - p.gamma[1]) * p.k[1] * p.v0[1];
  const double q4 = (1 - p.gamma[0]) * p.k[0] * p.v0[0];
  return {level(q3 + p.gamma[0] * p.k[0] * p.v0[0], 0),
          level(q4 + p.gamma[1] * p.k[1] * p.v0[1], 1), level(q3, 2), level(q4, 3)};
}

// The linearization's poles −1/T_i, T_i = (A_i/a_i) √(2 h_i/g).
std::vector<double> LinearizationPoles(const Tank& p) {
  const std::array<double, 4> h = Equilibrium(p);
  std::vector<double> out;
  for (int i = 0; i < 4; ++i) {
    out.push_back(-1.0 / (p.A[i] / p.a[i] * std::sqrt(2 * h[i] / p.g)));
  }
  return out;
}

// A log of `n` samples at `ts`: independent PRBS-like ±amplitude steps on v1, v2 (a
// random sign held for `hold` samples) around v0, levels h1, h2 with Gaussian noise.
LogData TankLog(const Tank& p, int n, double ts, double amplitude, int hold, double noise,
                unsigned seed) {
  std::mt19937 rng(seed);
  std::bernoulli_distribution sign(0.5);
  std::normal_distribution<double> e(0.0, noise);
  LogData log;
  log.file = "tank.csv";
  log.ts = ts;
  log.t.resize(n);
  log.u.resize(n, 2);
  log.y.resize(n, 2);
  log.rho = Eigen::VectorXd::Constant(n, p.gamma[0]);
  log.input_names = {"v1", "v2"};
  log.output_names = {"h1", "h2"};
  log.schedule_name = "gamma1";
  log.schedule_unit = "";
  std::array<double, 4> h = Equilibrium(p);
  std::array<double, 2> v = p.v0;
  const int substeps = 10;
  const double dt = ts / substeps;
  for (int k = 0; k < n; ++k) {
    if (k % hold == 0) {
      for (int j = 0; j < 2; ++j) v[j] = p.v0[j] + (sign(rng) ? amplitude : -amplitude);
    }
    log.t(k) = k * ts;
    log.y(k, 0) = h[0] + e(rng);
    log.y(k, 1) = h[1] + e(rng);
    log.u(k, 0) = v[0];
    log.u(k, 1) = v[1];
    for (int s = 0; s < substeps; ++s) {  // RK4, the input held over the sample
      const auto add = [](const std::array<double, 4>& x, const std::array<double, 4>& d,
                          double c) {
        std::array<double, 4> r;
        for (int i = 0; i < 4; ++i) r[i] = x[i] + c * d[i];
        return r;
      };
      const auto k1 = Derivative(p, h, v);
      const auto k2 = Derivative(p, add(h, k1, dt / 2), v);
      const auto k3 = Derivative(p, add(h, k2, dt / 2), v);
      const auto k4 = Derivative(p, add(h, k3, dt), v);
      for (int i = 0; i < 4; ++i)
        h[i] += dt / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
    }
  }
  return log;
}

void ExpectPolesWithinFivePercent(const Tank& tank) {
  const double ts = 1.0;
  const LogData log = TankLog(tank, 6000, ts, 0.15, 15, 0.01, 3);
  IdentifyLogOptions o;
  o.settings.fit.order = 2;
  o.detrend = true;
  const LogIdentification r = IdentifyLog(log, o);
  ASSERT_EQ(r.file.points.size(), 1u);
  const Eigen::VectorXcd z = r.file.points[0].discrete->A.eigenvalues();
  ASSERT_EQ(z.size(), 4);
  std::vector<std::complex<double>> identified;
  for (Eigen::Index i = 0; i < z.size(); ++i) identified.push_back(std::log(z(i)) / ts);
  const std::vector<double> truth = LinearizationPoles(tank);
  // Matched one to one: the pairing with the smallest largest relative error.
  std::vector<int> perm = {0, 1, 2, 3};
  double best = 1e300;
  std::vector<int> best_perm;
  do {
    double worst = 0;
    for (int i = 0; i < 4; ++i) {
      worst =
          std::max(worst, std::abs(identified[perm[i]] - truth[i]) / std::abs(truth[i]));
    }
    if (worst < best) {
      best = worst;
      best_perm = perm;
    }
  } while (std::next_permutation(perm.begin(), perm.end()));
  for (int i = 0; i < 4; ++i) {
    const std::complex<double> l = identified[best_perm[i]];
    std::printf("T%d: true %.5f 1/s, identified %.5f%+.5fi 1/s (%.2f %%)\n", i + 1,
                truth[i], l.real(), l.imag(), 100 * std::abs(l - truth[i]) / -truth[i]);
    EXPECT_LE(std::abs(l - truth[i]), 0.05 * std::abs(truth[i]));
  }
}

TEST(QuadrupleTankIdentifyTest, MinimumPhasePolesWithinFivePercent) {
  ExpectPolesWithinFivePercent(MinimumPhase());
}

TEST(QuadrupleTankIdentifyTest, NonMinimumPhasePolesWithinFivePercent) {
  ExpectPolesWithinFivePercent(NonMinimumPhase());
}

}  // namespace
}  // namespace ampc
