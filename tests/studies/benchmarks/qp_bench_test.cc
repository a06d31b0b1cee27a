// The qp-bench runner: its judgement, its selection of problems, a real run of the
// ipopt backend on small problems of the benchmark data, the JSON, and the command.

#include "ampc/studies/benchmarks/qp_bench.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include "support/run_ampc.h"

#include "ampc/common/input_error.h"

namespace ampc {
namespace {

const std::filesystem::path kData = std::filesystem::path(AMPC_DATA_DIR);
const std::filesystem::path kMaros = kData / "maros_meszaros";
const std::filesystem::path kMpc = kData / "mpc_qpbenchmark";

using ampc::testing::RunAmpcExe;

// min ½x² s.t. x ≥ 1: x = 1, y = −1 (lower bound active), f = ½.
QpProblem Tiny() {
  QpProblem p;
  p.P = Eigen::MatrixXd(Eigen::MatrixXd::Ones(1, 1));
  p.q = Eigen::VectorXd::Zero(1);
  p.A = Eigen::MatrixXd(Eigen::MatrixXd::Ones(1, 1));
  p.l = Eigen::VectorXd::Ones(1);
  p.u = Eigen::VectorXd::Constant(1, kQpInfinity);
  return p;
}

QpResult TinyResult(double x, double y) {
  QpResult r;
  r.x = Eigen::VectorXd::Constant(1, x);
  r.y = Eigen::VectorXd::Constant(1, y);
  return r;
}

TEST(QpBenchTest, ShiftedGeometricMean) {
  EXPECT_DOUBLE_EQ(ShiftedGeometricMean({}, 10.0), 0.0);
  EXPECT_NEAR(ShiftedGeometricMean({1.0, 1.0, 1.0}, 10.0), 1.0, 1e-12);
  // sqrt((10 + 10)(0 + 10)) − 10 = √200 − 10.
  EXPECT_NEAR(ShiftedGeometricMean({10.0, 0.0}, 10.0), std::sqrt(200.0) - 10.0, 1e-12);
}

TEST(QpBenchTest, MedianOfOddEvenAndEmpty) {
  EXPECT_EQ(Median({3.0, 1.0, 2.0}), 2.0);
  EXPECT_EQ(Median({4.0, 1.0, 3.0, 2.0}), 2.5);
  EXPECT_EQ(Median({5.0}), 5.0);
  EXPECT_EQ(Median({}), 0.0);
}

TEST(QpBenchTest, CriterionChecksResidualsObjectiveAndGap) {
  const QpProblem p = Tiny();
  const double nan = std::nan("");
  EXPECT_EQ(CheckQpBenchCriterion(p, TinyResult(1.0, -1.0), 1e-6, 0.5), "");
  EXPECT_EQ(CheckQpBenchCriterion(p, TinyResult(1.0, -1.0), 1e-6, nan), "");
  // Infeasible by 1e-3.
  EXPECT_NE(CheckQpBenchCriterion(p, TinyResult(0.999, -0.999), 1e-6, nan).find("primal"),
            std::string::npos);
  // Feasible but not stationary.
  EXPECT_NE(CheckQpBenchCriterion(p, TinyResult(1.0, -0.5), 1e-6, nan).find("dual"),
            std::string::npos);
  // Right residuals, but f* says otherwise.
  EXPECT_NE(CheckQpBenchCriterion(p, TinyResult(1.0, -1.0), 1e-6, 0.4).find("f*"),
            std::string::npos);
  // x = 2 with y = −2 is stationary and feasible but not complementary: the gap is
  // |4 + 0 − 2| = 2, and f = 2 is not f*.
  EXPECT_NE(CheckQpBenchCriterion(p, TinyResult(2.0, -2.0), 1e-6, nan).find("gap"),
            std::string::npos);
  EXPECT_NE(CheckQpBenchCriterion(p, QpResult{}, 1e-6, nan).find("no primal-dual"),
            std::string::npos);
}

TEST(QpBenchTest, SelectionIsSortedAndChecked) {
  QpBenchOptions o;
  o.suite_dir = kMaros;
  o.problems = {"HS35", "HS21"};
  const auto files = SelectQpBenchProblems(o);
  ASSERT_EQ(files.size(), 2u);
  EXPECT_EQ(files[0].stem(), "HS21");
  EXPECT_EQ(files[1].stem(), "HS35");

  o.problems.clear();
  o.subset = "dense_subset";
  EXPECT_EQ(SelectQpBenchProblems(o).size(), 60u);
  o.subset.clear();
  EXPECT_EQ(SelectQpBenchProblems(o).size(), 125u);

  o.problems = {"NOPE"};
  try {
    SelectQpBenchProblems(o);
    ADD_FAILURE() << "no exception";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "--problems");
    EXPECT_EQ(e.field(), "NOPE");
  }
  o.problems.clear();
  o.subset = "no_such_subset";
  EXPECT_THROW(SelectQpBenchProblems(o), InputError);
  o.subset.clear();
  o.suite_dir = kData / "no_such_folder";
  EXPECT_THROW(SelectQpBenchProblems(o), InputError);
  // A folder without a .mat file is no suite.
  o.suite_dir = std::filesystem::path(::testing::TempDir()) / "qp_bench_empty_suite";
  std::filesystem::create_directories(o.suite_dir);
  std::ofstream(o.suite_dir / "notes.txt") << "no problems here\n";
  try {
    SelectQpBenchProblems(o);
    ADD_FAILURE() << "no exception";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "--suite");
    EXPECT_NE(e.problem().find("holds no .mat problem file"), std::string::npos);
  }
  std::filesystem::remove_all(o.suite_dir);
  o.suite_dir = kMaros;
  o.tolerance = -1.0;
  EXPECT_THROW(o.Validate(), InputError);
}

