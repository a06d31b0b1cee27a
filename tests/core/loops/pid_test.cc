#include "ampc/core/loops/pid.h"

#include <cmath>

#include <gtest/gtest.h>

namespace ampc {
namespace {

TEST(PidTest, ProportionalAndIntegralTermsFollowTheirDefinitions) {
  PidSettings s;
  s.kp = 2.0;
  s.ki = 10.0;
  s.ts = 0.1;
  PidController pid(s);
  // Constant error 1: u_k = kp + ki·ts·k (integral taken after the output).
  for (int k = 0; k < 5; ++k) EXPECT_NEAR(pid.Step(1.0, 0.0), 2.0 + 1.0 * k, 1e-12);
}

TEST(PidTest, FilteredDerivativeOfARampSettlesToKdTimesSlope) {
  PidSettings s;
  s.kd = 3.0;
  s.derivative_filter_s = 0.05;
  s.ts = 0.01;
  s.derivative_on_measurement = false;
  PidController pid(s);
  double u = 0.0;
  for (int k = 0; k < 200; ++k) u = pid.Step(0.5 * k * s.ts, 0.0);  // e slope 0.5/s
  EXPECT_NEAR(u, 1.5, 1e-9);
  // First-order lag: after one step the filtered derivative is kd·Δe/(Tf+Ts).
  PidController fresh(s);
  fresh.Step(0.0, 0.0);
  EXPECT_NEAR(fresh.Step(0.01, 0.0), 3.0 * 0.01 / 0.06, 1e-12);
}

TEST(PidTest, AntiWindupKeepsTheIntegratorBoundedInSaturation) {
  PidSettings s;
  s.kp = 1.0;
  s.ki = 5.0;
  s.output_min = -1.0;
  s.output_max = 1.0;
  s.ts = 0.01;
  PidController pid(s);
  for (int k = 0; k < 10000; ++k) EXPECT_LE(pid.Step(10.0, 0.0), 1.0);
  EXPECT_LT(pid.unsaturated_output(), 12.0);  // without anti-windup: ~5000
  // When the error reverses, the output leaves saturation at once.
  EXPECT_LT(pid.Step(-10.0, 0.0), 0.0);
}

TEST(PidTest, ClosedLoopOnAFirstOrderPlantHasNoOffset) {
  PidSettings s;
  s.kp = 2.0;
  s.ki = 4.0;
  s.ts = 0.01;
  PidController pid(s);
  double y = 0.0;
  for (int k = 0; k < 3000; ++k) {
    const double u = pid.Step(1.0, y);
    y += s.ts * (-y + u + 0.3);  // y' = -y + u + disturbance
  }
  EXPECT_NEAR(y, 1.0, 1e-6);
}

TEST(PidTest, InvalidSettingsAreRejected) {
  PidSettings s;
  s.ts = 0.0;
  EXPECT_THROW(PidController{s}, std::invalid_argument);
  s.ts = 0.01;
  s.output_min = 1.0;
  s.output_max = -1.0;
  EXPECT_THROW(PidController{s}, std::invalid_argument);
}

}  // namespace
}  // namespace ampc
