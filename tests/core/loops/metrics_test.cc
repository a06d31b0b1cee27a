#include "ampc/core/loops/metrics.h"

#include <cmath>

#include <gtest/gtest.h>

namespace ampc {
namespace {

TEST(MetricsTest, ErrorIntegralsOfAKnownSignal) {
  const std::vector<double> e = {1.0, -2.0, 0.5, 0.0};
  const ErrorMetrics m = ComputeErrorMetrics(e, 0.1);
  EXPECT_DOUBLE_EQ(m.iae, 3.5 * 0.1);
  EXPECT_DOUBLE_EQ(m.ise, 5.25 * 0.1);
  EXPECT_DOUBLE_EQ(m.mae, 3.5 / 4.0);
  EXPECT_DOUBLE_EQ(ComputeIsci({3.0, -4.0}, 0.01), 25.0 * 0.01);
  EXPECT_THROW(ComputeErrorMetrics(e, 0.0), std::invalid_argument);
}

TEST(MetricsTest, SettlingTimeOfAFirstOrderStep) {
  // y = 1 − exp(−t/τ) from the step at sample 10: 2 % band reached at t = τ ln 50.
  const double ts = 0.001;
  const double tau = 0.2;
  std::vector<double> y(5000, 0.0);
  for (std::size_t k = 10; k < y.size(); ++k) {
    y[k] = 1.0 - std::exp(-static_cast<double>(k - 10) * ts / tau);
  }
  const auto t = SettlingTime(y, ts, 10, y.size(), 0.0, 1.0);
  ASSERT_TRUE(t.has_value());
  EXPECT_NEAR(*t, tau * std::log(50.0), 2 * ts);
  // Not settled when the window ends too early.
  EXPECT_FALSE(SettlingTime(y, ts, 10, 300, 0.0, 1.0).has_value());
}

TEST(MetricsTest, RecoveryTimeAndQuantiles) {
  const std::vector<double> e = {0.0, 0.5, 0.3, 0.05, 0.2, 0.01, 0.0};
  const auto t = RecoveryTime(e, 1.0, 1, e.size(), 0.1);
  ASSERT_TRUE(t.has_value());
  EXPECT_DOUBLE_EQ(*t, 4.0);  // inside from sample 5 on
  EXPECT_DOUBLE_EQ(Quantile({3, 1, 2, 4}, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(Quantile({3, 1, 2, 4}, 1.0), 4.0);
  EXPECT_TRUE(std::isnan(Quantile({}, 0.5)));
  EXPECT_THROW(RecoveryTime(e, 1.0, 9, 10, 0.1), std::invalid_argument);
}

}  // namespace
}  // namespace ampc