TEST(QpBenchTest, OptimalObjectivesAreRead) {
  const auto f = ReadOptimalObjectives(kMaros);
  EXPECT_EQ(f.size(), 125u);  // One f* per problem file of the folder.
  ASSERT_EQ(f.count("HS21"), 1u);
  EXPECT_DOUBLE_EQ(f.at("HS21"), -99.96);  // The published f* of HS21.
  EXPECT_TRUE(ReadOptimalObjectives(kMpc).empty());
}

TEST(QpBenchTest, IpoptSolvesSmallMarosMeszarosProblemsToTheirOptimum) {
  QpBenchOptions o;
  o.suite_dir = kMaros;
  o.solvers = {"ipopt"};
  o.problems = {"HS35", "HS21"};
  o.tolerance = 1e-6;
  o.time_limit_s = 10.0;
  int notes = 0;
  const QpBenchReport report = RunQpBench(o, [&notes](const std::string&) { ++notes; });
  EXPECT_EQ(notes, 2);
  ASSERT_EQ(report.results.size(), 2u);
  // f* of HS21 and HS35 (optimal_objectives.json, from the OSQP benchmark suite).
  const char* names[] = {"HS21", "HS35"};  // Sorted, whatever the order asked.
  const double f_star[] = {-99.96, 0.11111111};
  for (size_t i = 0; i < 2; ++i) {
    const QpBenchRecord& r = report.results[i];
    EXPECT_EQ(r.problem, names[i]);
    EXPECT_EQ(r.solver, "ipopt");
    EXPECT_TRUE(r.solved) << r.message;
    EXPECT_EQ(r.status, QpStatus::kSolved);
    EXPECT_DOUBLE_EQ(r.optimal_objective, f_star[i]);
    EXPECT_NEAR(r.objective, f_star[i], 1e-6 * std::max(1.0, std::abs(f_star[i])));
    EXPECT_LE(r.primal_residual, 1e-6);
    EXPECT_LE(r.dual_residual, 1e-6);
    EXPECT_GT(r.iterations, 0);
    EXPECT_GT(r.time_s, 0.0);
  }
  const QpBenchSummary& s = report.summary.at("ipopt");
  EXPECT_EQ(s.solved, 2);
  EXPECT_EQ(s.total, 2);
  EXPECT_DOUBLE_EQ(s.success_rate, 1.0);
  EXPECT_GT(s.shifted_geomean_s, 0.0);
  EXPECT_LT(s.shifted_geomean_s, 10.0);
}

