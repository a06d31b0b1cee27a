// The corrected metrics and the claim rules: differences judged against margins of
// practical equivalence (two one-sided tests), a fall is not comparable, nothing is
// decided by name.

#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "ampc/studies/engine/closed_loop.h"
#include "ampc/studies/report/claims.h"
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

// A copy: the checks are often a temporary (Find(CheckPaperClaims(all), ...)).
ClaimCheck Find(const std::vector<ClaimCheck>& checks, const std::string& start) {
  for (const ClaimCheck& c : checks) {
    if (c.claim.rfind(start, 0) == 0) return c;
  }
  ADD_FAILURE() << "no claim starting with " << start;
  return {};
}

TEST(ClaimsTest, EveryoneRecoveringAtOnceIsEquivalentNotAWinForTheFirstName) {
  // Equal payload responses (e.g. all inside the bands from the first sample on).
  std::vector<ControllerSamples> all;
  for (const char* n : {"pid_pid", "lqg_lqg", "fbl_lqg", "ampc_lqg", "mpc_lqg"}) {
    all.push_back(Sample(n, {0.0}));
  }
  const std::vector<ClaimCheck> checks = CheckPaperClaims(all);
  EXPECT_EQ(Find(checks, "AMPC/LQG responds").verdict, Verdict::kEquivalent);
  EXPECT_EQ(Find(checks, "position IAE").verdict, Verdict::kEquivalent);
  EXPECT_EQ(Find(checks, "PID/PID needs").verdict, Verdict::kEquivalent);
  EXPECT_EQ(Find(CheckBeyondPaperClaims(all), "adaptation pays").verdict,
            Verdict::kEquivalent);
}

TEST(ClaimsTest, ControllersThatFellAreNotComparable) {
  std::vector<ControllerSamples> all;
  for (const char* n : {"pid_pid", "lqg_lqg", "fbl_lqg", "ampc_lqg", "mpc_lqg"}) {
    all.push_back(Sample(n, {0.5}, 2.0, 3.0, /*fell=*/true));  // all fell, equal ISCI
  }
  for (const ClaimCheck& c : CheckPaperClaims(all)) {
    EXPECT_EQ(c.verdict, Verdict::kNotComparable) << c.claim;
  }
  for (const ClaimCheck& c : CheckBeyondPaperClaims(all)) {
    EXPECT_EQ(c.verdict, Verdict::kNotComparable) << c.claim;
  }
  // One fall is enough for the claims that concern that controller; the paper's claims
  // do not concern the toolkit's fixed-model MPC.
  all = {Sample("pid_pid", {0.5}, 4.0, 9.0), Sample("lqg_lqg", {0.4}, 2.0),
         Sample("fbl_lqg", {0.3}, 3.0), Sample("ampc_lqg", {0.1}, 1.0),
         Sample("mpc_lqg", {0.2}, 1.0, 1.0, true)};
  const std::vector<ClaimCheck> checks = CheckPaperClaims(all);
  EXPECT_EQ(Find(checks, "position IAE").verdict, Verdict::kHolds);
  EXPECT_EQ(Find(checks, "AMPC/LQG responds").verdict, Verdict::kHolds);
  const std::vector<ClaimCheck> beyond = CheckBeyondPaperClaims(all);
  EXPECT_EQ(Find(beyond, "adaptation pays").verdict, Verdict::kNotComparable);
  EXPECT_NE(Find(beyond, "adaptation pays").observed.find("fell"), std::string::npos);
  EXPECT_EQ(Find(beyond, "AMPC/LQG responds").verdict, Verdict::kNotComparable);
}

