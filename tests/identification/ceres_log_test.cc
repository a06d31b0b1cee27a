// Ceres' glog lines stay off standard error: a fit that makes Ceres fail (one output
// sample of 1e308: "Linear solver failure", "Terminating: ...") prints nothing; the
// failure is in the result (or the exception) instead.

#include <cmath>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "ampc/identification/fit_local_model.h"

namespace ampc {
namespace {

TEST(CeresLog, AFailingFitPrintsNothingOnStderr) {
  const int n = 400;
  Eigen::MatrixXd u(n, 1), y(n, 1);
  for (int k = 0; k < n; ++k) {
    u(k, 0) = std::sin(0.7 * 0.01 * k) + 0.3 * std::sin(3.1 * 0.01 * k);
    y(k, 0) = 0.01 * std::sin(0.5 * 0.01 * k + 1.0);
  }
  y(200, 0) = 1e308;
  testing::internal::CaptureStderr();
  try {
    const LocalModelFit fit = FitLocalModel({{u, y}}, 0.01);
    EXPECT_FALSE(fit.outputs.empty());
  } catch (const std::exception&) {
    // A refusal is as good an answer; only the library's text on stderr is not.
  }
  const std::string printed = testing::internal::GetCapturedStderr();
  EXPECT_EQ(printed, "");
}

}  // namespace
}  // namespace ampc
