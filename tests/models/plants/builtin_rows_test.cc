// The built-in rows one by one: their published operating points, failure predicates,
// the robot row against the robot's own linearization, and the eigenvalues of each
// linearization at its equilibrium as docs/plants.md lists them.

#include <algorithm>
#include <cmath>
#include <complex>
#include <iostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "ampc/models/plant_parameters.h"
#include "ampc/models/plants/plant.h"
#include "ampc/models/robot_linearization.h"

namespace ampc {
namespace {

Eigen::VectorXd With(const Plant& plant, const std::string& name, double value) {
  return PlantParametersFrom(plant, {{name, value}}, "test", "plant");
}

// Eigenvalues of the linearization at the default equilibrium, sorted by real part
// then imaginary part.
std::vector<std::complex<double>> EquilibriumEigenvalues(const std::string& name,
                                                         const std::string& fidelity) {
  const auto plant = GetPlant(name, fidelity, "plant");
  const Eigen::VectorXd p = plant->DefaultParameters();
  const auto [x, u] = plant->Equilibrium(p);
  const Eigen::VectorXcd e = plant->Linearize(x, u, p).A.eigenvalues();
  std::vector<std::complex<double>> v(e.data(), e.data() + e.size());
  for (auto& z : v) {
    // Exact zeros come out as ±1e-17: print and compare them as 0.
    if (std::abs(z.real()) < 1e-12) z.real(0.0);
    if (std::abs(z.imag()) < 1e-12) z.imag(0.0);
  }
  std::sort(v.begin(), v.end(), [](const auto& a, const auto& b) {
    return a.real() != b.real() ? a.real() < b.real() : a.imag() < b.imag();
  });
  return v;
}

void ExpectEigenvalues(const std::string& name, const std::string& fidelity,
                       const std::vector<std::complex<double>>& expected) {
  const auto v = EquilibriumEigenvalues(name, fidelity);
  std::cout << name << (fidelity.empty() ? "" : "/" + fidelity) << ":";
  std::cout.precision(12);
  for (const auto& z : v)
    std::cout << " " << z.real() << (z.imag() >= 0 ? "+" : "") << z.imag() << "i";
  std::cout << "\n";
  ASSERT_EQ(v.size(), expected.size());
  for (std::size_t i = 0; i < v.size(); ++i) {
    // To 1e-6, relative where |λ| > 1.
    const double tol = 1e-6 * std::max(1.0, std::abs(expected[i]));
    EXPECT_NEAR(v[i].real(), expected[i].real(), tol)
        << name << " " << fidelity << " " << i;
    EXPECT_NEAR(v[i].imag(), expected[i].imag(), tol)
        << name << " " << fidelity << " " << i;
  }
}

TEST(CartPoleRowTest, UprightIsUnstableAndFailuresAreStated) {
  const auto plant = GetPlant("cart_pole", "", "plant");
  const Eigen::VectorXd p = plant->DefaultParameters();
  Eigen::VectorXd x = Eigen::VectorXd::Zero(4);
  EXPECT_EQ(plant->Failure(x, p), "");
  x(1) = 0.8;  // > 45 deg
  EXPECT_EQ(plant->Failure(x, p), "|theta| > failure_angle");
  x(1) = 0.0;
  x(0) = -2.5;
  EXPECT_EQ(plant->Failure(x, p), "|x| > track_limit");
  Eigen::VectorXd lo, hi;
  plant->InputLimits(p, &lo, &hi);
  EXPECT_EQ(lo(0), -10.0);
  EXPECT_EQ(hi(0), 10.0);
  // Barto et al.'s pole: θ̈ = g sin θ / (l (4/3 − m_p cos²θ / (m_c + m_p))) at rest, F =
  // 0.
  x.setZero();
  x(1) = 0.3;
  const double expected = 9.8 * std::sin(0.3) /
                          (0.5 * (4.0 / 3.0 - 0.1 * std::cos(0.3) * std::cos(0.3) / 1.1));
  EXPECT_NEAR(plant->Derivative(x, Eigen::VectorXd::Zero(1), p)(3), expected, 1e-12);
  // A tip payload makes the pole slower (a longer effective pendulum).
  const Eigen::VectorXd heavy = With(*plant, "payload", 0.1);
  const double slow = plant->Derivative(x, Eigen::VectorXd::Zero(1), heavy)(3);
  EXPECT_LT(slow, expected);
  EXPECT_GT(slow, 0.0);
}

TEST(PlanarQuadrotorRowTest, HoverThrustCarriesThePayload) {
  const auto plant = GetPlant("planar_quadrotor", "", "plant");
  const Eigen::VectorXd p = With(*plant, "payload", 0.2);
  const auto [x, u] = plant->Equilibrium(p);
  EXPECT_NEAR(u(0), 0.5 * 0.686 * 9.81, 1e-12);
  EXPECT_EQ(u(0), u(1));
  // The default hover thrust does not hold the payload: it sinks at g·0.2/0.686.
  const auto [x0, u0] = plant->Equilibrium(plant->DefaultParameters());
  EXPECT_NEAR(plant->Derivative(x0, u0, p)(4), -9.81 * 0.2 / 0.686, 1e-12);
  EXPECT_THROW(plant->Equilibrium(With(*plant, "payload", 2.0)), std::invalid_argument);
  Eigen::VectorXd y = x;
  y(2) = 1.5;
  EXPECT_EQ(plant->Failure(y, p), "|phi| > failure_angle");
  y(2) = 0.0;
  y(1) = -2.5;
  EXPECT_EQ(plant->Failure(y, p), "y < floor");
}

TEST(QuadrupleTankRowTest, OperatingPointsOfJohanssonTable2) {
  // Johansson (2000), Table 2: P− h0 = (12.4, 12.7, 1.8, 1.4) cm at v = 3.00 V, P+ h0 =
  // (12.6, 13.0, 4.8, 4.9) cm at 3.15 V. The closed-form levels of the paper's
  // constants agree with the table's to 0.2 cm (the table's are measured).
  const struct {
    std::string fidelity;
    std::vector<double> h0;
  } cases[] = {{"minimum_phase", {12.4, 12.7, 1.8, 1.4}},
               {"nonminimum_phase", {12.6, 13.0, 4.8, 4.9}}};
  for (const auto& c : cases) {
    const auto plant = GetPlant("quadruple_tank", c.fidelity, "plant");
    const auto [h, v] = plant->Equilibrium(plant->DefaultParameters());
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(h(i), c.h0[i], 0.2) << c.fidelity << " " << i;
  }
  // The default fidelity is the minimum-phase setting.
  EXPECT_EQ(GetPlant("quadruple_tank", "", "p")->DefaultParameters(),
            GetPlant("quadruple_tank", "minimum_phase", "p")->DefaultParameters());
  const auto plant = GetPlant("quadruple_tank", "", "plant");
  const Eigen::VectorXd p = plant->DefaultParameters();
  Eigen::VectorXd h = plant->Equilibrium(p).first;
  h(2) = 0.0;
  EXPECT_EQ(plant->Failure(h, p), "tank 3 empty");
  h(2) = 1.0;
  h(1) = 20.5;
  EXPECT_EQ(plant->Failure(h, p), "tank 2 overflows");
  // An empty tank does not drain, and its rate is finite.
  h.setZero();
  const Eigen::VectorXd d = plant->Derivative(h, Eigen::VectorXd::Zero(2), p);
  EXPECT_EQ(d, Eigen::VectorXd::Zero(4));
  EXPECT_THROW(plant->Equilibrium(With(*plant, "gamma2", 1.0)), std::invalid_argument);
}

TEST(QuadrupleTankRowTest, PhaseOfTheZeroFollowsTheValves) {
  // Johansson: the transmission zero of G(s) is in the right half plane iff
  // γ1 + γ2 < 1. det G(s) ∝ (1 + s T3)(1 + s T4) − (1 − γ1)(1 − γ2)/(γ1 γ2), so the
  // sign of its value at s = 0 tells the phase: det G(0) < 0 ⇔ non-minimum phase.
  for (const std::string f : {"minimum_phase", "nonminimum_phase"}) {
    const auto plant = GetPlant("quadruple_tank", f, "plant");
    const Eigen::VectorXd p = plant->DefaultParameters();
    const auto [h, v] = plant->Equilibrium(p);
    const Linearization lin = plant->Linearize(h, v, p);
    const Eigen::MatrixXd g0 =
        -plant->OutputJacobian(h, p) * lin.A.inverse() * lin.B;  // DC gain
    const double gamma_sum =
        p(plant->ParameterIndex("gamma1")) + p(plant->ParameterIndex("gamma2"));
    EXPECT_EQ(g0.determinant() < 0.0, gamma_sum < 1.0) << f;
    EXPECT_EQ(gamma_sum < 1.0, f == "nonminimum_phase");
  }
}

TEST(RobotRowTest, MatchesTheRobotLinearization) {
  const struct {
    std::string name;
    PlantFidelity fidelity;
  } cases[] = {{"full", PlantFidelity::kFull},
               {"rigid", PlantFidelity::kRigid},
               {"pendulum", PlantFidelity::kPendulum}};
  for (const auto& c : cases) {
    for (const double payload : {0.0, 0.2}) {
      const auto plant = GetPlant("robot", c.name, "plant");
      const Eigen::VectorXd p = With(*plant, "payload", payload);
      PlantParameters rp;
      rp.payload = payload;
      const RobotLinearization ref = LinearizeUpright(c.fidelity, rp);
      const auto [x, u] = plant->Equilibrium(p);
      EXPECT_EQ(x, ref.x_op) << c.name;
      const Linearization lin = plant->Linearize(x, u, p);
      EXPECT_EQ(lin.A, ref.continuous.A) << c.name;
      EXPECT_EQ(lin.B, ref.continuous.B) << c.name;
      EXPECT_EQ(plant->OutputJacobian(x, p), ref.continuous.C) << c.name;
      std::vector<std::string> names;
      for (const SignalSpec& s : plant->states()) names.push_back(s.name);
      EXPECT_EQ(names, StateNames(c.fidelity, rp));
      EXPECT_NEAR(plant->Outputs(x, p)(1), 0.0, 1e-12);
    }
  }
  const auto plant = GetPlant("robot", "", "plant");
  EXPECT_EQ(plant->nx(), 10);  // the default fidelity is the full model
  const Eigen::VectorXd p = plant->DefaultParameters();
  Eigen::VectorXd lo, hi;
  plant->InputLimits(p, &lo, &hi);
  EXPECT_EQ(hi(0), 15.0);
  EXPECT_EQ(lo(0), -15.0);
  Eigen::VectorXd x = plant->Equilibrium(p).first;
  EXPECT_EQ(plant->Failure(x, p), "");
  x(1) += 1.2;  // θ₀ tipped forward by ~69 deg: θ_cog beyond 60 deg
  EXPECT_EQ(plant->Failure(x, p), "|theta_cog| > fallen_angle (fell)");
  // Both the payload and the last link's mass reach the dynamics.
  const Eigen::VectorXd a = PlantParametersFrom(*plant, {{"payload", 0.1}}, "t", "p");
  const Eigen::VectorXd b =
      PlantParametersFrom(*plant, {{"last_link_mass", 0.3}, {"payload", 0.0}}, "t", "p");
  const Eigen::VectorXd x0 = Eigen::VectorXd::Zero(10);
  EXPECT_NE(plant->Derivative(x0, Eigen::VectorXd::Zero(1), a),
            plant->Derivative(x0, Eigen::VectorXd::Zero(1), p));
  EXPECT_NE(plant->Derivative(x0, Eigen::VectorXd::Zero(1), b),
            plant->Derivative(x0, Eigen::VectorXd::Zero(1), p));
}

// The values docs/plants.md lists (A at the default equilibrium; continuous, 1/s).
TEST(PlantEigenvaluesTest, AsDocsPlantsMdListsThem) {
  ExpectEigenvalues(
      "robot", "full",
      {-2582.75295203, -500.237285437, -78.0692827035, -25.2170032867, -20.2663251381,
       -19.965987243, -5.23986139646, 0.0, 0.0, 5.23587795093});
  ExpectEigenvalues("robot", "rigid", {-5.22875399036, 0.0, 0.0, 5.22875399036});
  ExpectEigenvalues("robot", "pendulum", {-6.78753517146, 0.0, 0.0, 6.78753517146});
  ExpectEigenvalues("cart_pole", "", {-3.97185218206, 0.0, 0.0, 3.97185218206});
  ExpectEigenvalues("planar_quadrotor", "", {0.0, 0.0, 0.0, 0.0, 0.0, 0.0});
  ExpectEigenvalues(
      "quadruple_tank", "minimum_phase",
      {-0.0439340884861, -0.0332339527027, -0.0160369595673, -0.0110338048355});
  ExpectEigenvalues(
      "quadruple_tank", "nonminimum_phase",
      {-0.0258212514074, -0.0176666287534, -0.0159212475313, -0.010871864992});
}

}  // namespace
}  // namespace ampc