TEST(ClaimsTest, ThePapersClaimsConcernItsFourCascadesOnly) {
  // The fixed-model MPC responds better than the AMPC: the paper's payload claim (against
  // the other three cascades) holds, the toolkit's claims against MPC/LQG fail.
  const std::vector<ControllerSamples> all = {
      Sample("pid_pid", {0.5, 0.6, 0.55}), Sample("lqg_lqg", {0.4, 0.45, 0.42}),
      Sample("fbl_lqg", {0.3, 0.31, 0.33}), Sample("ampc_lqg", {0.100, 0.120, 0.110}),
      Sample("mpc_lqg", {0.05, 0.06, 0.07})};
  const ClaimCheck& best = Find(CheckPaperClaims(all), "AMPC/LQG responds");
  EXPECT_EQ(best.verdict, Verdict::kHolds);
  ASSERT_EQ(best.comparisons.size(), 3u);
  for (const PairComparison& p : best.comparisons) EXPECT_NE(p.b, "mpc_lqg");
  for (const ClaimCheck& c : CheckPaperClaims(all)) {
    EXPECT_EQ(c.observed.find("MPC/LQG (fixed"), std::string::npos) << c.observed;
  }
  const std::vector<ClaimCheck> beyond = CheckBeyondPaperClaims(all);
  EXPECT_EQ(Find(beyond, "adaptation pays").verdict, Verdict::kFails);
  EXPECT_EQ(Find(beyond, "AMPC/LQG responds").verdict, Verdict::kFails);
  // Without the fixed-model MPC there is nothing beyond the paper to judge.
  EXPECT_TRUE(CheckBeyondPaperClaims({all[0], all[1], all[2], all[3]}).empty());
}

TEST(ClaimsTest, TheEstimatedPayloadAmpcIsJudgedAgainstTheFixedModelWhenRun) {
  std::vector<ControllerSamples> all = {
      Sample("pid_pid", {0.5, 0.6, 0.55}), Sample("lqg_lqg", {0.4, 0.45, 0.42}),
      Sample("fbl_lqg", {0.3, 0.31, 0.33}), Sample("ampc_lqg", {0.100, 0.120, 0.110}),
      Sample("mpc_lqg", {0.2, 0.22, 0.21})};
  EXPECT_EQ(CheckBeyondPaperClaims(all).size(), 2u);  // adaptation pays; best of all
  all.push_back(Sample("ampc_est_lqg", {0.3, 0.33, 0.32}));  // worse than the fixed model
  const std::vector<ClaimCheck> beyond = CheckBeyondPaperClaims(all);
  ASSERT_EQ(beyond.size(), 3u);
  const ClaimCheck& est = Find(beyond, "adaptation on the estimated payload pays");
  EXPECT_EQ(est.verdict, Verdict::kFails);
  ASSERT_EQ(est.comparisons.size(), 1u);
  EXPECT_EQ(est.comparisons[0].a, "ampc_est_lqg");
  EXPECT_EQ(est.comparisons[0].b, "mpc_lqg");
  EXPECT_EQ(Find(beyond, "adaptation pays").verdict, Verdict::kHolds);
  // Best against every controller run: the estimated-payload AMPC is among them.
  EXPECT_EQ(Find(beyond, "AMPC/LQG responds").comparisons.size(), 5u);
  EXPECT_EQ(Find(beyond, "AMPC/LQG responds").verdict, Verdict::kHolds);
}

TEST(ClaimsTest, AmpcTyingTheFixedModelMpcIsEquivalent) {
  std::vector<ControllerSamples> all = {
      Sample("pid_pid", {0.5, 0.6, 0.55}), Sample("lqg_lqg", {0.4, 0.45, 0.42}),
      Sample("fbl_lqg", {0.3, 0.31, 0.33}), Sample("ampc_lqg", {0.100, 0.120, 0.110}),
      Sample("mpc_lqg", {0.101, 0.119, 0.111})};  // paired differences straddle 0
  EXPECT_EQ(Find(CheckBeyondPaperClaims(all), "adaptation pays").verdict,
            Verdict::kEquivalent);
  EXPECT_EQ(Find(CheckBeyondPaperClaims(all), "AMPC/LQG responds").verdict,
            Verdict::kEquivalent);
  // Clearly below on every seed: holds; clearly above: fails.
  all[4] = Sample("mpc_lqg", {0.2, 0.22, 0.21});
  EXPECT_EQ(Find(CheckBeyondPaperClaims(all), "adaptation pays").verdict,
            Verdict::kHolds);
  EXPECT_EQ(Find(CheckBeyondPaperClaims(all), "AMPC/LQG responds").verdict,
            Verdict::kHolds);
  all[4] = Sample("mpc_lqg", {0.05, 0.06, 0.07});
  EXPECT_EQ(Find(CheckBeyondPaperClaims(all), "adaptation pays").verdict,
            Verdict::kFails);
}

