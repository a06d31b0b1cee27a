// Black-box identification of the quadruple-tank process (the plant table's
// quadruple_tank row, Johansson 2000) from a log of its nonlinear equations around the
// equilibrium: the identified discrete poles, as continuous poles log(z)/Ts, within 5 %
// of the eigenvalues of the row's linearization there.

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "ampc/identification/identify_log.h"
#include "ampc/identification/tank_greybox.h"
#include "ampc/models/plants/plant.h"
#include "ampc/models/plants/plant_simulation.h"

namespace ampc {
namespace {

// A log of `n` samples at `ts` of the row at `fidelity`: independent random ±amplitude
// steps on v1, v2 (a sign drawn every `hold` samples) around the equilibrium's
// voltages, levels h1, h2 with Gaussian noise; ρ the (constant) gamma1.
LogData TankLog(const Plant& plant, int n, double ts, double amplitude, int hold,
                double noise, unsigned seed) {
  const Eigen::VectorXd p = plant.DefaultParameters();
  const auto [x0, u0] = plant.Equilibrium(p);
  std::mt19937 rng(seed);
  std::bernoulli_distribution sign(0.5);
  std::normal_distribution<double> e(0.0, noise);
  std::vector<Eigen::VectorXd> u(static_cast<std::size_t>(n));
  Eigen::VectorXd v = u0;
  for (int k = 0; k < n; ++k) {
    if (k % hold == 0) {
      for (int j = 0; j < 2; ++j) v(j) = u0(j) + (sign(rng) ? amplitude : -amplitude);
    }
    u[static_cast<std::size_t>(k)] = v;
  }
  const std::vector<Eigen::VectorXd> x = SimulatePlant(plant, x0, u, p, ts, 0.1);
  LogData log;
  log.file = "tank.csv";
  log.ts = ts;
  log.t.resize(n);
  log.u.resize(n, 2);
  log.y.resize(n, 2);
  log.rho = Eigen::VectorXd::Constant(n, p(plant.ParameterIndex("gamma1")));
  log.input_names = {"v1", "v2"};
  log.output_names = {"h1", "h2"};
  log.schedule_name = "gamma1";
  log.schedule_unit = "";
  for (int k = 0; k < n; ++k) {
    const Eigen::VectorXd y = plant.Outputs(x[static_cast<std::size_t>(k)], p);
    log.t(k) = k * ts;
    log.u.row(k) = u[static_cast<std::size_t>(k)].transpose();
    log.y(k, 0) = y(0) + e(rng);
    log.y(k, 1) = y(1) + e(rng);
  }
  return log;
}

void ExpectPolesWithinFivePercent(const std::string& fidelity) {
  const auto plant = GetPlant("quadruple_tank", fidelity, "plant");
  const double ts = 1.0;
  const LogData log = TankLog(*plant, 6000, ts, 0.15, 15, 0.01, 3);
  IdentifyLogOptions o;
  o.settings.fit.order = 2;  // per output: h1 sees tanks 1 and 3, h2 tanks 2 and 4
  o.detrend = true;
  const LogIdentification r = IdentifyLog(log, o);
  ASSERT_EQ(r.file.points.size(), 1u);
  EXPECT_NEAR(r.file.points[0].fit.at("operating_point.v1"),
              plant->Equilibrium(plant->DefaultParameters()).second(0), 0.02);
  const Eigen::VectorXcd z = r.file.points[0].discrete->A.eigenvalues();
  ASSERT_EQ(z.size(), 4);
  std::vector<std::complex<double>> identified;
  for (Eigen::Index i = 0; i < z.size(); ++i) identified.push_back(std::log(z(i)) / ts);
  const Eigen::VectorXd p = plant->DefaultParameters();
  const auto [x0, u0] = plant->Equilibrium(p);
  const Eigen::VectorXcd truth = plant->Linearize(x0, u0, p).A.eigenvalues();
  ASSERT_EQ(truth.size(), 4);
  // Matched one to one: of the 24 pairings, the one with the smallest largest
  // relative error |λ̂ − λ| / |λ|.
  std::vector<int> perm = {0, 1, 2, 3};
  double best = 1e300;
  std::vector<int> best_perm;
  do {
    double worst = 0;
    for (int i = 0; i < 4; ++i) {
      worst = std::max(
          worst, std::abs(identified[static_cast<std::size_t>(perm[i])] - truth(i)) /
                     std::abs(truth(i)));
    }
    if (worst < best) {
      best = worst;
      best_perm = perm;
    }
  } while (std::next_permutation(perm.begin(), perm.end()));
  for (int i = 0; i < 4; ++i) {
    const std::complex<double> l = identified[static_cast<std::size_t>(best_perm[i])];
    std::printf("%s: true %.5f%+.5fi 1/s, identified %.5f%+.5fi 1/s (%.2f %%)\n",
                fidelity.c_str(), truth(i).real(), truth(i).imag(), l.real(), l.imag(),
                100 * std::abs(l - truth(i)) / std::abs(truth(i)));
    EXPECT_LE(std::abs(l - truth(i)), 0.05 * std::abs(truth(i)));
  }
}

TEST(QuadrupleTankIdentifyTest, MinimumPhasePolesWithinFivePercent) {
  ExpectPolesWithinFivePercent("minimum_phase");
}

TEST(QuadrupleTankIdentifyTest, NonMinimumPhasePolesWithinFivePercent) {
  ExpectPolesWithinFivePercent("nonminimum_phase");
}

// The grey box from a guess 20 % off in the outlets and 0.05 off in the valve splits:
// the row's values back within 1 %, their 95 % intervals holding them.
TEST(QuadrupleTankIdentifyTest, GreyBoxRecoversTheOutletsAndValveSplits) {
  for (const std::string fidelity : {"minimum_phase", "nonminimum_phase"}) {
    const auto plant = GetPlant("quadruple_tank", fidelity, "plant");
    const LogData log = TankLog(*plant, 3000, 1.0, 0.15, 15, 0.01, 3);
    const Eigen::VectorXd truth = plant->DefaultParameters();
    Eigen::VectorXd guess = truth;
    for (const char* name : {"a1", "a2", "a3", "a4"})
      guess(plant->ParameterIndex(name)) *= 1.2;
    guess(plant->ParameterIndex("gamma1")) -= 0.05;
    guess(plant->ParameterIndex("gamma2")) += 0.05;
    const TankGreyBoxFit fit = FitQuadrupleTankGreyBox(log, *plant, guess);
    ASSERT_TRUE(fit.covariance_available) << fidelity;
    ASSERT_EQ(fit.quantities.size(), 6u);
    for (const EstimatedQuantity& q : fit.quantities) {
      const double t = truth(plant->ParameterIndex(q.name));
      std::printf("%s %s: %.5f +- %.5f (true %.5f)\n", fidelity.c_str(), q.name.c_str(),
                  q.value, 1.96 * q.std, t);
      EXPECT_NEAR(q.value, t, 0.01 * t) << fidelity << " " << q.name;
      EXPECT_LE(q.low, t) << q.name;
      EXPECT_GE(q.high, t) << q.name;
    }
    EXPECT_GT(fit.fit_percent(0), 90.0);
    // The file's model is the row's linearization at the estimates: its poles those of
    // the row's at the true values within 1 %.
    ASSERT_EQ(fit.file.points.size(), 1u);
    const auto [x0, u0] = plant->Equilibrium(truth);
    Eigen::VectorXd poles = plant->Linearize(x0, u0, truth).A.eigenvalues().real();
    Eigen::VectorXd found = fit.file.points[0].continuous->A.eigenvalues().real();
    std::sort(poles.data(), poles.data() + 4);
    std::sort(found.data(), found.data() + 4);
    for (int i = 0; i < 4; ++i)
      EXPECT_NEAR(found(i), poles(i), 0.01 * std::abs(poles(i)));
  }
}

}  // namespace
}  // namespace ampc
