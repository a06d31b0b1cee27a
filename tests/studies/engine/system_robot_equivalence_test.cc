// The robot's scenario as an instance of the scenario for any plant: a cascade run by the
// loop for any plant on the robot's row gives the run of the robot's own closed loop (the
// one `ampc study paper` uses) — the same torques and positions at every sample, on the
// rigid fidelity with noise-free sensors (the two loops draw their noise differently).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "ampc/common/number_text.h"
#include "ampc/studies/controllers/registry.h"
#include "ampc/studies/engine/closed_loop.h"
#include "ampc/studies/engine/study_engine.h"
#include "ampc/studies/engine/system_study.h"

namespace ampc {
namespace {

class RobotRowEquivalenceTest : public ::testing::TestWithParam<std::string> {};

TEST_P(RobotRowEquivalenceTest, TheCascadeOnTheRobotRowRunsAsOnTheRobotsLoop) {
  const std::string name = GetParam();
  // The robot's loop: rigid plant, noise-free sensors, a position step and a payload
  // step.
  Scenario robot = PaperScenario();
  robot.plant = "rigid";
  robot.duration = 30.0;
  robot.reference.points = {{0, 0}, {5, 0.5}};
  robot.payload.points = {{0, 0}, {15, 0.2}};
  robot.noise.sigma_x = 0.0;
  robot.noise.sigma_theta = 0.0;
  const ClosedLoopResult direct =
      RunController(DefaultSettings(name), robot, PlantParameters{});

  // The same scenario written for any plant: the robot row at the same fidelity, the
  // initial lean θ₀ and the same steps.
  const double theta0 = robot.initial_deg.front() * std::numbers::pi / 180.0;
  const SystemStudyConfig config = ParseSystemStudyConfig(
      "plant: {model: robot, fidelity: rigid}\n"
      "controllers: [" +
          name +
          "]\n"
          "scenario:\n"
          "  duration: 30\n"
          "  ts: 0.01\n"
          "  references: {x: [[0, 0], [5, 0.5]]}\n"
          "  events: [[15, payload, 0.2]]\n"
          "  initial: {theta0: " +
          NumberText(theta0) + "}\n",
      "equivalence.yaml");
  const SystemStudyResult generic = RunSystemStudy(config);
  const SystemRunResult& run = generic.results.front().runs.front();

  ASSERT_FALSE(direct.metrics.fell);
  ASSERT_FALSE(run.metrics.failed) << run.metrics.failure;
  ASSERT_EQ(run.rows.size(), direct.rows.size());
  double du = 0.0, dx = 0.0;
  for (std::size_t k = 0; k < run.rows.size(); ++k) {
    du = std::max(du, std::abs(run.rows[k].u(0) - direct.rows[k].u));
    dx = std::max(dx, std::abs(run.rows[k].y(0) - direct.rows[k].x()));
  }
  // Bit for bit on this machine (the same RK4 steps, the same cascade); a margin of
  // rounding for another compiler.
  EXPECT_LT(du, 1e-9) << "largest torque difference, N·m";
  EXPECT_LT(dx, 1e-9) << "largest position difference, m";
}

INSTANTIATE_TEST_SUITE_P(Cascades, RobotRowEquivalenceTest,
                         ::testing::Values("pid_pid", "lqg_lqg", "ampc_lqg"));

}  // namespace
}  // namespace ampc
