// The corrected metrics and the claim rules: ties are ties, a fall is not comparable,
// nothing is decided by name.

#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "ampc/studies/engine/closed_loop.h"
#include "ampc/studies/report/report.h"

namespace ampc {
namespace {

// A run of 10 s at Ts = 0.1 s: x steps to 1 m at t = 3 s (reference step at 2 s), is
// pushed 5 cm off by the payload change at 5 s for 1 s, back at 6 s; θ_cog starts at the
// initial tilt 0.2 rad for 1 s, then 0.01 rad.
std::vector<ClosedLoopRow> SyntheticRows() {
  std::vector<ClosedLoopRow> rows;
  for (int k = 0; k < 100; ++k) {
    ClosedLoopRow r;
    r.t = 0.1 * k;
    r.q = Eigen::VectorXd::Zero(5);
    r.qd = Eigen::VectorXd::Zero(5);
    r.x_ref = k >= 20 ? 1.0 : 0.0;
    r.q(0) = k >= 30 ? (k >= 50 && k < 60 ? 1.05 : 1.0) : 0.0;
    r.theta_cog = k < 10 ? 0.2 : 0.01;
    rows.push_back(r);
  }
  return rows;
}

Scenario SyntheticScenario() {
  Scenario s;
  s.duration = 10.0;
  s.ts = 0.1;
  s.reference.points = {{0, 0}, {2, 1}};
  s.payload.points = {{0, 0}, {5, 0.2}, {8, 0.0}};
  return s;
}

TEST(RunMetricsTest, PayloadChangesAreEachScoredOverTheirWindow) {
  const RunMetrics m = ComputeRunMetrics(SyntheticRows(), SyntheticScenario(), false, {});
  ASSERT_EQ(m.payload.size(), 2u);
  // The first window is cut at the next payload change (8 s), not 20 s long.
  EXPECT_DOUBLE_EQ(m.payload[0].t, 5.0);
  EXPECT_NEAR(m.payload[0].window_s, 3.0, 1e-12);
  EXPECT_NEAR(m.payload[0].peak_excursion_x, 0.05, 1e-12);
  EXPECT_NEAR(m.payload[0].iae_x, 10 * 0.1 * 0.05, 1e-12);
  EXPECT_NEAR(m.payload[0].recovery_s.value_or(-1), 1.0, 1e-12);  // secondary figure
  // The second change is scored too (it runs to the end: 2 s), with no excursion.
  EXPECT_NEAR(m.payload[1].window_s, 2.0, 1e-12);
  EXPECT_DOUBLE_EQ(m.payload[1].peak_excursion_x, 0.0);
  EXPECT_NEAR(m.payload_iae_x, m.payload[0].iae_x + m.payload[1].iae_x, 1e-15);
  EXPECT_NEAR(m.payload_peak_x, 0.05, 1e-12);
}

TEST(RunMetricsTest, SettlingWindowEndsAtTheNextEventOfAnyKind) {
  // Settled at 3 s, 1 s after the step at 2 s: inside its window [2 s, 5 s).
  RunMetrics m = ComputeRunMetrics(SyntheticRows(), SyntheticScenario(), false, {});
  ASSERT_EQ(m.settling_s.size(), 1u);
  EXPECT_NEAR(m.settling_s[0].value_or(-1), 1.0, 1e-12);
  // A payload change at 2.5 s ends the window before x settles: not settled, rather than
  // a settling time that runs on through the payload response.
  Scenario s = SyntheticScenario();
  s.payload.points = {{0, 0}, {2.5, 0.2}};
  m = ComputeRunMetrics(SyntheticRows(), s, false, {});
  EXPECT_FALSE(m.settling_s[0].has_value());
}

TEST(RunMetricsTest, PeakAfterTheStartLeavesOutTheInitialTilt) {
  const RunMetrics m = ComputeRunMetrics(SyntheticRows(), SyntheticScenario(), false, {});
  EXPECT_DOUBLE_EQ(m.peak_theta, 0.2);
  EXPECT_DOUBLE_EQ(m.peak_theta_after_start, 0.01);
}

// Samples with the given payload IAE_x, position IAE_x and ISCI per controller.
ControllerSamples Sample(const std::string& name, std::vector<double> payload_iae,
                         double iae_x = 1.0, double isci = 1.0, bool fell = false) {
  ControllerSamples s{name, {}};
  for (double p : payload_iae) {
    RunMetrics m;
    m.payload_iae_x = p;
    m.iae_x = iae_x;
    m.ise_x = iae_x;
    m.isci = isci;
    m.fell = fell;
    if (fell) m.fell_at = 1.0;
    s.runs.push_back(m);
  }
  return s;
}

const ClaimCheck& Find(const std::vector<ClaimCheck>& checks, const std::string& start) {
  for (const ClaimCheck& c : checks) {
    if (c.claim.rfind(start, 0) == 0) return c;
  }
  static const ClaimCheck none;
  ADD_FAILURE() << "no claim starting with " << start;
  return none;
}

TEST(ClaimsTest, EveryoneRecoveringAtOnceIsATieNotAWinForTheFirstName) {
  // Equal payload responses (e.g. all inside the bands from the first sample on).
  std::vector<ControllerSamples> all;
  for (const char* n : {"pid_pid", "lqg_lqg", "fbl_lqg", "ampc_lqg", "mpc_lqg"}) {
    all.push_back(Sample(n, {0.0}));
  }
  const std::vector<ClaimCheck> checks = CheckPaperClaims(all);
  EXPECT_EQ(Find(checks, "AMPC/LQG responds").verdict, Verdict::kTie);
  EXPECT_EQ(Find(checks, "adaptation pays").verdict, Verdict::kTie);
  EXPECT_EQ(Find(checks, "position IAE").verdict, Verdict::kTie);
  EXPECT_EQ(Find(checks, "PID/PID needs").verdict, Verdict::kTie);
}

TEST(ClaimsTest, ControllersThatFellAreNotComparable) {
  std::vector<ControllerSamples> all;
  for (const char* n : {"pid_pid", "lqg_lqg", "fbl_lqg", "ampc_lqg", "mpc_lqg"}) {
    all.push_back(Sample(n, {0.5}, 2.0, 3.0, /*fell=*/true));  // all fell, equal ISCI
  }
  for (const ClaimCheck& c : CheckPaperClaims(all)) {
    EXPECT_EQ(c.verdict, Verdict::kNotComparable) << c.claim;
  }
  // One fall is enough for the claims that concern that controller.
  all = {Sample("pid_pid", {0.5}, 4.0, 9.0), Sample("lqg_lqg", {0.4}, 2.0),
         Sample("fbl_lqg", {0.3}, 3.0), Sample("ampc_lqg", {0.1}, 1.0),
         Sample("mpc_lqg", {0.2}, 1.0, 1.0, true)};
  const std::vector<ClaimCheck> checks = CheckPaperClaims(all);
  EXPECT_EQ(Find(checks, "position IAE").verdict, Verdict::kHolds);
  EXPECT_EQ(Find(checks, "adaptation pays").verdict, Verdict::kNotComparable);
  EXPECT_EQ(Find(checks, "AMPC/LQG responds").verdict, Verdict::kNotComparable);
}

TEST(ClaimsTest, AmpcTyingTheFixedModelMpcIsATie) {
  std::vector<ControllerSamples> all = {
      Sample("pid_pid", {0.5, 0.6, 0.55}), Sample("lqg_lqg", {0.4, 0.45, 0.42}),
      Sample("fbl_lqg", {0.3, 0.31, 0.33}), Sample("ampc_lqg", {0.100, 0.120, 0.110}),
      Sample("mpc_lqg", {0.101, 0.119, 0.111})};  // paired differences straddle 0
  std::vector<ClaimCheck> checks = CheckPaperClaims(all);
  EXPECT_EQ(Find(checks, "adaptation pays").verdict, Verdict::kTie);
  EXPECT_EQ(Find(checks, "AMPC/LQG responds").verdict, Verdict::kTie);
  // Clearly below on every seed: holds; clearly above: fails.
  all[4] = Sample("mpc_lqg", {0.2, 0.22, 0.21});
  checks = CheckPaperClaims(all);
  EXPECT_EQ(Find(checks, "adaptation pays").verdict, Verdict::kHolds);
  EXPECT_EQ(Find(checks, "AMPC/LQG responds").verdict, Verdict::kHolds);
  all[4] = Sample("mpc_lqg", {0.05, 0.06, 0.07});
  EXPECT_EQ(Find(CheckPaperClaims(all), "adaptation pays").verdict, Verdict::kFails);
}

TEST(ClaimsTest, SingleRunsTieWithinTheTolerance) {
  std::vector<ControllerSamples> all = {
      Sample("pid_pid", {0.5}), Sample("lqg_lqg", {0.4}), Sample("fbl_lqg", {0.3}),
      Sample("ampc_lqg", {0.1}), Sample("mpc_lqg", {0.1 * (1 + 0.5 * kTieTolerance)})};
  EXPECT_EQ(Find(CheckPaperClaims(all), "adaptation pays").verdict, Verdict::kTie);
  all[4] = Sample("mpc_lqg", {0.1 * (1 + 2 * kTieTolerance)});
  EXPECT_EQ(Find(CheckPaperClaims(all), "adaptation pays").verdict, Verdict::kHolds);
}

TEST(ClaimsTest, AClaimWithoutItsControllersIsNotComparable) {
  const std::vector<ControllerSamples> all = {Sample("pid_pid", {0.5}),
                                              Sample("ampc_lqg", {0.1})};
  for (const ClaimCheck& c : CheckPaperClaims(all)) {
    EXPECT_EQ(c.verdict, Verdict::kNotComparable) << c.claim;
  }
}

TEST(StatsTest, MeanStdAndStudentInterval) {
  const SampleStats s = ComputeStats({1.0, 2.0, 3.0});
  EXPECT_DOUBLE_EQ(s.mean, 2.0);
  EXPECT_DOUBLE_EQ(s.std, 1.0);
  EXPECT_NEAR(s.ci_high - s.mean, 4.303 / std::sqrt(3.0), 1e-12);
  const SampleStats one = ComputeStats({5.0});
  EXPECT_EQ(one.ci_low, 5.0);
  EXPECT_EQ(one.ci_high, 5.0);
}

}  // namespace
}  // namespace ampc
