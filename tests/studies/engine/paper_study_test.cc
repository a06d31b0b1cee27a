#include "ampc/studies/engine/study_engine.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "ampc/studies/controllers/cascade_design.h"
#include "ampc/studies/engine/closed_loop.h"
#include "ampc/studies/engine/study_config.h"
#include "ampc/studies/engine/study_output.h"
#include "support/read_text.h"

namespace ampc {
namespace {

const std::vector<std::string> kAll = {"pid_pid", "lqg_lqg", "fbl_lqg", "ampc_lqg",
                                       "mpc_lqg"};

// The must-show of the study: no fall, every position step tracked and settled (2 %),
// and a recovery after the payload step.
void ExpectBalancesAndTracks(const std::string& name, const Scenario& scenario) {
  SCOPED_TRACE(name + " on " + scenario.plant);
  const ClosedLoopResult r =
      RunController(DefaultSettings(name), scenario, PlantParameters{});
  const RunMetrics& m = r.metrics;
  EXPECT_FALSE(m.fell) << "fell at " << m.fell_at.value_or(-1.0);
  EXPECT_EQ(m.samples, scenario.samples());
  EXPECT_LT(m.peak_theta, 0.35);
  for (std::size_t i = 0; i < m.settling_s.size(); ++i) {
    EXPECT_TRUE(m.settling_s[i].has_value()) << "position step " << i << " not settled";
  }
  EXPECT_TRUE(m.payload_recovery_s.has_value());
  // Tracking at the end of the run: back at the reference.
  const ClosedLoopRow& last = r.rows.back();
  EXPECT_NEAR(last.x(), last.x_ref, 0.02);
}

TEST(PaperStudyTest, EveryCascadeBalancesTheFullPlantThroughThePaperScenario) {
  for (const std::string& name : kAll) ExpectBalancesAndTracks(name, PaperScenario());
}

TEST(PaperStudyTest, EveryCascadeBalancesTheRigidPlant) {
  Scenario s = PaperScenario();
  s.plant = "rigid";
  for (const std::string& name : kAll) ExpectBalancesAndTracks(name, s);
}

TEST(PaperStudyTest, EveryCascadeHandlesAnotherScenario) {
  // Backwards first, a longer trip, a heavier payload picked up and put down again before
  // the last step (each settling window ends at the next event), another noise seed.
  Scenario s;
  s.duration = 150.0;
  s.reference.points = {{0, 0}, {5, -0.5}, {45, 1.5}, {100, 0}};
  s.payload.points = {{0, 0}, {80, 0.15}, {90, 0.05}};  // after the 1.5 m trip settles
  s.noise.seed = 42;
  s.initial_deg = {-5.0, 10.0, 10.0, 10.0};
  for (const std::string& name : kAll) ExpectBalancesAndTracks(name, s);
}

// The torque sequence of ampc_lqg on the first 30 s of the paper scenario.
std::vector<double> AmpcTorques(const std::string& backend,
                                const std::string& formulation) {
  StudyConfig config;
  config.scenario.duration = 30.0;
  config.scenario.reference.points = {{0, 0}, {10, 1}};
  ControllerSettings ampc = DefaultSettings("ampc_lqg");
  ampc.SetText("backend", backend);
  ampc.SetText("formulation", formulation);
  const ClosedLoopResult r = RunController(ampc, config.scenario, config.plant);
  std::vector<double> u;
  for (const ClosedLoopRow& row : r.rows) u.push_back(row.u);
  return u;
}

double MaxDifference(const std::vector<double>& a, const std::vector<double>& b) {
  EXPECT_EQ(a.size(), b.size());
  double d = 0.0;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
    d = std::max(d, std::abs(a[i] - b[i]));
  }
  return d;
}

TEST(PaperStudyTest, AmpcMovesAgreeAcrossFormulationsAndBackends) {
  const std::vector<double> reference = AmpcTorques("active_set", "condensed");
  EXPECT_LE(MaxDifference(reference, AmpcTorques("active_set", "sparse")), 1e-6);
  EXPECT_LE(MaxDifference(reference, AmpcTorques("admm", "condensed")), 1e-6);
}

using ampc::testing::ReadText;

TEST(PaperStudyTest, SameSeedGivesByteIdenticalMetrics) {
  StudyConfig config;
  config.scenario.duration = 20.0;
  config.scenario.payload.points = {{0, 0}, {12, 0.2}};
  config.controllers = {"lqg_lqg", "ampc_lqg"};
  const auto dir = std::filesystem::temp_directory_path() / "ampc_paper_study_test";
  std::filesystem::remove_all(dir);
  StudyOutputOptions options;
  options.figures = false;
  options.out_dir = dir / "a";
  std::filesystem::create_directories(dir);
  WriteStudyOutputs(config, RunStudy(config), options);
  options.out_dir = dir / "b";  // the controllers in parallel: the same bytes
  WriteStudyOutputs(config, RunStudy(config, {}, 2), options);
  const std::string a = ReadText(dir / "a" / "metrics.json");
  EXPECT_GT(a.size(), 100u);
  EXPECT_EQ(a, ReadText(dir / "b" / "metrics.json"));
  EXPECT_TRUE(std::filesystem::exists(dir / "a" / "traces" / "ampc_lqg.csv"));
  EXPECT_TRUE(std::filesystem::exists(dir / "a" / "report.md"));
  // Another seed gives other numbers.
  config.scenario.noise.seed = 2;
  options.out_dir = dir / "c";
  WriteStudyOutputs(config, RunStudy(config), options);
  EXPECT_NE(a, ReadText(dir / "c" / "metrics.json"));
  std::filesystem::remove_all(dir);
}

// ρ leaves the LPV grid [0.2, 0.3] when the 0.2 kg payload is picked up (ρ = 0.4 kg).
TEST(PaperStudyTest, ScheduleOutsideTheGridIsAnErrorUnlessClampingIsAsked) {
  Scenario s = PaperScenario();
  s.duration = 4.0;
  s.reference.points = {{0, 0}};
  s.payload.points = {{0, 0}, {2, 0.2}};
  ControllerSettings ampc = DefaultSettings("ampc_lqg");
  ampc.SetNumbers("rho_grid", {0.2, 0.3});
  EXPECT_EQ(ampc.Text("outside_grid"), "error");
  try {
    RunController(ampc, s, PlantParameters{});
    FAIL() << "expected the run to stop at the payload step";
  } catch (const std::out_of_range& e) {
    EXPECT_NE(std::string(e.what()).find("outside the grid"), std::string::npos);
  }
  ampc.SetText("outside_grid", "clamp");
  const ClosedLoopResult r = RunController(ampc, s, PlantParameters{});
  EXPECT_FALSE(r.metrics.fell);
  EXPECT_EQ(r.metrics.rho_clamped_samples, 200u);  // every sample from t = 2 s on
  EXPECT_FALSE(r.rows[199].controller.rho_clamped);
  EXPECT_TRUE(r.rows[200].controller.rho_clamped);
  // The fixed-model MPC is not scheduled: nothing to clamp.
  EXPECT_EQ(RunController(DefaultSettings("mpc_lqg"), s, PlantParameters{})
                .metrics.rho_clamped_samples,
            0u);
}

TEST(PaperStudyTest, MpcPredictionModelHasThePaperShape) {
  const LpvModel lpv = MakeMpcPredictionModel(PlantParameters{}, {0.2, 0.3, 0.4});
  EXPECT_EQ(lpv.nx(), 4);
  EXPECT_EQ(lpv.nu(), 2);
  EXPECT_EQ(lpv.ny(), 1);
  EXPECT_EQ(lpv.grid(), (std::vector<double>{0.2, 0.3, 0.4}));
  const StateSpace m = lpv.At(0.3);
  // Output θ_cog is the second state of (x, θ, ẋ, θ̇).
  EXPECT_DOUBLE_EQ(m.C(0, 1), 1.0);
  EXPECT_EQ(m.B.col(0), m.B.col(1));
}

}  // namespace
}  // namespace ampc
