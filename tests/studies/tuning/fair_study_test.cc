#include "ampc/studies/tuning/fair_study.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "ampc/common/input_error.h"
#include "ampc/studies/engine/study_config.h"
#include "ampc/studies/tuning/autotune.h"
#include "support/read_text.h"
#include "support/run_ampc.h"

namespace ampc {
namespace {

namespace fs = std::filesystem;

fs::path FairScratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / "ampc_fair_study_test";
  fs::create_directories(dir);
  return dir / name;
}

using ampc::testing::ReadText;

TEST(HeldOutTest, DefaultsAreThePaperHeldOutScenario) {
  const Scenario h = HeldOutScenarioOf(StudyConfig{});
  Scenario expected = PaperScenario();
  expected.duration = 150.0;
  expected.reference.points = {{0, 0}, {5, -0.5}, {45, 1.5}, {110, 0}};
  expected.payload.points = {{0, 0}, {80, 0.15}, {95, 0.05}};
  expected.initial_deg = {-15.0, 10.0, 10.0, 10.0};
  EXPECT_TRUE(h == expected);
  EXPECT_EQ(StudyConfig{}.held_out.seeds,
            (std::vector<std::uint64_t>{101, 102, 103, 104, 105}));
  EXPECT_EQ(StudyConfig{}.tuning.evaluation_seeds,
            (std::vector<std::uint64_t>{2, 3, 4, 5, 6}));
}

TEST(HeldOutTest, IsDerivedFromTheConfiguredScenarioAndRoundTrips) {
  const StudyConfig c = ParseStudyConfig(
      "scenario: {duration: 40, ts: 0.02, torque_limit: 12, initial_deg: [-4, 10, 10, "
      "10],\n"
      "           reference: [[0, 0], [2, 2]], payload: [[0, 0], [10, 0.4]],\n"
      "           noise: {sigma_x: 2.0e-4}}\n",
      "other.yaml");
  const Scenario h = HeldOutScenarioOf(c);
  EXPECT_DOUBLE_EQ(h.duration, 30.0);
  EXPECT_DOUBLE_EQ(h.ts, 0.02);
  EXPECT_DOUBLE_EQ(h.torque_limit, 12.0);
  EXPECT_DOUBLE_EQ(h.noise.sigma_x, 2.0e-4);
  EXPECT_EQ(h.reference.points,
            (std::vector<std::pair<double, double>>{{0, 0}, {1, -1}, {9, 3}, {22, 0}}));
  EXPECT_EQ(h.payload.points,
            (std::vector<std::pair<double, double>>{{0, 0}, {16, 0.3}, {19, 0.1}}));
  EXPECT_EQ(h.initial_deg, (std::vector<double>{-6, 10, 10, 10}));

  // A field given in held_out: wins; the written configuration holds the whole held-out
  // scenario and reads back equal.
  const StudyConfig given = ParseStudyConfig(
      "scenario: {duration: 40}\n"
      "held_out: {duration: 20, payload: [[0, 0], [5, 0.3]], seeds: [7, 8]}\n",
      "given.yaml");
  EXPECT_DOUBLE_EQ(HeldOutScenarioOf(given).duration, 20.0);
  EXPECT_EQ(HeldOutScenarioOf(given).payload.points,
            (std::vector<std::pair<double, double>>{{0, 0}, {5, 0.3}}));
  const std::string yaml = StudyConfigYaml(given);
  EXPECT_NE(yaml.find("held_out:\n  duration: 20\n"), std::string::npos) << yaml;
  const StudyConfig back = ParseStudyConfig(yaml, "back.yaml");
  EXPECT_TRUE(back == given);
  EXPECT_TRUE(HeldOutScenarioOf(back) == HeldOutScenarioOf(given));
  EXPECT_EQ(back.held_out.seeds, (std::vector<std::uint64_t>{7, 8}));
  StudyConfig other = back;
  other.held_out.seeds = {7, 9};
  EXPECT_FALSE(other == given);
  other = back;
  other.held_out.duration = 21.0;
  EXPECT_FALSE(other == given);
}

TEST(HeldOutTest, BadFieldsAreNamed) {
  for (const auto& [text, field] : std::vector<std::pair<std::string, std::string>>{
           {"held_out: {duraton: 5}\n", "held_out.duraton"},
           {"held_out: {seeds: [3, 3]}\n", "held_out.seeds"},
           {"held_out: {initial_deg: [1, 2]}\n", "held_out.initial_deg"},
           {"held_out: {duration: -1}\n", "held_out"}}) {
    try {
      ParseStudyConfig(text, "h.yaml");
      ADD_FAILURE() << text;
    } catch (const InputError& e) {
      EXPECT_EQ(e.field(), field) << e.what();
    }
  }
}

TEST(FairSeedsTest, EvaluationSeedsSharedWithTheTuningSeedsAreRefused) {
  StudyConfig c = ParseStudyConfig("tuning: {seeds: [1, 4]}\n", "s.yaml");
  try {
    CheckFairSeeds(c);
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "s.yaml");
    EXPECT_EQ(e.field(), "tuning.evaluation_seeds");
    EXPECT_NE(e.problem().find("seed 4"), std::string::npos) << e.what();
  }
  c.tuning.evaluation_seeds = {2, 3};
  EXPECT_NO_THROW(CheckFairSeeds(c));
  c.held_out.seeds = {101, 1};
  try {
    CheckFairSeeds(c);
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "held_out.seeds");
  }
  // The command: exit 2 naming the option, before any tuning.
  const fs::path dir = FairScratch("overlap");
  fs::remove_all(dir);
  std::string out;
  EXPECT_EQ(ampc::testing::RunAmpcExe(
                "study fair --quiet --seeds 1..5 --out " + dir.string(), &out),
            2);
  EXPECT_NE(out.find("--seeds: seed 1 is also a tuning seed"), std::string::npos) << out;
}

