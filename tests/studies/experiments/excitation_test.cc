#include "ampc/studies/experiments/excitation.h"

#include <cmath>
#include <complex>
#include <filesystem>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "ampc/identification/log_data.h"
#include "ampc/identification/lpv_identification.h"
#include "support/run_ampc.h"

namespace ampc {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Fraction of the signal's energy (mean removed) at DFT bins within [lo, hi] Hz.
double EnergyInBand(const Eigen::VectorXd& u, double ts, double lo, double hi) {
  const Eigen::Index n = u.size();
  const Eigen::VectorXd v = u.array() - u.mean();
  double in = 0.0, all = 0.0;
  for (Eigen::Index b = 1; b < n / 2; ++b) {
    std::complex<double> c = 0.0;
    for (Eigen::Index k = 0; k < n; ++k)
      c += v(k) * std::polar(1.0, -2.0 * kPi * b * k / static_cast<double>(n));
    const double e = std::norm(c), f = b / (n * ts);
    all += e;
    if (f >= lo * 0.99 && f <= hi * 1.01) in += e;
  }
  return in / all;
}

TEST(ExcitationTest, PrbsIsABalancedBinarySequenceSetByItsSeed) {
  ExcitationSettings s;
  s.kind = ExcitationKind::kPrbs;
  s.amplitude = 2.0;
  s.f_low = 0.1;
  s.f_high = 4.0;
  const Eigen::VectorXd u = ExcitationSignal(s, 6000, 0.01);
  for (Eigen::Index k = 0; k < u.size(); ++k) ASSERT_EQ(std::abs(u(k)), 2.0);
  EXPECT_LT(std::abs(u.mean()), 0.1);
  // Held for the clock period round(1 / (2.5 · 4 Hz · 0.01 s)) = 10 samples.
  for (Eigen::Index k = 0; k < u.size(); ++k) ASSERT_EQ(u(k), u(k - k % 10));
  EXPECT_EQ(ExcitationSignal(s, 6000, 0.01), u);
  s.seed = 2;
  EXPECT_NE(ExcitationSignal(s, 6000, 0.01), u);
}

TEST(ExcitationTest, MultisinePeaksAtItsAmplitudeWithItsEnergyInTheBand) {
  ExcitationSettings s;
  s.kind = ExcitationKind::kMultisine;
  s.amplitude = 0.5;
  s.f_low = 0.2;
  s.f_high = 3.0;
  const Eigen::VectorXd u = ExcitationSignal(s, 2000, 0.01);
  EXPECT_NEAR(u.cwiseAbs().maxCoeff(), 0.5, 1e-12);
  EXPECT_GT(EnergyInBand(u, 0.01, 0.2, 3.0), 0.999);
}

TEST(ExcitationTest, BadSettingsNameTheField) {
  ExcitationSettings s;
  s.kind = ExcitationKind::kPrbs;
  s.f_high = 60.0;  // above Nyquist at 10 ms
  EXPECT_THROW(ExcitationSignal(s, 100, 0.01), std::invalid_argument);
  s.f_high = 5.0;
  s.amplitude = 0.0;
  EXPECT_THROW(ExcitationSignal(s, 100, 0.01), std::invalid_argument);
  EXPECT_THROW(ParseExcitationKind("chirp"), std::invalid_argument);
  EXPECT_THROW(PayloadSteps({0.1, -0.1}, 10.0), std::invalid_argument);
  const HeldSchedule p = PayloadSteps({0.0, 0.1, 0.2}, 30.0);
  EXPECT_EQ(p.At(9.99), 0.0);
  EXPECT_EQ(p.At(10.0), 0.1);
  EXPECT_EQ(p.At(29.0), 0.2);
}

// `ampc simulate` with an excitation: a closed-loop trace that is a valid log with the
// payload stepped through its values.
TEST(ExcitationCliTest, ExcitedClosedLoopTraceIsAValidLog) {
  const std::string dir = ::testing::TempDir();
  const std::string excited = dir + "/excited.csv", plain = dir + "/plain.csv";
  std::string log;
  ASSERT_EQ(ampc::testing::RunAmpcExe(
                "simulate --plant rigid --controller lqg_lqg --duration 15 "
                "--payload-steps 0,0.1,0.2 --excitation prbs --excite both "
                "--amplitude 1 --reference-amplitude 0.05 --band 0.1,4 --seed 3 --quiet "
                "--out " +
                    excited,
                &log),
            0)
      << log;
  ASSERT_EQ(ampc::testing::RunAmpcExe("simulate --plant rigid --controller lqg_lqg "
                                      "--duration 15 --payload-steps 0,0.1,0.2 --quiet "
                                      "--out " +
                                          plain,
                                      &log),
            0)
      << log;
  LogColumns c;
  c.outputs = {"x_meas", "theta_meas"};
  const LogData e = ReadLogCsv(excited, c), p = ReadLogCsv(plain, c);
  ASSERT_EQ(e.samples(), 1500);  // one row per control sample
  const std::vector<ScheduleSegment> seg = SplitBySchedule(e.rho, 1e-9);
  ASSERT_EQ(seg.size(), 3u);
  EXPECT_NEAR(seg[1].rho, 0.3, 1e-12);
  EXPECT_NEAR(seg[0].samples(), 500, 1);
  // The excitation moves the torque well beyond the unexcited loop's.
  EXPECT_GT((e.u - p.u).cwiseAbs().maxCoeff(), 0.5);
  EXPECT_EQ(ampc::testing::RunAmpcExe(
                "simulate --plant rigid --excitation prbs --out " + excited, &log),
            2)
      << log;
  EXPECT_NE(log.find("--excitation"), std::string::npos) << log;
}

}  // namespace
}  // namespace ampc