TEST(ClaimsTest, ASignificantTwoPercentDifferenceIsNotAFail) {
  // The case: AMPC − MPC +2 % on every seed, a tight interval that excludes 0:
  // inside the 5 % margin it is equivalent, not a failure.
  std::vector<double> ampc, mpc;
  for (int k = 0; k < 20; ++k) {
    mpc.push_back(0.05 + 0.004 * std::sin(k));
    ampc.push_back(mpc.back() * (1.02 + 0.002 * std::cos(3 * k)));
  }
  std::vector<ControllerSamples> all = {Sample("ampc_lqg", ampc), Sample("mpc_lqg", mpc)};
  const ClaimCheck c = Find(CheckBeyondPaperClaims(all), "adaptation pays");
  ASSERT_EQ(c.comparisons.size(), 1u);
  const PairComparison& p = c.comparisons[0];
  EXPECT_GT(p.ci95_low, 0.0);  // significant...
  EXPECT_NEAR(p.percent, 2.0, 0.2);
  EXPECT_EQ(c.verdict, Verdict::kEquivalent);  // ...but not of practical size
  // The configured margin decides: at 1 % the same numbers fail.
  ClaimMargins tight;
  tight.payload_iae_x = 0.01;
  EXPECT_EQ(Find(CheckBeyondPaperClaims(all, tight), "adaptation pays").verdict,
            Verdict::kFails);
}

// Samples whose position IAE takes these values, one per seed.
ControllerSamples WithIae(const std::string& name, const std::vector<double>& iae) {
  ControllerSamples s = Sample(name, std::vector<double>(iae.size(), 0.0));
  for (std::size_t k = 0; k < iae.size(); ++k) s.runs[k].iae_x = iae[k];
  return s;
}

// ampc_lqg = 1 + d_k against mpc_lqg = 1 on three seeds, d = {mean − s, mean, mean + s}:
// the paired difference has that mean, standard deviation s, and B's mean is 1 (the
// margin in absolute terms is the relative one).
ClaimCheck Judge(double mean, double s, double margin = 0.05) {
  std::vector<double> a, b;
  for (double d : {mean - s, mean, mean + s}) {
    a.push_back(1.0 + d);
    b.push_back(1.0);
  }
  ClaimMargins m;
  m.iae_x = margin;
  return JudgeClaim({WithIae("ampc_lqg", a), WithIae("mpc_lqg", b)}, "claim",
                    {{"ampc_lqg", "mpc_lqg"}}, ClaimMetric::kIaeX, m);
}

TEST(ClaimsTest, TwoOneSidedTestsAtTheMarginsEdges) {
  const double t95 = 2.920, t975 = 4.303, root3 = std::sqrt(3.0);
  // The 90 % interval inside ±5 %: equivalent.
  EXPECT_EQ(Judge(0.01, 0.005).verdict, Verdict::kEquivalent);
  // The 90 % interval just inside while the 95 % one is not: still equivalent (each
  // one-sided test at 5 %).
  const double s = 0.049 * root3 / t95;
  ASSERT_GT(t975 * s / root3, 0.05);
  const ClaimCheck tost = Judge(0.0, s);
  EXPECT_EQ(tost.verdict, Verdict::kEquivalent);
  EXPECT_NEAR(tost.comparisons[0].ci90_high, 0.049, 1e-9);
  // Just wider: inconclusive.
  EXPECT_EQ(Judge(0.0, 0.051 * root3 / t95).verdict, Verdict::kInconclusive);
  // The 95 % interval wholly beyond −5 %: holds; beyond +5 %: fails.
  EXPECT_EQ(Judge(-0.2, 0.01).verdict, Verdict::kHolds);
  EXPECT_EQ(Judge(0.2, 0.01).verdict, Verdict::kFails);
  // Straddling either margin: inconclusive, not a hold or a failure.
  EXPECT_EQ(Judge(-0.05, 0.01).verdict, Verdict::kInconclusive);
  EXPECT_EQ(Judge(0.05, 0.01).verdict, Verdict::kInconclusive);
  // The 95 % interval's upper end just below −5 %: holds; just above: inconclusive.
  EXPECT_EQ(Judge(-0.051 - t975 * 0.01 / root3, 0.01).verdict, Verdict::kHolds);
  EXPECT_EQ(Judge(-0.049 - t975 * 0.01 / root3, 0.01).verdict, Verdict::kInconclusive);
  // The configured margin changes the verdict on the same numbers.
  EXPECT_EQ(Judge(-0.08, 0.005, 0.05).verdict, Verdict::kHolds);
  EXPECT_EQ(Judge(-0.08, 0.005, 0.10).verdict, Verdict::kEquivalent);
  EXPECT_EQ(Judge(-0.08, 0.005, 0.08).verdict, Verdict::kInconclusive);
}

