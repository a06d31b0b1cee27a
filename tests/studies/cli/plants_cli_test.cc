// `ampc plants`: the table as text and as JSON, and an unknown name.

#include <string>

#include <gtest/gtest.h>

#include "support/run_ampc.h"

namespace {

using ampc::testing::RunAmpcExe;

TEST(PlantsCliTest, ListsEveryRowWithItsSignalsAndParameters) {
  std::string out;
  ASSERT_EQ(RunAmpcExe("plants", &out), 0) << out;
  // The rows in table order.
  const std::size_t robot = out.find("robot: ");
  const std::size_t cart = out.find("\ncart_pole: ");
  const std::size_t quad = out.find("\nplanar_quadrotor: ");
  const std::size_t tank = out.find("\nquadruple_tank: ");
  ASSERT_NE(robot, std::string::npos) << out;
  ASSERT_NE(tank, std::string::npos) << out;
  EXPECT_LT(robot, cart);
  EXPECT_LT(cart, quad);
  EXPECT_LT(quad, tank);
  // Each fidelity's states where they differ, inputs with limits, outputs, parameters.
  EXPECT_NE(out.find("  fidelities: full, rigid, pendulum (default full)"),
            std::string::npos);
  EXPECT_NE(out.find("  states (pendulum): x [m], theta_cog [rad], x_dot [m/s], "
                     "theta_cog_dot [rad/s]"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("  inputs: tau_w [N*m] in [-15, 15]"), std::string::npos);
  EXPECT_NE(out.find("  outputs: x [m], theta_cog [rad]"), std::string::npos);
  EXPECT_NE(out.find("    payload = 0 kg  m_p: point mass at the gripper; >= 0; steps"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("  states: x [m], theta [rad], x_dot [m/s], theta_dot [rad/s]"),
            std::string::npos);
  EXPECT_NE(out.find("  inputs: u1 [N] in [0, 6], u2 [N] in [0, 6]"), std::string::npos);
  EXPECT_NE(out.find("    mass_pole = 0.1 kg"), std::string::npos);
  // A default that differs by fidelity shows both.
  EXPECT_NE(out.find("    gamma1 = 0.7 (nonminimum_phase: 0.43)"), std::string::npos)
      << out;
}

TEST(PlantsCliTest, OneRowAsJsonAndAnUnknownName) {
  std::string out;
  ASSERT_EQ(RunAmpcExe("plants quadruple_tank --json", &out), 0) << out;
  EXPECT_EQ(out.rfind("[{\"name\": \"quadruple_tank\"", 0), 0u) << out;
  EXPECT_EQ(out.find("cart_pole"), std::string::npos);
  EXPECT_NE(out.find("{\"fidelity\": \"nonminimum_phase\""), std::string::npos);
  EXPECT_NE(out.find("\"input_limits\": [[0, 10], [0, 10]]"), std::string::npos) << out;
  EXPECT_NE(out.find("{\"name\": \"gamma2\", \"default\": 0.34, \"unit\": \"\""),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("\"steps\": true"), std::string::npos);
  ASSERT_EQ(RunAmpcExe("plants cartpole", &out), 2);
  EXPECT_EQ(out,
            "ampc: plants: unknown plant 'cartpole' (did you mean 'cart_pole'?) (known: "
            "robot, cart_pole, planar_quadrotor, quadruple_tank)\n");
}

}  // namespace