TEST(TuningBudgetTest, TheRuleAndTheMinimum) {
  TuningSettings t;
  EXPECT_EQ(TuningBudget(t, 6), 240);
  EXPECT_EQ(TuningBudget(t, 16), 640);
  t.budget_per_parameter = 0;
  EXPECT_EQ(TuningBudget(t, 16), t.budget);
  // bobyqa: 2n + 2 evaluations in the local share; with global_share 0.5 that share is
  // ceil(B/2).
  EXPECT_EQ(MinimumBudget(t, 16), 67);
  EXPECT_EQ(MinimumBudget(t, 6), 27);
  t.global = "none";
  EXPECT_EQ(MinimumBudget(t, 16), 35);
  t.local = "sbplx";
  EXPECT_EQ(MinimumBudget(t, 16), 19);
  t.local = "none";
  EXPECT_EQ(MinimumBudget(t, 16), 2);
  // A file's flat budget alone means a flat budget; the per-parameter rule wins when
  // both are given.
  EXPECT_EQ(
      ParseStudyConfig("tuning: {budget: 90}\n", "b.yaml").tuning.budget_per_parameter,
      0);
  EXPECT_EQ(ParseStudyConfig("tuning: {budget: 90, budget_per_parameter: 7}\n", "b.yaml")
                .tuning.budget_per_parameter,
            7);
}

