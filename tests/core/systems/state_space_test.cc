#include "ampc/core/systems/state_space.h"

#include <stdexcept>

#include <gtest/gtest.h>

namespace ampc {
namespace {

TEST(StateSpaceTest, MakeFillsZeroFeedthroughAndSizes) {
  const StateSpace sys =
      MakeStateSpace(Eigen::MatrixXd::Identity(3, 3), Eigen::MatrixXd::Ones(3, 2),
                     Eigen::MatrixXd::Ones(1, 3));
  EXPECT_EQ(sys.nx(), 3);
  EXPECT_EQ(sys.nu(), 2);
  EXPECT_EQ(sys.ny(), 1);
  EXPECT_EQ(sys.D.rows(), 1);
  EXPECT_EQ(sys.D.cols(), 2);
  EXPECT_TRUE(sys.D.isZero());
  EXPECT_FALSE(sys.IsDiscrete());
}

TEST(StateSpaceTest, RejectsInconsistentSizesWithBothSizesInMessage) {
  try {
    MakeStateSpace(Eigen::MatrixXd::Identity(3, 3), Eigen::MatrixXd::Ones(2, 1),
                   Eigen::MatrixXd::Ones(1, 3));
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("B is 2×1, expected 3×1"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(MakeStateSpace(Eigen::MatrixXd::Ones(2, 3), Eigen::MatrixXd::Ones(2, 1),
                              Eigen::MatrixXd::Ones(1, 2)),
               std::invalid_argument);
  EXPECT_THROW(
      MakeStateSpace(Eigen::MatrixXd::Identity(2, 2), Eigen::MatrixXd::Ones(2, 1),
                     Eigen::MatrixXd::Ones(1, 2), Eigen::MatrixXd::Ones(2, 1)),
      std::invalid_argument);
  EXPECT_THROW(
      MakeStateSpace(Eigen::MatrixXd::Identity(2, 2), Eigen::MatrixXd::Ones(2, 1),
                     Eigen::MatrixXd::Ones(1, 2), {}, -0.1),
      std::invalid_argument);
}

TEST(StateSpaceTest, RejectsNonFiniteEntries) {
  Eigen::MatrixXd a = Eigen::MatrixXd::Identity(2, 2);
  a(0, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(
      MakeStateSpace(a, Eigen::MatrixXd::Ones(2, 1), Eigen::MatrixXd::Ones(1, 2)),
      std::invalid_argument);
}

}  // namespace
}  // namespace ampc