TEST(QpBenchTest, IpoptSolvesAnMpcBenchmarkProblem) {
  QpBenchOptions o;
  o.suite_dir = kMpc;
  o.solvers = {"ipopt"};
  o.problems = {"LIPMWALK0"};
  const QpBenchReport report = RunQpBench(o);
  ASSERT_EQ(report.results.size(), 1u);
  const QpBenchRecord& r = report.results[0];
  EXPECT_TRUE(std::isnan(r.optimal_objective));  // None published: judged by the gap.
  EXPECT_TRUE(r.solved) << r.message;
  EXPECT_LE(r.duality_gap, 1e-6);
}

TEST(QpBenchTest, JsonAndMarkdownCarryTheResults) {
  QpBenchOptions o;
  o.suite_dir = kMaros;
  o.solvers = {"ipopt"};
  o.problems = {"HS21"};
  const QpBenchReport report = RunQpBench(o);
  std::stringstream json;
  WriteQpBenchJson(report, json);
  const nlohmann::json j = nlohmann::json::parse(json.str());
  EXPECT_EQ(j.at("tolerance").get<double>(), 1e-6);
  EXPECT_EQ(j.at("time_limit_s").get<double>(), 10.0);
  const nlohmann::json& r = j.at("results").at(0);
  for (const char* key :
       {"problem", "solver", "status", "objective", "primal_residual", "dual_residual",
        "duality_gap", "iterations", "time_s", "setup_time_s", "solve_time_s"}) {
    EXPECT_TRUE(r.contains(key)) << key;
  }
  // Set-up and solve are parts of the runner's wall time around both.
  EXPECT_GT(r.at("setup_time_s").get<double>(), 0.0);
  EXPECT_GT(r.at("solve_time_s").get<double>(), 0.0);
  EXPECT_LE(r.at("setup_time_s").get<double>() + r.at("solve_time_s").get<double>(),
            r.at("time_s").get<double>());
  EXPECT_EQ(r.at("status"), "solved");
  const nlohmann::json& s = j.at("summary").at("ipopt");
  EXPECT_EQ(s.at("solved"), 1);
  EXPECT_EQ(s.at("total"), 1);
  EXPECT_EQ(s.at("success_rate").get<double>(), 1.0);
  EXPECT_TRUE(s.at("shifted_geomean_s").is_number());
  // One run: the medians are its times.
  EXPECT_EQ(s.at("median_time_s").get<double>(), r.at("time_s").get<double>());
  EXPECT_EQ(s.at("median_setup_time_s").get<double>(),
            r.at("setup_time_s").get<double>());
  EXPECT_EQ(s.at("median_solve_time_s").get<double>(),
            r.at("solve_time_s").get<double>());
  std::stringstream md;
  WriteQpBenchMarkdown(report, md);
  EXPECT_NE(md.str().find("| ipopt | 1 | 1 | 100.0 % |"), std::string::npos) << md.str();
}

// --ipm-mode reaches ipm (speed: the dense engine for WHLIPBAL0's full P, the same
// iterations and objective); --ipm-profile records its phases in ipm's records only,
// into the JSON and a table; a mode other than robust or speed is refused.
TEST(QpBenchTest, IpmModeAndProfileArePassedOn) {
  QpBenchOptions o;
  // KSIP (n = 20, 1001 general rows): robust mode factors its KKT matrix, speed mode its
  // cheaper dense normal matrix.
  o.suite_dir = kMaros;
  o.solvers = {"ipm", "admm"};
  o.problems = {"KSIP"};
  o.ipm_profile = true;
  const QpBenchReport robust = RunQpBench(o);
  o.ipm_mode = "speed";
  const QpBenchReport speed = RunQpBench(o);
  ASSERT_EQ(robust.results.size(), 2u);
  ASSERT_EQ(speed.results.size(), 2u);
  const QpBenchRecord& a = robust.results[0];
  const QpBenchRecord& b = speed.results[0];
  ASSERT_EQ(a.solver, "ipm");
  EXPECT_TRUE(a.solved) << a.message;
  EXPECT_TRUE(b.solved) << b.message;
  EXPECT_NEAR(a.objective, b.objective, 1e-6 * std::max(1.0, std::abs(a.objective)));
  ASSERT_TRUE(a.ipm_profile.has_value());
  ASSERT_TRUE(b.ipm_profile.has_value());
  EXPECT_FALSE(robust.results[1].ipm_profile.has_value());  // admm
  // The KKT engine refines, the dense one has no refinement phase.
  EXPECT_GT(a.ipm_profile->seconds[IpmProfile::kRefinement], 0.0);
  EXPECT_EQ(b.ipm_profile->seconds[IpmProfile::kRefinement], 0.0);
  EXPECT_GT(b.ipm_profile->seconds[IpmProfile::kFactorization], 0.0);
  std::stringstream json;
  WriteQpBenchJson(speed, json);
  const nlohmann::json j = nlohmann::json::parse(json.str());
  const nlohmann::json& p = j.at("results").at(0).at("ipm_profile");
  EXPECT_EQ(p.at("solves").get<int>(), b.ipm_profile->solves);
  EXPECT_EQ(p.at("scaling_passes").get<int>(), b.ipm_profile->scaling_passes);
  EXPECT_GT(p.at("scaling_passes").get<int>(), 0);  // KSIP: no stages, so it is scaled
  EXPECT_EQ(p.at("residuals").get<int>(), 0);       // no Riccati engine
  EXPECT_GT(p.at("seconds").at("factorization").get<double>(), 0.0);
  EXPECT_FALSE(j.at("results").at(1).contains("ipm_profile"));
  std::stringstream md;
  WriteQpBenchMarkdown(speed, md);
  EXPECT_NE(md.str().find("| factorization |"), std::string::npos) << md.str();
  o.ipm_mode = "fast";
  EXPECT_THROW(RunQpBench(o), InputError);
}