TEST(TuningBudgetTest, ABudgetTooSmallForTheLocalStageIsRefusedNamingTheMinimum) {
  StudyConfig c = ParseStudyConfig("tuning: {budget: 66}\n", "b.yaml");
  AutotuneOptions o;
  o.controller = "ampc_lqg";
  o.log = FairScratch("small_budget.csv");
  fs::remove(o.log);
  try {
    Autotune(c, o);
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "tuning.budget");
    EXPECT_NE(e.problem().find("at least 67 evaluations"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(o.log));  // refused before any evaluation
  std::string out;
  EXPECT_EQ(ampc::testing::RunAmpcExe("autotune --controller ampc_lqg --quiet --budget 2 "
                                      "--out " +
                                          FairScratch("t.yaml").string(),
                                      &out),
            2);
  EXPECT_NE(out.find("--budget: is 2: ampc_lqg has 16 tuned parameters"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("at least 67"), std::string::npos) << out;
  const fs::path dir = FairScratch("small_fair");
  fs::remove_all(dir);
  EXPECT_EQ(
      ampc::testing::RunAmpcExe(
          "study fair --quiet --budget-per-parameter 4 --out " + dir.string(), &out),
      2);
  EXPECT_NE(out.find("--budget-per-parameter: is 4: pid_pid has 6 tuned parameters"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("at least 5 per parameter"), std::string::npos) << out;
}

TEST(AtBoundTest, FlagsParametersAtOrNearABoundOfTheBox) {
  const ParameterSpace space({{"a", 1.0, 0.1, 10.0, true, false},
                              {"b", 0.5, 0.0, 1.0, false, false},
                              {"h", 10, 4, 20, false, true},
                              {"c", -1.0, -10.0, -0.1, true, false}});
  Eigen::VectorXd v(4);
  v << 9.9, 0.005, 20, -1.0;  // log: 9.9 is 0.2 % of the box below 10
  const std::vector<BoundHit> hits = AtBound(space, v, 0.01);
  ASSERT_EQ(hits.size(), 3u);
  EXPECT_EQ(hits[0].name, "a");
  EXPECT_TRUE(hits[0].upper);
  EXPECT_DOUBLE_EQ(hits[0].bound, 10.0);
  EXPECT_EQ(hits[1].name, "b");
  EXPECT_FALSE(hits[1].upper);
  EXPECT_EQ(hits[2].name, "h");
  v << 5.0, 0.5, 19, -0.1;  // an integer one step inside is not at the bound
  const std::vector<BoundHit> inside = AtBound(space, v, 0.01);
  ASSERT_EQ(inside.size(), 1u);
  EXPECT_EQ(inside[0].name, "c");
  EXPECT_TRUE(inside[0].upper);
  EXPECT_TRUE(AtBound(space, v, 0.0).size() == 1u);

  // Widened on the sides hit: log ×factor away from the default, linear by
  // (factor − 1)·width with a non-negative lower bound kept ≥ 0.
  const ParameterSpace w = WidenedSpace(space, hits, 10.0);
  EXPECT_DOUBLE_EQ(w.parameters()[0].upper, 100.0);
  EXPECT_DOUBLE_EQ(w.parameters()[0].lower, 0.1);
  EXPECT_DOUBLE_EQ(w.parameters()[1].lower, 0.0);
  EXPECT_DOUBLE_EQ(w.parameters()[1].upper, 1.0);
  EXPECT_DOUBLE_EQ(w.parameters()[2].upper, 20 + 9 * 16);
  const ParameterSpace wc = WidenedSpace(space, inside, 10.0);
  EXPECT_DOUBLE_EQ(wc.parameters()[3].upper, -0.01);
  EXPECT_DOUBLE_EQ(wc.parameters()[3].lower, -10.0);
}

TEST(RestartsTest, JudgedBySpreadAgainstTheMargin) {
  std::vector<AutotuneResult> rs;
  for (double cost : {1.05, 1.0}) {
    AutotuneResult a{.hand = DefaultSettings("pid_pid"),
                     .tuned = DefaultSettings("pid_pid")};
    a.tuned_cost = cost;
    rs.push_back(a);
  }
  const TuningRestarts j = JudgeRestarts(rs, 0.02);
  EXPECT_EQ(j.best, 1u);
  EXPECT_NEAR(j.spread, 0.05, 1e-12);
  EXPECT_FALSE(j.converged);
  EXPECT_TRUE(JudgeRestarts(rs, 0.06).converged);
}

// Restarts search differently: restart 0 starts at the hand-tuned point, restart 1 does
// not see it and samples the box in another order; the spread is that of their costs.
TEST(RestartsTest, RestartsSearchFromDifferentPointsAndReportTheirSpread) {
  StudyConfig c = ParseStudyConfig(
      "scenario: {duration: 4, plant: rigid, reference: [[0, 0], [1, 0.3]], payload: "
      "[[0, "
      "0]]}\n"
      "tuning: {budget_per_parameter: 5, restarts: 2}\n",
      "r.yaml");
  AutotuneOptions o;
  o.controller = "pid_pid";
  o.log = FairScratch("restarts.csv");
  fs::remove(o.log);
  fs::remove(RestartLog(o.log, 1));
  const TuningRestarts r = AutotuneRestarts(c, o);
  ASSERT_EQ(r.restarts.size(), 2u);
  EXPECT_EQ(RestartLog(o.log, 1), FairScratch("restarts.restart1.csv"));
  // The logs: restart 1 evaluates another sequence of points than restart 0.
  const auto rows = [](const fs::path& p) {
    std::istringstream in(ReadText(p));
    std::vector<std::string> v;
    std::string line;
    for (int i = 0; std::getline(in, line); ++i) {
      if (i >= 4) v.push_back(line.substr(line.find(',', line.find(',') + 1)));
    }
    return v;
  };
  const std::vector<std::string> a = rows(o.log), b = rows(RestartLog(o.log, 1));
  // (A point met again is answered from the cache, not logged twice.)
  EXPECT_LE(a.size(), 30u);
  EXPECT_GE(a.size(), 20u);
  EXPECT_LE(b.size(), 30u);
  EXPECT_GE(b.size(), 20u);
  EXPECT_NE(a, b);
  for (const AutotuneResult& x : r.restarts) {
    EXPECT_EQ(x.evaluations, 30);
    ASSERT_EQ(x.best_so_far.size(), 30u);
    EXPECT_DOUBLE_EQ(x.best_so_far.back(), x.tuned_cost);
    EXPECT_DOUBLE_EQ(x.best_so_far[static_cast<std::size_t>(x.last_improvement - 1)],
                     x.tuned_cost);
    if (x.last_improvement > 1) {
      EXPECT_GT(x.best_so_far[static_cast<std::size_t>(x.last_improvement - 2)],
                x.tuned_cost);
    }
  }
  const double lo = std::min(r.restarts[0].tuned_cost, r.restarts[1].tuned_cost);
  const double hi = std::max(r.restarts[0].tuned_cost, r.restarts[1].tuned_cost);
  EXPECT_DOUBLE_EQ(r.spread, (hi - lo) / lo);
  EXPECT_EQ(r.converged, r.spread <= c.tuning.restart_margin);
  // Without a global stage, restart 1's local search starts from a seeded point of the
  // box, restart 0's from the hand-tuned one.
  c.tuning.global = "none";
  fs::remove(o.log);
  fs::remove(RestartLog(o.log, 1));
  const TuningRestarts n = AutotuneRestarts(c, o);
  EXPECT_NE(n.restarts[0].local_start, n.restarts[1].local_start);
  EXPECT_DOUBLE_EQ(n.restarts[0].hand_cost, n.restarts[1].hand_cost);
}

// `ampc study fair` end to end on a small problem: the report shows the restarts, the
// held-out scenario whole and the adaptation under the same parameters; fair.json holds
// them.
TEST(FairStudyTest, ReportsRestartsHeldOutScenarioAndAdaptationUnderTheSameParameters) {
  const fs::path cfg = FairScratch("fair.yaml");
  std::ofstream(cfg)
      << "scenario: {duration: 6, plant: rigid, reference: [[0, 0], [1, 0.3]],"
         " payload: [[0, 0], [3, 0.2]]}\n"
         "tuning: {budget_per_parameter: 5, restarts: 2}\n"
         "held_out: {seeds: [9]}\n";
  const fs::path dir = FairScratch("fair");
  fs::remove_all(dir);
  std::string out;
  ASSERT_EQ(ampc::testing::RunAmpcExe("study fair --quiet --seeds 2..3 --no-figures "
                                      "--threads 2 --widen-at-bound 2 --config " +
                                          cfg.string() + " --out " + dir.string(),
                                      &out),
            0)
      << out;
  const std::string report = ReadText(dir / "report.md");
  for (const char* s : {"## Did the tuning converge?", "## The held-out scenario",
                        "| duration | 6 s | 4.5 s |", "| noise seeds | 2, 3 | 9 |",
                        "## Adaptation under the same parameters", "best at "}) {
    EXPECT_NE(report.find(s), std::string::npos) << s << "\n" << report;
  }
  // config.yaml holds the configuration run, the derived held-out scenario written out.
  const StudyConfig written = LoadStudyConfig(dir / "config.yaml");
  EXPECT_EQ(written.held_out.seeds, std::vector<std::uint64_t>({9}));
  EXPECT_EQ(HeldOutScenarioOf(written).duration, 4.5);
  EXPECT_NE(ReadText(dir / "config.yaml").find("held_out:\n  duration: 4.5\n"),
            std::string::npos);
  const nlohmann::json j = nlohmann::json::parse(ReadText(dir / "fair.json"));
  EXPECT_EQ(j["held_out_scenario"]["duration"], 4.5);
  EXPECT_EQ(j["held_out_scenario"]["seeds"], nlohmann::json::array({9}));
  EXPECT_EQ(j["tuning"]["restarts"], 2);
  const auto& pid = j["cascades"]["pid_pid"];
  EXPECT_EQ(pid["parameters"], 6);
  EXPECT_EQ(pid["search"]["budget"], 30);
  ASSERT_EQ(pid["search"]["restarts"].size(), 2u);
  EXPECT_EQ(pid["search"]["restarts"][1]["best_so_far"].size(), 30u);
  EXPECT_TRUE(pid["search"]["spread"].is_number());
  EXPECT_EQ(j["adaptation_same_parameters"].size(), 4u);
  EXPECT_EQ(j["adaptation_same_parameters"][0]["payload_iae_x_difference"]["n"], 2);
  for (const char* name : {"pid_pid", "lqg_lqg", "fbl_lqg", "ampc_lqg", "mpc_lqg"}) {
    EXPECT_TRUE(fs::exists(dir / "tuned" /
                           (std::string(name) + ".yaml.evaluations.restart1.csv")))
        << name;
    // Widened only where the first search ended at a bound.
    EXPECT_EQ(j["cascades"][name]["widened"].is_null(),
              j["cascades"][name]["search"]["at_bound"].empty())
        << name;
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace ampc

namespace ampc {
namespace {

// --check-budget: the study again at 2B, every tuned verdict compared; a changed one
// reads "not converged".
TEST(FairStudyTest, CheckBudgetComparesEveryTunedVerdictAtTwiceTheBudget) {
  const fs::path cfg = FairScratch("fair2b.yaml");
  std::ofstream(cfg)
      << "scenario: {duration: 6, plant: rigid, reference: [[0, 0], [1, 0.3]],"
         " payload: [[0, 0], [3, 0.2]]}\n"
         "controllers: [ampc_lqg, mpc_lqg]\n"
         "tuning: {budget_per_parameter: 5, restarts: 1}\n";
  const fs::path dir = FairScratch("fair2b");
  fs::remove_all(dir);
  std::string out;
  ASSERT_EQ(
      ampc::testing::RunAmpcExe("study fair --quiet --seeds 2..3 --held-out-seeds 8,9 "
                                "--no-figures --check-budget --threads 2 --config " +
                                    cfg.string() + " --out " + dir.string(),
                                &out),
      0)
      << out;
  const nlohmann::json b = nlohmann::json::parse(ReadText(dir / "fair.json"));
  const nlohmann::json b2 =
      nlohmann::json::parse(ReadText(dir / "budget_2x" / "fair.json"));
  EXPECT_EQ(b2["cascades"]["ampc_lqg"]["search"]["budget"], 160);
  EXPECT_EQ(b["cascades"]["ampc_lqg"]["search"]["budget"], 80);
  const nlohmann::json& checks = b["budget_check"];
  // The paper's 4 claims and the toolkit's 2 on each scenario, and the 4 comparisons
  // under the same parameters.
  ASSERT_EQ(checks.size(), 16u);
  const std::string report = ReadText(dir / "report.md");
  EXPECT_NE(report.find("## Verdicts at budgets B and 2B"), std::string::npos);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(checks[i]["at_b"], b["claims"]["tuned"][i]["verdict"]);
    EXPECT_EQ(checks[i]["at_2b"], b2["claims"]["tuned"][i]["verdict"]);
    EXPECT_EQ(checks[i]["converged"], checks[i]["at_b"] == checks[i]["at_2b"]);
  }
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(checks[8 + i]["at_b"], b["claims_beyond_the_paper"]["tuned"][i]["verdict"]);
    EXPECT_EQ(checks[8 + i]["at_2b"],
              b2["claims_beyond_the_paper"]["tuned"][i]["verdict"]);
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace ampc
