#include "ampc/models/cog.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "support/model_test_util.h"

#include "ampc/core/systems/linearize.h"

namespace ampc {
namespace {

// The spec's initial state θ₀ = −10°, θ₁₋₃ = 10° (docs/plant.md).
const std::vector<double> kInitial{-10 * kDeg, 10 * kDeg, 10 * kDeg, 10 * kDeg};

// Reference figures: docs/plant.md, "The centre of gravity (paper eq. 2)", printed to
// five significant decimals; the tolerance 1e-5 is their rounding.
TEST(CogTest, SpecFiguresWithoutPayload) {
  const PlantParameters p;
  const CenterOfGravity<double> c = ComputeCenterOfGravity(p, kInitial);
  EXPECT_NEAR(c.mass, 2.8, 1e-12);
  EXPECT_NEAR(c.length, 0.24431, 1e-5);
  EXPECT_NEAR(c.angle, -4.5178 * kDeg, 1e-5);
  EXPECT_NEAR(c.inertia, 0.09980, 1e-5);
  EXPECT_NEAR(c.mass * c.length * c.length, 0.16713, 1e-5);
  // Equivalent pendulum length (I_cog + m l²)/(m l) = 0.390 m.
  EXPECT_NEAR((c.inertia + c.mass * c.length * c.length) / (c.mass * c.length), 0.390,
              5e-4);
}

TEST(CogTest, SpecFiguresWithPayload) {
  PlantParameters p;
  p.payload = 0.2;
  const CenterOfGravity<double> c = ComputeCenterOfGravity(p, kInitial);
  EXPECT_NEAR(c.mass, 3.0, 1e-12);
  EXPECT_NEAR(c.length, 0.27363, 1e-5);
  EXPECT_NEAR(c.angle, -3.2853 * kDeg, 1e-5);
  EXPECT_NEAR(c.inertia, 0.13718, 1e-5);
  EXPECT_NEAR(c.mass * c.length * c.length, 0.22462, 1e-5);
}

TEST(CogTest, StraightUpChainHasAnalyticCentre) {
  // All links vertical: z_cog = Σ m_i (Σ_{k<i} l_k + l_i/2) / m, x_cog = 0.
  PlantParameters p;
  const CenterOfGravity<double> c =
      ComputeCenterOfGravity(p, std::vector<double>(4, 0.0));
  const double z = (1.5 * 0.1 + 0.7 * 0.3 + 0.4 * 0.5 + 0.2 * 0.65) / 2.8;
  EXPECT_NEAR(c.z, z, 1e-15);
  EXPECT_NEAR(c.x, 0.0, 1e-15);
  EXPECT_NEAR(c.angle, 0.0, 1e-15);
}

TEST(CogTest, RotatingLinkZeroRotatesTheCentre) {
  PlantParameters p;
  p.payload = 0.1;
  std::vector<double> a = kInitial;
  const double base = ComputeCenterOfGravity(p, a).angle;
  a[0] += 0.3;
  EXPECT_NEAR(ComputeCenterOfGravity(p, a).angle, base + 0.3, 1e-14);
  // The locked body's offset β: θ_cog = θ₀ + β.
  EXPECT_NEAR(LockedArmCenterOfGravity(p).angle, base + 10 * kDeg, 1e-14);
}

TEST(CogTest, AutoDiffGradientMatchesFiniteDifferences) {
  PlantParameters p;
  const auto f = [&p](const auto& th, const auto&) {
    using T = typename std::decay_t<decltype(th)>::Scalar;
    const CenterOfGravity<T> c = ComputeCenterOfGravity(p, th);
    Eigen::Matrix<T, Eigen::Dynamic, 1> y(3);
    y << c.angle, c.length, c.inertia;
    return y;
  };
  const Eigen::VectorXd th = Eigen::Map<const Eigen::VectorXd>(kInitial.data(), 4);
  const Eigen::VectorXd none(0);
  EXPECT_LT(MaxJacobianDifference(Linearize(f, th, none),
                                  LinearizeFiniteDifference(f, th, none)),
            1e-8);
}

TEST(CogTest, WrongNumberOfAnglesThrows) {
  EXPECT_THROW(ComputeCenterOfGravity(PlantParameters{}, std::vector<double>(3, 0.0)),
               std::invalid_argument);
}

}  // namespace
}  // namespace ampc