TEST(QpBenchTest, DisagreementsAreSolvedPairsWithDifferentObjectives) {
  const auto record = [](const char* solver, bool solved, double f) {
    QpBenchRecord r;
    r.problem = "P";
    r.solver = solver;
    r.solved = solved;
    r.objective = f;
    return r;
  };
  // Within ε·max(1, |f|): no disagreement, also for large objectives.
  EXPECT_TRUE(FindQpBenchDisagreements(
                  {record("a", true, 1e6), record("b", true, 1e6 + 0.5)}, 1e-6)
                  .empty());
  // An unsolved record is never compared.
  EXPECT_TRUE(
      FindQpBenchDisagreements({record("a", true, 1.0), record("b", false, 2.0)}, 1e-6)
          .empty());
  const std::vector<QpBenchDisagreement> d = FindQpBenchDisagreements(
      {record("a", true, 1.0), record("b", true, 1.0 + 1e-3), record("c", true, 1.0)},
      1e-6);
  ASSERT_EQ(d.size(), 2u);
  EXPECT_EQ(d[0].solver_a, "a");
  EXPECT_EQ(d[0].solver_b, "b");
  EXPECT_EQ(d[0].objective_b, 1.0 + 1e-3);
  EXPECT_EQ(d[1].solver_a, "b");
  EXPECT_EQ(d[1].solver_b, "c");
}

// Two backends on the same small problems agree, and the run says so.
TEST(QpBenchTest, BackendsAgreeOnSmallProblems) {
  QpBenchOptions o;
  o.suite_dir = kMaros;
  o.solvers = {"active_set", "ipopt"};
  o.problems = {"HS21", "HS35"};
  const QpBenchReport report = RunQpBench(o);
  EXPECT_EQ(report.summary.at("active_set").solved, 2);
  EXPECT_EQ(report.summary.at("ipopt").solved, 2);
  EXPECT_TRUE(report.disagreements.empty());
  std::stringstream json;
  WriteQpBenchJson(report, json);
  EXPECT_TRUE(nlohmann::json::parse(json.str()).at("disagreements").empty());
}

// A run counts against the limit with its set-up: a backend that answers after the limit
// (its own deadline may cover the solve only) is not solved.
TEST(QpBenchTest, RunOverTheTimeLimitIsNotSolved) {
  QpBenchOptions o;
  o.suite_dir = kMaros;
  o.solvers = {"active_set"};
  o.problems = {"HS21"};
  o.time_limit_s = 1e-12;
  const QpBenchReport report = RunQpBench(o);
  ASSERT_EQ(report.results.size(), 1u);
  const QpBenchRecord& r = report.results[0];
  EXPECT_GT(r.time_s, o.time_limit_s);
  EXPECT_FALSE(r.solved);
  EXPECT_EQ(r.status, QpStatus::kTimeLimit) << r.message;
  EXPECT_EQ(report.summary.at("active_set").solved, 0);
}

