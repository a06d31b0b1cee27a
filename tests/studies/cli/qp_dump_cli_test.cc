// `--dump-qps DIR --dump-steps N` on `ampc simulate` and `ampc study`: the MPC's QPs as
// .mat files in the layout of data/README.md, read back exactly, and `ampc qp-bench
// --suite DIR` solving them with every backend, the objectives agreeing.

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/run_ampc.h"

#include "ampc/solvers/qp/qp_mat_file.h"
#include "ampc/solvers/qp/qp_solver.h"

namespace {

namespace fs = std::filesystem;
using ampc::testing::RunAmpcExe;

fs::path FreshDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / "ampc_qp_dump_test" / name;
  fs::remove_all(dir);
  fs::create_directories(dir.parent_path());
  return dir;
}

std::vector<fs::path> MatFiles(const fs::path& dir) {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir)) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

TEST(QpDumpCliTest, SimulateDumpsFiveQpsThatEveryBackendSolvesAlike) {
  const fs::path dir = FreshDir("simulate");
  const fs::path trace = dir.parent_path() / "simulate_trace.csv";
  std::string log;
  ASSERT_EQ(
      RunAmpcExe("simulate --plant rigid --controller ampc_lqg --duration 1 "
                 "--dump-qps " +
                     dir.string() + " --dump-steps 5 --quiet --out " + trace.string(),
                 &log),
      0)
      << log;
  const std::vector<fs::path> files = MatFiles(dir);
  ASSERT_EQ(files.size(), 5u);
  EXPECT_EQ(files.front().filename(), "ampc_lqg_step000000.mat");
  EXPECT_EQ(files.back().filename(), "ampc_lqg_step000004.mat");
  for (const fs::path& f : files) {
    const ampc::QpProblem qp = ampc::ReadQpMatFile(f);
    EXPECT_GT(qp.n(), 0) << f;
    EXPECT_GT(qp.m(), 0) << f;
    EXPECT_EQ(ampc::ValidateQpData(qp), "") << f;
  }

  const fs::path result = dir.parent_path() / "simulate_bench.json";
  ASSERT_EQ(RunAmpcExe("qp-bench --suite " + dir.string() + " --tol 1e-6 --quiet --out " +
                           result.string(),
                       &log),
            0)
      << log;
  std::ifstream in(result);
  const nlohmann::json j = nlohmann::json::parse(in);
  std::set<std::string> solvers;
  for (const ampc::QpSolverInfo& info : ampc::ListQpSolvers()) {
    if (info.available) solvers.insert(info.id);
  }
  ASSERT_GE(solvers.size(), 2u) << "at least two backends to compare";
  EXPECT_EQ(j.at("results").size(), 5u * solvers.size());
  for (const std::string& s : solvers) {
    EXPECT_EQ(j.at("summary").at(s).at("solved").get<int>(), 5) << s << "\n" << log;
  }
  EXPECT_TRUE(j.at("disagreements").empty()) << j.at("disagreements").dump();
  // The objectives agree to the tolerance, problem by problem.
  for (const fs::path& f : files) {
    std::vector<double> objectives;
    for (const auto& r : j.at("results")) {
      if (r.at("problem").get<std::string>() == f.stem().string()) {
        objectives.push_back(r.at("objective").get<double>());
      }
    }
    ASSERT_EQ(objectives.size(), solvers.size()) << f;
    const auto [lo, hi] = std::minmax_element(objectives.begin(), objectives.end());
    EXPECT_LE(*hi - *lo, 1e-6 * std::max(1.0, std::abs(*hi))) << f;
  }
}

TEST(QpDumpCliTest, StudyDumpsEveryKthStepOfEachMpcController) {
  const fs::path dir = FreshDir("study");
  const fs::path out = dir.parent_path() / "study_out";
  fs::remove_all(out);
  const fs::path config = dir.parent_path() / "short_study.yaml";
  {
    std::ofstream c(config);
    c << "scenario: {duration: 0.5, plant: rigid}\n"
         "controllers: [pid_pid, ampc_lqg, mpc_lqg]\n";
  }
  std::string log;
  ASSERT_EQ(
      RunAmpcExe("study paper --config " + config.string() +
                     " --no-figures "
                     "--dump-qps " +
                     dir.string() + " --dump-steps 3 --dump-every 10 --quiet --out " +
                     out.string(),
                 &log),
      0)
      << log;
  std::vector<std::string> names;
  for (const fs::path& f : MatFiles(dir)) names.push_back(f.filename().string());
  const std::vector<std::string> expected = {
      "ampc_lqg_step000000.mat", "ampc_lqg_step000010.mat", "ampc_lqg_step000020.mat",
      "mpc_lqg_step000000.mat",  "mpc_lqg_step000010.mat",  "mpc_lqg_step000020.mat"};
  EXPECT_EQ(names, expected);
}

TEST(QpDumpCliTest, BadDumpOptionsExitTwo) {
  const fs::path dir = FreshDir("bad");
  const fs::path trace = dir.parent_path() / "bad_trace.csv";
  std::string log;
  // A folder holding other files is never replaced.
  fs::create_directories(dir);
  std::ofstream(dir / "keep.txt") << "x";
  EXPECT_EQ(RunAmpcExe("simulate --plant rigid --controller ampc_lqg --duration 0.1 "
                       "--dump-qps " +
                           dir.string() + " --out " + trace.string(),
                       &log),
            2)
      << log;
  EXPECT_TRUE(fs::exists(dir / "keep.txt"));
  EXPECT_FALSE(fs::exists(trace)) << "checked before the run";
  EXPECT_EQ(RunAmpcExe("simulate --plant rigid --controller ampc_lqg --duration 0.1 "
                       "--dump-steps 3 --out " +
                           trace.string(),
                       &log),
            2)
      << "--dump-steps needs --dump-qps: " << log;
  EXPECT_EQ(
      RunAmpcExe("simulate --plant rigid --torque 0 --duration 0.1 --dump-qps " +
                     (dir.parent_path() / "open").string() + " --out " + trace.string(),
                 &log),
      2)
      << "open loop has no QP: " << log;
  EXPECT_NE(log.find("--dump-qps"), std::string::npos) << log;
}

}  // namespace