TEST(ClaimsTest, ComparisonTextGivesDifferenceIntervalPercentAndMargin) {
  const ClaimCheck c = Judge(-0.2, 0.01);
  const PairComparison& p = c.comparisons.at(0);
  EXPECT_EQ(p.n, 3u);
  EXPECT_NEAR(p.difference, -0.2, 1e-12);
  EXPECT_NEAR(p.reference, 1.0, 1e-12);
  EXPECT_NEAR(p.percent, -20.0, 1e-9);
  EXPECT_NEAR(p.ci95_high - p.difference, 4.303 * 0.01 / std::sqrt(3.0), 1e-12);
  EXPECT_NEAR(p.ci90_high - p.difference, 2.920 * 0.01 / std::sqrt(3.0), 1e-12);
  EXPECT_DOUBLE_EQ(p.margin_abs, 0.05);
  for (const char* part : {"= -0.2", "95 % CI [", "-20 %", "margin ±5 %", "holds"}) {
    EXPECT_NE(c.observed.find(part), std::string::npos) << part << " in " << c.observed;
  }
}

TEST(ClaimsTest, OneRunJudgesThePointDifferenceAgainstTheMargin) {
  const auto one = [](double ampc, double mpc) {
    return Find(
        CheckBeyondPaperClaims({Sample("ampc_lqg", {ampc}), Sample("mpc_lqg", {mpc})}),
        "adaptation pays");
  };
  const ClaimCheck inside = one(0.1 * (1 - 0.04), 0.1);  // −4 %, margin 5 %
  EXPECT_EQ(inside.verdict, Verdict::kEquivalent);
  EXPECT_NE(inside.observed.find("n = 1"), std::string::npos) << inside.observed;
  EXPECT_EQ(inside.observed.find("CI"), std::string::npos) << inside.observed;
  EXPECT_EQ(one(0.1 * (1 - 0.06), 0.1).verdict, Verdict::kHolds);
  EXPECT_EQ(one(0.1 * (1 + 0.06), 0.1).verdict, Verdict::kFails);
  EXPECT_EQ(one(0.1 * (1 + 0.04), 0.1).verdict, Verdict::kEquivalent);
}