// The iteration limit reaches the backends: one ADMM iteration cannot solve HS21 at 1e-6.
TEST(QpBenchTest, IterationLimitIsPassedOn) {
  QpBenchOptions o;
  o.suite_dir = kMaros;
  o.solvers = {"admm"};
  o.problems = {"HS21"};
  o.max_iterations = 1;
  const QpBenchReport report = RunQpBench(o);
  ASSERT_EQ(report.results.size(), 1u);
  EXPECT_EQ(report.results[0].status, QpStatus::kMaxIterations)
      << report.results[0].message;
  EXPECT_LE(report.results[0].iterations, 1);
  o.max_iterations = 0;
  EXPECT_THROW(RunQpBench(o), InputError);
}

// Repeated runs judge the same solution; a repeat below 1 is an input error.
TEST(QpBenchTest, RepeatedRunsGiveTheSameResult) {
  QpBenchOptions o;
  o.suite_dir = kMaros;
  o.solvers = {"active_set"};
  o.problems = {"HS21", "HS35"};
  const QpBenchReport once = RunQpBench(o);
  o.repeat = 5;
  const QpBenchReport five = RunQpBench(o);
  ASSERT_EQ(once.results.size(), 2u);
  ASSERT_EQ(five.results.size(), 2u);
  for (size_t k = 0; k < 2; ++k) {
    EXPECT_TRUE(five.results[k].solved) << five.results[k].message;
    EXPECT_EQ(five.results[k].objective, once.results[k].objective);
    EXPECT_EQ(five.results[k].iterations, once.results[k].iterations);
  }
  o.repeat = 0;
  EXPECT_THROW(RunQpBench(o), InputError);
}

TEST(QpBenchTest, UnknownSolverIsAnInputError) {
  QpBenchOptions o;
  o.suite_dir = kMaros;
  o.solvers = {"simplex"};
  EXPECT_THROW(RunQpBench(o), InputError);
}

TEST(QpBenchCommandTest, RunsAndWritesTheFile) {
  const std::filesystem::path out =
      std::filesystem::temp_directory_path() / "ampc_qp_bench_test" / "result.json";
  std::filesystem::create_directories(out.parent_path());  // a fresh machine has none
  std::filesystem::remove(out);
  std::string text;
  ASSERT_EQ(RunAmpcExe("qp-bench --suite " + kMaros.string() +
                           " --solvers ipopt --problems HS21,HS35 --tol 1e-6 "
                           "--time-limit 5 --out " +
                           out.string(),
                       &text),
            0)
      << text;
  EXPECT_NE(text.find("| ipopt | 2 | 2 |"), std::string::npos) << text;
  std::ifstream in(out);
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j.at("results").size(), 2u);
  EXPECT_EQ(j.at("time_limit_s").get<double>(), 5.0);
}

TEST(QpBenchCommandTest, BadUsageExitsTwoWithOneLine) {
  std::string text;
  const std::string out = " --out /tmp/ampc_qp_bench_never.json";
  EXPECT_EQ(RunAmpcExe("qp-bench" + out, &text), 2);  // --suite missing.
  EXPECT_EQ(RunAmpcExe("qp-bench --suite " + kMaros.string() + " --tol -1" + out, &text),
            2);
  EXPECT_NE(text.find("--tol"), std::string::npos) << text;
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 1) << text;
  EXPECT_EQ(
      RunAmpcExe("qp-bench --suite " + kMaros.string() + " --solvers nope" + out, &text),
      2);
  EXPECT_NE(text.find("nope"), std::string::npos) << text;
  EXPECT_EQ(
      RunAmpcExe("qp-bench --suite " + kMaros.string() + " --problems NOPE" + out, &text),
      2);
  EXPECT_EQ(RunAmpcExe("qp-bench --suite /no/such/dir" + out, &text), 2);
  // A bad problem file in the suite: one line naming the file.
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / "ampc_qp_bench_bad_suite";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "BROKEN.mat") << "not a mat file\n";
  EXPECT_EQ(RunAmpcExe("qp-bench --suite " + dir.string() + out, &text), 2);
  EXPECT_NE(text.find("BROKEN.mat"), std::string::npos) << text;
  EXPECT_FALSE(std::filesystem::exists("/tmp/ampc_qp_bench_never.json"));
}

}  // namespace
}  // namespace ampc
