// Every built-in plant row at every fidelity: the equilibrium, exact Jacobians against
// central differences, the shooting model against the RK4 step, and the input limits.

#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "ampc/core/systems/linearize.h"
#include "ampc/models/plants/plant.h"
#include "ampc/models/plants/plant_simulation.h"

namespace ampc {
namespace {

struct PlantCase {
  std::string name;
  std::string fidelity;
};

std::vector<PlantCase> BuiltInCases() {
  std::vector<PlantCase> cases;
  for (const std::string& name : RegisteredPlants()) {
    const auto d = FindPlant(name);
    if (d->fidelities.empty()) {
      cases.push_back({name, ""});
    } else {
      for (const std::string& f : d->fidelities) cases.push_back({name, f});
    }
  }
  return cases;
}

std::string CaseName(const PlantCase& c) {
  return c.fidelity.empty() ? c.name : c.name + "/" + c.fidelity;
}

// A point near the equilibrium: each state moved by 5 % of its size (or 0.05), each
// input by 10 % of its value (or 0.1), alternating signs.
void PerturbedPoint(const Plant& plant, const Eigen::VectorXd& x0,
                    const Eigen::VectorXd& u0, Eigen::VectorXd* x, Eigen::VectorXd* u) {
  *x = x0;
  *u = u0;
  for (int i = 0; i < x0.size(); ++i) {
    (*x)(i) += (i % 2 == 0 ? 1.0 : -1.0) * std::max(0.05, 0.05 * std::abs(x0(i)));
  }
  for (int i = 0; i < u0.size(); ++i) {
    (*u)(i) += (i % 2 == 0 ? 1.0 : -1.0) * std::max(0.1, 0.1 * std::abs(u0(i)));
  }
  (void)plant;
}

Linearization FiniteDifferences(const Plant& plant, const Eigen::VectorXd& x,
                                const Eigen::VectorXd& u, const Eigen::VectorXd& p) {
  const auto f = [&](const Eigen::VectorXd& xa, const Eigen::VectorXd& ua) {
    return plant.Derivative(xa, ua, p);
  };
  return LinearizeFiniteDifference(f, x, u);
}

TEST(BuiltInPlantsTest, TableOrder) {
  const std::vector<std::string> names = RegisteredPlants();
  ASSERT_GE(names.size(), 4u);
  const std::vector<std::string> first(names.begin(), names.begin() + 4);
  EXPECT_EQ(first, (std::vector<std::string>{"robot", "cart_pole", "planar_quadrotor",
                                             "quadruple_tank"}));
  EXPECT_EQ(FindPlant("robot")->fidelities,
            (std::vector<std::string>{"full", "rigid", "pendulum"}));
}

TEST(BuiltInPlantsTest, EquilibriumIsStationaryAndAdmissible) {
  for (const PlantCase& c : BuiltInCases()) {
    SCOPED_TRACE(CaseName(c));
    const auto plant = GetPlant(c.name, c.fidelity, "plant");
    const Eigen::VectorXd p = plant->DefaultParameters();
    const auto [x, u] = plant->Equilibrium(p);
    ASSERT_EQ(x.size(), plant->nx());
    ASSERT_EQ(u.size(), plant->nu());
    EXPECT_LE(plant->Derivative(x, u, p).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_EQ(plant->Failure(x, p), "");
    Eigen::VectorXd lo, hi;
    plant->InputLimits(p, &lo, &hi);
    ASSERT_EQ(lo.size(), plant->nu());
    ASSERT_EQ(hi.size(), plant->nu());
    EXPECT_TRUE((lo.array() <= u.array()).all() && (u.array() <= hi.array()).all());
    EXPECT_EQ(plant->Outputs(x, p).size(), plant->ny());
  }
}

TEST(BuiltInPlantsTest, JacobiansMatchCentralDifferences) {
  for (const PlantCase& c : BuiltInCases()) {
    SCOPED_TRACE(CaseName(c));
    const auto plant = GetPlant(c.name, c.fidelity, "plant");
    const Eigen::VectorXd p = plant->DefaultParameters();
    const auto [x0, u0] = plant->Equilibrium(p);
    Eigen::VectorXd x1, u1;
    PerturbedPoint(*plant, x0, u0, &x1, &u1);
    for (const auto& [x, u] : {std::make_pair(x0, u0), std::make_pair(x1, u1)}) {
      const Linearization ad = plant->Linearize(x, u, p);
      const Linearization fd = FiniteDifferences(*plant, x, u, p);
      EXPECT_LE(MaxJacobianDifference(ad, fd), 1e-6);
      EXPECT_LE((ad.f0 - plant->Derivative(x, u, p)).cwiseAbs().maxCoeff(), 1e-12);
      // The output Jacobian too.
      const auto g = [&](const Eigen::VectorXd& xa, const Eigen::VectorXd&) {
        return plant->Outputs(xa, p);
      };
      const Linearization fdy = LinearizeFiniteDifference(g, x, u);
      const Eigen::MatrixXd c_ad = plant->OutputJacobian(x, p);
      ASSERT_EQ(c_ad.rows(), plant->ny());
      ASSERT_EQ(c_ad.cols(), plant->nx());
      EXPECT_LE((c_ad - fdy.A).cwiseAbs().maxCoeff(), 1e-6);
    }
  }
}

TEST(BuiltInPlantsTest, ShootingAgreesWithRk4Step) {
  for (const PlantCase& c : BuiltInCases()) {
    SCOPED_TRACE(CaseName(c));
    const auto plant = GetPlant(c.name, c.fidelity, "plant");
    const Eigen::VectorXd p = plant->DefaultParameters();
    const auto [x0, u0] = plant->Equilibrium(p);
    Eigen::VectorXd x, u;
    PerturbedPoint(*plant, x0, u0, &x, &u);
    // RK4 steps of 1 ms: the full robot's servos are stiff (as PlantSimulator's dt).
    const auto shooting = plant->Shooting(0.05, 50);
    ASSERT_EQ(shooting->nx(), plant->nx());
    ASSERT_EQ(shooting->nu(), plant->nu());
    Eigen::VectorXd next;
    Eigen::MatrixXd jac;
    shooting->Evaluate(x, u, p, &next, &jac);
    const Eigen::VectorXd step = StepPlantRk4(*plant, x, u, p, 0.05, 50);
    EXPECT_LE((next - step).cwiseAbs().maxCoeff(), 1e-12 * (1.0 + step.norm()));
    // The step differs from the start: the point is not an equilibrium.
    EXPECT_GT((step - x).norm(), 1e-6);
    // Its Jacobian against central differences of the RK4 step.
    const auto f = [&](const Eigen::VectorXd& xa, const Eigen::VectorXd& ua) {
      return StepPlantRk4(*plant, xa, ua, p, 0.05, 50);
    };
    const Linearization fd = LinearizeFiniteDifference(f, x, u);
    const Linearization ad{jac.leftCols(plant->nx()), jac.rightCols(plant->nu()), next};
    EXPECT_LE(MaxJacobianDifference(ad, fd), 1e-6);
  }
}

TEST(PlantSimulationTest, SimulatePlantHoldsEachInputOverItsSample) {
  const auto plant = GetPlant("cart_pole", "", "plant");
  const Eigen::VectorXd p = plant->DefaultParameters();
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(4);
  x0(1) = 0.05;
  const std::vector<Eigen::VectorXd> u = {Eigen::VectorXd::Constant(1, 1.0),
                                          Eigen::VectorXd::Constant(1, -2.0)};
  const std::vector<Eigen::VectorXd> xs = SimulatePlant(*plant, x0, u, p, 0.02, 0.005);
  ASSERT_EQ(xs.size(), 3u);
  EXPECT_EQ(xs[0], x0);
  const Eigen::VectorXd x1 = StepPlantRk4(*plant, x0, u[0], p, 0.02, 4);
  const Eigen::VectorXd x2 = StepPlantRk4(*plant, x1, u[1], p, 0.02, 4);
  EXPECT_EQ(xs[1], x1);
  EXPECT_EQ(xs[2], x2);
  EXPECT_THROW(SimulatePlant(*plant, x0, u, p, 0.0, 0.005), std::invalid_argument);
  EXPECT_THROW(StepPlantRk4(*plant, Eigen::VectorXd::Zero(3), u[0], p, 0.02, 1),
               std::invalid_argument);
  EXPECT_THROW(StepPlantRk4(*plant, x0, u[0], p, 0.02, 0), std::invalid_argument);
}

}  // namespace
}  // namespace ampc
