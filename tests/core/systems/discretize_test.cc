#include "ampc/core/systems/discretize.h"

#include <cmath>

#include <gtest/gtest.h>

namespace ampc {
namespace {

TEST(DiscretizeZohTest, DoubleIntegratorHasTheClosedForm) {
  Eigen::MatrixXd a(2, 2), b(2, 1), c(1, 2);
  a << 0, 1, 0, 0;
  b << 0, 1;
  c << 1, 0;
  const double ts = 0.1;
  const StateSpace d = DiscretizeZoh(MakeStateSpace(a, b, c), ts);
  Eigen::MatrixXd ad(2, 2), bd(2, 1);
  ad << 1, ts, 0, 1;
  bd << ts * ts / 2, ts;
  EXPECT_LT((d.A - ad).norm(), 1e-15);
  EXPECT_LT((d.B - bd).norm(), 1e-15);
  EXPECT_EQ(d.ts, ts);
  EXPECT_EQ(d.C, c);
}

TEST(DiscretizeZohTest, ScalarLagMatchesExponential) {
  Eigen::MatrixXd a(1, 1), b(1, 1), c(1, 1);
  a << -2.0;
  b << 3.0;
  c << 1.0;
  const StateSpace d = DiscretizeZoh(MakeStateSpace(a, b, c), 0.05);
  EXPECT_NEAR(d.A(0, 0), std::exp(-0.1), 1e-15);
  EXPECT_NEAR(d.B(0, 0), 3.0 / 2.0 * (1.0 - std::exp(-0.1)), 1e-15);
}

TEST(DiscretizeZohTest, RejectsDiscreteModelsAndBadSampleTimes) {
  const StateSpace c =
      MakeStateSpace(Eigen::MatrixXd::Zero(1, 1), Eigen::MatrixXd::Ones(1, 1),
                     Eigen::MatrixXd::Ones(1, 1));
  EXPECT_THROW(DiscretizeZoh(c, 0.0), std::invalid_argument);
  EXPECT_THROW(DiscretizeZoh(DiscretizeZoh(c, 0.1), 0.1), std::invalid_argument);
}

}  // namespace
}  // namespace ampc
