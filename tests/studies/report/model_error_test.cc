// The model-error table (report.md "What adaptation can gain", model_error.csv) against
// independent computations: the virtual pendulum's analytic pole and gain (docs/plant.md)
// for the design models, and for the plant the eigenvalues of the discrete models `ampc
// linearize` writes and finite differences of the nonlinear full model.

#include "ampc/studies/report/model_error.h"

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Eigenvalues>

#include "ampc/models/cog.h"
#include "ampc/models/robot_linearization.h"
#include "ampc/models/robot_models.h"
#include "ampc/studies/engine/study_config.h"

namespace ampc {
namespace {
namespace model_error {  // its own names in the unity build of the test program

const ModelErrorRow* Find(const ModelErrorTable& t, const std::string& model,
                          double rho) {
  for (const ModelErrorRow& r : t.rows) {
    if (r.model == model && std::abs(r.rho_kg - rho) < 1e-12) return &r;
  }
  return nullptr;
}

// The linearized virtual pendulum (docs/plant.md): (M_e + m) ẍ + m l θ̈ = τ/R and
// m l ẍ + m l² θ̈ − m g l θ = 0 give θ̈ = (M_e + m) g θ / (M_e l) − τ / (R M_e l).
LeanResponse AnalyticPendulum(const PlantParameters& p) {
  const CenterOfGravity<double> cog = LockedArmCenterOfGravity(p);
  const double me = p.effective_base_mass();
  return {std::sqrt((me + cog.mass) * p.gravity / (me * cog.length)),
          -1.0 / (p.wheel_radius * me * cog.length)};
}

TEST(ModelErrorTest, DesignModelsAreTheAnalyticPendulum) {
  const StudyConfig config;
  const ModelErrorTable t = ComputeModelError(config);
  EXPECT_EQ(t.rhos, (std::vector<double>{0.2, 0.3, 0.4}));  // grid ∪ scenario's 0.2, 0.4
  const LeanResponse nominal = AnalyticPendulum(config.plant);
  for (const double rho : t.rhos) {
    SCOPED_TRACE(rho);
    PlantParameters p = config.plant;
    p.payload = p.PayloadFor(rho);
    const LeanResponse analytic = AnalyticPendulum(p);
    const ModelErrorRow* ampc = Find(t, "ampc_design", rho);
    const ModelErrorRow* mpc = Find(t, "mpc_design", rho);
    ASSERT_NE(ampc, nullptr);
    ASSERT_NE(mpc, nullptr);
    EXPECT_NEAR(ampc->lean.unstable_pole, analytic.unstable_pole, 1e-9);
    EXPECT_NEAR(ampc->lean.input_gain, analytic.input_gain, 1e-9);
    // The fixed MPC keeps the nominal model whatever ρ.
    EXPECT_NEAR(mpc->lean.unstable_pole, nominal.unstable_pole, 1e-9);
    EXPECT_NEAR(mpc->lean.input_gain, nominal.input_gain, 1e-9);
  }
  // The figures: the design pole 6.79 → 6.44 rad/s across ρ.
  EXPECT_NEAR(Find(t, "ampc_design", 0.2)->lean.unstable_pole, 6.79, 0.005);
  EXPECT_NEAR(Find(t, "ampc_design", 0.4)->lean.unstable_pole, 6.44, 0.005);
}

TEST(ModelErrorTest, PlantRowsAreTheFullPlantsLinearization) {
  const StudyConfig config;
  const ModelErrorTable t = ComputeModelError(config);
  EXPECT_EQ(t.plant, "full");
  for (const double rho : t.rhos) {
    SCOPED_TRACE(rho);
    PlantParameters p = config.plant;
    p.payload = p.PayloadFor(rho);
    const ModelErrorRow* row = Find(t, "plant", rho);
    ASSERT_NE(row, nullptr);
    // The pole from the discrete model `ampc linearize --plant full` writes:
    // ln of the largest |eigenvalue| over ts.
    const LpvFile file = RobotLpvFile(PlantFidelity::kFull, p, {rho}, 0.01);
    const StateSpace& d = *file.points.at(0).discrete;
    const Eigen::VectorXcd z = Eigen::EigenSolver<Eigen::MatrixXd>(d.A).eigenvalues();
    double largest = 0.0;
    for (Eigen::Index i = 0; i < z.size(); ++i)
      largest = std::max(largest, std::abs(z(i)));
    EXPECT_NEAR(row->lean.unstable_pole, std::log(largest) / d.ts, 1e-6);
    // The gain by central differences of the nonlinear model at the equilibrium:
    // ∂θ̈_cog/∂τ = Σ_i ∂θ_cog/∂q_i · ∂q̈_i/∂τ.
    const UprightEquilibrium eq = FindUprightEquilibrium(PlantFidelity::kFull, p);
    const ModelVector<double> x = eq.x;
    const int nq = p.num_coordinates();
    const double h = 1e-4;
    const ModelVector<double> up = FullModel::Derivative<double>(0.0, x, h, p);
    const ModelVector<double> down = FullModel::Derivative<double>(0.0, x, -h, p);
    double gain = 0.0;
    for (int i = 0; i < nq; ++i) {
      ModelVector<double> xp = x, xm = x;
      xp(i) += 1e-6;
      xm(i) -= 1e-6;
      const double dtheta =
          (FullModel::ThetaCog<double>(xp, p) - FullModel::ThetaCog<double>(xm, p)) /
          2e-6;
      gain += dtheta * (up(nq + i) - down(nq + i)) / (2.0 * h);
    }
    EXPECT_NEAR(row->lean.input_gain, gain, 1e-6 * std::abs(gain));
  }
  // The figure: the plant's pole 5.23 rad/s at the nominal ρ.
  EXPECT_NEAR(Find(t, "plant", 0.2)->lean.unstable_pole, 5.236, 0.001);
}

TEST(ModelErrorTest, TheTableCoversTheScenariosPayloadsAndItsCsvHasTheColumns) {
  StudyConfig config;
  config.scenario.payload.points = {{0, 0}, {100, 0.15}};  // ρ = 0.35 kg, between points
  const ModelErrorTable t = ComputeModelError(config);
  EXPECT_EQ(t.rhos, (std::vector<double>{0.2, 0.3, 0.35, 0.4}));
  // Between grid points the AMPC's model is interpolated, not the pendulum at 0.35 kg.
  const double mid = 0.5 * (Find(t, "ampc_design", 0.3)->lean.unstable_pole +
                            Find(t, "ampc_design", 0.4)->lean.unstable_pole);
  EXPECT_NEAR(Find(t, "ampc_design", 0.35)->lean.unstable_pole, mid, 0.01);
  std::istringstream csv(ModelErrorCsv(t));
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, "model,rho_kg,unstable_pole_rad_s,input_gain");
  std::getline(csv, line);
  EXPECT_EQ(line.rfind("plant,0.2,5.23", 0), 0u) << line;
  std::size_t rows = 0;
  while (std::getline(csv, line)) ++rows;
  EXPECT_EQ(rows + 1, 3 * t.rhos.size());
}

TEST(ModelErrorTest, TheReportsReadingFollowsTheNumbers) {
  const StudyConfig config;
  const std::string md = ModelErrorMarkdown(ComputeModelError(config));
  EXPECT_NE(md.find("## What adaptation can gain: design models against the plant"),
            std::string::npos);
  EXPECT_NE(md.find("| 0.4 | 4.948 | 6.443 | 6.788 |"), std::string::npos) << md;
  EXPECT_NE(md.find("at most 0.3445 rad/s closer"), std::string::npos) << md;
  EXPECT_NE(md.find("Most of the model error is common"), std::string::npos) << md;
  // A one-point grid schedules nothing: the reading says so.
  StudyConfig fixed;
  ControllerSettings ampc = fixed.Settings("ampc_lqg");
  ampc.SetNumbers("rho_grid", {0.2});
  fixed.sections.insert_or_assign("ampc_lqg", ampc);
  const std::string md2 = ModelErrorMarkdown(ComputeModelError(fixed));
  EXPECT_NE(md2.find("no closer to the plant than the fixed model"), std::string::npos)
      << md2;
  EXPECT_EQ(md2.find("Most of the model error is common"), std::string::npos) << md2;
}

TEST(ModelErrorTest, AModelThatCannotBeBuiltIsANoteNotAFailedStudy) {
  StudyConfig config;
  config.plant.link_masses.back() = 0.3;  // ρ ≥ 0.3 kg: the grid's 0.2 kg has no payload
  ModelErrorTable t;
  ASSERT_NO_THROW(t = ComputeModelError(config));
  ASSERT_EQ(t.notes.size(), 1u);
  EXPECT_NE(t.notes[0].find("AMPC/LQG's design model cannot be built"), std::string::npos)
      << t.notes[0];
  EXPECT_EQ(Find(t, "ampc_design", 0.3), nullptr);
  EXPECT_NE(Find(t, "mpc_design", 0.3), nullptr);
  EXPECT_NE(Find(t, "plant", 0.5), nullptr);  // the scenario's 0.2 kg payload
  EXPECT_NE(ModelErrorMarkdown(t).find("cannot be built"), std::string::npos);
}

}  // namespace model_error
}  // namespace
}  // namespace ampc
