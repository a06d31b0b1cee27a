#include "ampc/core/systems/lpv_model.h"

#include <stdexcept>

#include <gtest/gtest.h>

namespace ampc {
namespace {

LpvPoint Point(double rho, double a) {
  Eigen::MatrixXd A(1, 1), B(1, 1), C(1, 1);
  A << a;
  B << 2 * a;
  C << 1.0;
  return {rho, MakeStateSpace(A, B, C, {}, 0.01), {}, {}};
}

TEST(LpvModelTest, InterpolatesLinearlyBetweenGridPoints) {
  const LpvModel lpv("rho", {Point(0.2, 1.0), Point(0.3, 3.0), Point(0.4, 4.0)});
  EXPECT_DOUBLE_EQ(lpv.At(0.2).A(0, 0), 1.0);
  EXPECT_DOUBLE_EQ(lpv.At(0.25).A(0, 0), 2.0);
  EXPECT_DOUBLE_EQ(lpv.At(0.3).A(0, 0), 3.0);
  EXPECT_DOUBLE_EQ(lpv.At(0.35).B(0, 0), 7.0);
  EXPECT_DOUBLE_EQ(lpv.At(0.4).A(0, 0), 4.0);
  EXPECT_DOUBLE_EQ(lpv.ts(), 0.01);
  EXPECT_EQ(lpv.grid(), (std::vector<double>{0.2, 0.3, 0.4}));
}

TEST(LpvModelTest, OutsideTheGridIsAnErrorUnlessExtrapolationIsAsked) {
  const LpvModel lpv("rho", {Point(0.2, 1.0), Point(0.4, 3.0)});
  EXPECT_THROW(lpv.At(0.1), std::out_of_range);
  EXPECT_THROW(lpv.At(0.5), std::out_of_range);
  EXPECT_DOUBLE_EQ(lpv.At(0.5, Extrapolation::kClamp).A(0, 0), 3.0);
  EXPECT_DOUBLE_EQ(lpv.At(0.5, Extrapolation::kLinear).A(0, 0), 4.0);
  EXPECT_DOUBLE_EQ(lpv.At(0.1, Extrapolation::kLinear).A(0, 0), 0.0);
  try {
    lpv.At(0.45);
    FAIL();
  } catch (const std::out_of_range& e) {
    EXPECT_NE(std::string(e.what()).find("rho = 0.45 is outside the grid"),
              std::string::npos);
  }
}

TEST(LpvModelTest, RejectsBadGrids) {
  EXPECT_THROW(LpvModel("rho", {}), std::invalid_argument);
  EXPECT_THROW(LpvModel("rho", {Point(0.3, 1.0), Point(0.2, 1.0)}),
               std::invalid_argument);
  LpvPoint other = Point(0.4, 1.0);
  other.model.ts = 0.02;
  EXPECT_THROW(LpvModel("rho", {Point(0.2, 1.0), other}), std::invalid_argument);
}

}  // namespace
}  // namespace ampc
