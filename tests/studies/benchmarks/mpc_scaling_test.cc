// The MPC scaling study: the mass-chain generator (sizes, determinism, active bounds in
// the plan) and `ampc qp-bench --mpc-scaling` on a tiny grid (the JSON fields, every
// backend × formulation agreeing with the reference where solved, bad options).

#include "ampc/studies/benchmarks/mpc_scaling.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include "support/run_ampc.h"

#include "ampc/core/mpc/mpc_problem.h"
#include "ampc/solvers/ipm/ipm_solver.h"

namespace ampc {
namespace {

using ampc::testing::RunAmpcExe;

TEST(MassChainMpc, SizesAndDeterminism) {
  const MassChainMpc a = MakeMassChainMpc(8, 2, 20);
  EXPECT_NO_THROW(a.problem.Validate());
  EXPECT_NO_THROW(a.data.Validate(a.problem));
  EXPECT_EQ(a.problem.nx, 8);
  EXPECT_EQ(a.problem.nu, 2);
  EXPECT_EQ(a.problem.ny, 5);  // 4 positions and p_1 − p_2
  EXPECT_EQ(a.problem.Blocks().size(), 20u) << "no move blocking";
  const MassChainMpc b = MakeMassChainMpc(8, 2, 20);
  EXPECT_TRUE(a.data.models[0] == b.data.models[0]);
  EXPECT_EQ(a.data.y_ref, b.data.y_ref);
  // The discrete chain is stable (damped) and each force acts on one mass.
  const Eigen::MatrixXd& A = a.data.models[0].A;
  EXPECT_LT(A.eigenvalues().cwiseAbs().maxCoeff(), 1.0);
  EXPECT_GT(A.eigenvalues().cwiseAbs().maxCoeff(), 0.9);
  EXPECT_THROW(MakeMassChainMpc(5, 1, 10), std::invalid_argument);
  EXPECT_THROW(MakeMassChainMpc(4, 0, 10), std::invalid_argument);
  // More forces than masses: the extra ones on the masses again.
  EXPECT_NO_THROW(MakeMassChainMpc(4, 4, 10).problem.Validate());
}

TEST(MpcScalingCommand, TinyGridWritesAllFieldsAndAgreesWithTheReference) {
  const std::filesystem::path out =
      std::filesystem::temp_directory_path() / "ampc_mpc_scaling_test" / "s.json";
  std::filesystem::create_directories(out.parent_path());
  std::filesystem::remove(out);
  std::string text;
  ASSERT_EQ(RunAmpcExe("qp-bench --mpc-scaling --nx 4 --nu 1 --p 10,20 --tol 1e-9 "
                       "--quiet --out " +
                           out.string(),
                       &text),
            0)
      << text;
  EXPECT_NE(text.find("| 4 | 1 | 10 | active_set | condensed |"), std::string::npos)
      << text;
  std::ifstream in(out);
  const nlohmann::json j = nlohmann::json::parse(in);
  ASSERT_TRUE(j.contains("machine"));
  EXPECT_FALSE(j.at("machine").at("cpu").get<std::string>().empty());
  EXPECT_GE(j.at("machine").at("cores").get<int>(), 1);
  const nlohmann::json& results = j.at("results");
  // Per horizon: condensed × 4 backends, sparse × 3 (no dense-only active_set),
  // stagewise × 3 with ipm twice (kkt, riccati).
  ASSERT_EQ(results.size(), 2u * (4 + 3 + 4));
  std::set<std::string> combos;
  std::map<std::string, double> update_times;  // formulation/p → model_update_time_s
  int solved = 0, compared = 0;
  for (const nlohmann::json& r : results) {
    for (const char* key : {"nx", "nu", "p", "backend", "formulation", "engine", "status",
                            "iterations", "time_s", "time_per_iteration_s", "objective",
                            "max_deviation", "reference", "model_update_time_s"}) {
      EXPECT_TRUE(r.contains(key)) << key << " in " << r.dump();
    }
    // Timed per formulation before the backends ran: positive, one value per
    // formulation and horizon.
    ASSERT_TRUE(r.at("model_update_time_s").is_number()) << r.dump();
    EXPECT_GT(r.at("model_update_time_s").get<double>(), 0.0) << r.dump();
    const std::string point = r.at("formulation").get<std::string>() + "/" +
                              std::to_string(r.at("p").get<int>());
    const double update = r.at("model_update_time_s").get<double>();
    EXPECT_EQ(update_times.emplace(point, update).first->second, update) << r.dump();
    EXPECT_EQ(r.at("nx"), 4);
    EXPECT_EQ(r.at("nu"), 1);
    const std::string backend = r.at("backend");
    const std::string formulation = r.at("formulation");
    EXPECT_FALSE(backend == "active_set" && formulation != "condensed") << r.dump();
    if (r.at("p") == 10)
      combos.insert(backend + "/" + formulation + "/" +
                    r.at("engine").get<std::string>());
    EXPECT_EQ(r.at("reference"), "active_set/condensed") << "active_set solves these";
    if (r.at("status") == "solved") {
      ++solved;
      EXPECT_GT(r.at("time_s").get<double>(), 0.0);
      ASSERT_FALSE(r.at("max_deviation").is_null()) << r.dump();
      EXPECT_LE(r.at("max_deviation").get<double>(), 1e-5) << r.dump();
      ++compared;
    }
  }
  // The model-update timing left every builder at the point's own model: each
  // formulation's objective is that of a fresh build, solved here.
  const MassChainMpc mc = MakeMassChainMpc(4, 1, 10);
  for (const MpcFormulation f : {MpcFormulation::kCondensed, MpcFormulation::kSparse,
                                 MpcFormulation::kStagewise}) {
    const std::unique_ptr<MpcQpBuilder> builder = MakeMpcQpBuilder(f);
    builder->Setup(mc.problem, mc.data);
    QpSettings settings;
    settings.eps_abs = 1e-9;
    const QpResult fresh = MakeQpSolver("ipm")->Solve(builder->qp(), settings);
    ASSERT_EQ(fresh.status, QpStatus::kSolved);
    const double objective = builder->qp().Objective(fresh.x);
    int checked = 0;
    for (const nlohmann::json& r : results) {
      if (r.at("p") != 10 || r.at("backend") != "ipm" ||
          r.at("formulation") != std::string(to_string(f)))
        continue;
      EXPECT_NEAR(r.at("objective").get<double>(), objective,
                  1e-6 * (1.0 + std::abs(objective)))
          << r.dump();
      ++checked;
    }
    EXPECT_GE(checked, 1) << to_string(f);
  }
  EXPECT_TRUE(combos.count("ipm/stagewise/kkt") == 1 &&
              combos.count("ipm/stagewise/riccati") == 1);
  EXPECT_EQ(combos.size(), 11u);
  // active_set, ipm and ipopt solve all of them at least (admm may stop at its limit).
  EXPECT_GE(solved, 2 * 8);
  EXPECT_EQ(compared, solved);
}

TEST(MpcScalingCommand, BadOptionsExitTwoWithOneLine) {
  std::string text;
  const std::string out = " --out /tmp/ampc_mpc_scaling_never.json";
  EXPECT_EQ(RunAmpcExe("qp-bench --mpc-scaling --nx 3" + out, &text), 2);
  EXPECT_NE(text.find("--nx"), std::string::npos) << text;
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 1) << text;
  EXPECT_EQ(RunAmpcExe("qp-bench --mpc-scaling --p 0" + out, &text), 2);
  EXPECT_NE(text.find("--p"), std::string::npos) << text;
  EXPECT_EQ(RunAmpcExe("qp-bench --mpc-scaling --suite /tmp" + out, &text), 2);
  EXPECT_NE(text.find("--suite"), std::string::npos) << text;
  EXPECT_EQ(RunAmpcExe("qp-bench --nx 4" + out, &text), 2);
  EXPECT_NE(text.find("--mpc-scaling"), std::string::npos) << text;
  EXPECT_EQ(RunAmpcExe("qp-bench --mpc-scaling --nx 4 --solvers nope" + out, &text), 2);
  EXPECT_NE(text.find("nope"), std::string::npos) << text;
  EXPECT_FALSE(std::filesystem::exists("/tmp/ampc_mpc_scaling_never.json"));
}

// The ipm backend's Riccati engine in speed mode (IpmMode::kSpeed) on the scaling
// family at nx = 16 (the points of bench/ipm_engines_bench.cc's BM_IpmRiccatiModes,
// p = 50): no Ruiz pass and no residual of K computed, the iterations and objective
// (to 1e-9 relative) of robust mode.
TEST(MassChainMpc, RiccatiSpeedModeMatchesRobustModeOnTheScalingFamily) {
  for (int nu : {1, 2, 4}) {
    SCOPED_TRACE("nu " + std::to_string(nu));
    const MassChainMpc mc = MakeMassChainMpc(16, nu, 50);
    const std::unique_ptr<MpcQpBuilder> builder =
        MakeMpcQpBuilder(MpcFormulation::kStagewise);
    builder->Setup(mc.problem, mc.data);
    QpResult r[2];
    int residuals[2] = {0, 0};
    int passes[2] = {-1, -1};
    for (int speed = 0; speed < 2; ++speed) {
      QpSettings s;
      s.warm_start = false;
      s.ipm.engine = IpmEngine::kRiccati;
      s.ipm.mode = speed == 1 ? IpmMode::kSpeed : IpmMode::kRobust;
      IpmSolver ipm;
      r[speed] = ipm.Solve(builder->qp(), s);
      ASSERT_EQ(r[speed].status, QpStatus::kSolved) << r[speed].message;
      ASSERT_TRUE(ipm.uses_riccati());
      residuals[speed] = ipm.profile().residuals;
      passes[speed] = ipm.profile().scaling_passes;
    }
    EXPECT_GT(residuals[0], 0);
    EXPECT_EQ(residuals[1], 0);
    EXPECT_EQ(passes[0], QpSettings{}.ipm.scaling_iterations);
    EXPECT_EQ(passes[1], 0);
    EXPECT_EQ(r[1].iterations, r[0].iterations);
    EXPECT_NEAR(r[1].objective, r[0].objective, 1e-9 * std::abs(r[0].objective));
    // Unscaled, the iterates differ from robust mode's within the tolerance (x by up
    // to 2e-4 at nu = 2), the objective by less than 1e-9 relative: speed mode's
    // answer meets the tolerance on the QP itself.
    EXPECT_LE(r[1].primal_residual, QpSettings{}.eps_abs);
    EXPECT_LE(r[1].dual_residual, QpSettings{}.eps_abs);
  }
}

}  // namespace
}  // namespace ampc