TEST(ClaimsTest, AChainTakesTheWorstOfItsComparisons) {
  // a < b clearly (holds), b ≈ c (equivalent), c straddles d's margin (inconclusive),
  // d > e clearly (fails); f fell.
  const std::vector<ControllerSamples> all = {
      WithIae("a", {1.0, 1.01, 0.99}), WithIae("b", {2.0, 2.0, 2.0}),
      WithIae("c", {2.01, 2.0, 1.99}), WithIae("d", {2.1, 2.0, 2.2}),
      WithIae("e", {1.0, 1.0, 1.0}),   Sample("f", {0, 0, 0}, 1.0, 1.0, true)};
  const auto verdict = [&](const std::vector<std::pair<std::string, std::string>>& p) {
    return JudgeClaim(all, "chain", p, ClaimMetric::kIaeX).verdict;
  };
  EXPECT_EQ(verdict({{"a", "b"}}), Verdict::kHolds);
  EXPECT_EQ(verdict({{"b", "c"}}), Verdict::kEquivalent);
  EXPECT_EQ(verdict({{"c", "d"}}), Verdict::kInconclusive);
  EXPECT_EQ(verdict({{"d", "e"}}), Verdict::kFails);
  EXPECT_EQ(verdict({{"a", "b"}, {"b", "c"}}), Verdict::kEquivalent);
  EXPECT_EQ(verdict({{"b", "c"}, {"c", "d"}, {"a", "b"}}), Verdict::kInconclusive);
  EXPECT_EQ(verdict({{"c", "d"}, {"d", "e"}}), Verdict::kFails);
  EXPECT_EQ(verdict({{"d", "e"}, {"a", "f"}}), Verdict::kNotComparable);
}

TEST(ClaimsTest, TheEffortClaimShowsTheNoiseFreeRunsBesideTheVerdict) {
  std::vector<ControllerSamples> all = {
      Sample("pid_pid", {0.5}, 4.0, 90.0), Sample("lqg_lqg", {0.4}, 2.0, 10.0),
      Sample("fbl_lqg", {0.3}, 3.0, 5.0), Sample("ampc_lqg", {0.1}, 1.0, 20.0)};
  ClaimCheck effort = Find(CheckPaperClaims(all), "PID/PID needs");
  EXPECT_EQ(effort.verdict, Verdict::kHolds);
  std::vector<StudyRun> quiet(4);
  const char* names[] = {"pid_pid", "lqg_lqg", "fbl_lqg", "ampc_lqg"};
  for (int i = 0; i < 4; ++i) {
    quiet[i].name = names[i];
    quiet[i].result.metrics.isci = 1.5 + i;  // noise-free: PID is no longer largest
  }
  AddNoiseFree(quiet, &effort);
  EXPECT_EQ(effort.verdict, Verdict::kHolds);  // judged on the configured runs
  ASSERT_EQ(effort.noise_free.size(), 4u);
  EXPECT_NE(effort.observed.find("without sensor noise"), std::string::npos);
  EXPECT_NE(effort.observed.find("PID/PID 1.5"), std::string::npos) << effort.observed;
  const nlohmann::json j = nlohmann::json::parse(ClaimsJson({}, {effort}, {}));
  EXPECT_DOUBLE_EQ(j["paper"][0]["noise_free"]["pid_pid"].get<double>(), 1.5);
  EXPECT_EQ(j["paper"][0]["verdict"], "holds");
}

TEST(ClaimsTest, ClaimsJsonHoldsEveryComparisonsNumbers) {
  const ClaimCheck c = Judge(-0.2, 0.01);
  ClaimMargins m;
  m.iae_x = 0.05;
  const nlohmann::json j = nlohmann::json::parse(ClaimsJson(m, {}, {c}));
  EXPECT_DOUBLE_EQ(j["margins"]["iae_x"].get<double>(), 0.05);
  EXPECT_TRUE(j["paper"].empty());
  const nlohmann::json& p = j["beyond_the_paper"][0]["comparisons"][0];
  EXPECT_EQ(p["a"], "ampc_lqg");
  EXPECT_EQ(p["metric"], "iae_x");
  EXPECT_EQ(p["verdict"], "holds");
  EXPECT_EQ(p["n"], 3);
  EXPECT_DOUBLE_EQ(p["difference"].get<double>(), c.comparisons[0].difference);
  EXPECT_DOUBLE_EQ(p["ci95"][1].get<double>(), c.comparisons[0].ci95_high);
  EXPECT_DOUBLE_EQ(p["ci90"][0].get<double>(), c.comparisons[0].ci90_low);
  EXPECT_DOUBLE_EQ(p["percent"].get<double>(), c.comparisons[0].percent);
  EXPECT_DOUBLE_EQ(p["margin_abs"].get<double>(), 0.05);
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
