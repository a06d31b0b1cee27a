// The condensed, sparse and stage-wise MPC builders: the QP objective equals the MPC
// cost by simulation (manufactured trajectories), the formulations give the same plan
// (test-only KKT solve without inequalities; every registry backend with active
// constraints, Δu and output bounds, soft bounds and move blocking), in-place updates
// equal a fresh set-up, warm-start shifts, the stage structure, validation.

#include <memory>
#include <random>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "ampc/core/mpc/mpc_condensed.h"
#include "ampc/core/mpc/mpc_problem.h"
#include "ampc/core/mpc/mpc_sparse.h"
#include "ampc/core/mpc/mpc_stagewise.h"
#include "ampc/solvers/qp/qp_solver.h"
#include "ampc/solvers/qp/stage_qp.h"
#include "support/mpc_test_util.h"

namespace ampc {
namespace {

using testing::AllFormulations;
using testing::RandomMatrix;
using testing::RandomStage;
using testing::SimulateCost;
using testing::SolveEqualityQp;

struct Case {
  MpcProblem problem;
  MpcStepData data;
};

// A random problem: nx 3, nu 2, nv 1, ny 2, p 8, blocks {1, 2, 5}, per-stage weights;
// `ltv` gives one model per stage; `constrained` adds bounds on u, Δu and y (y_max
// of output 0 soft).
Case MakeCase(unsigned seed, bool ltv, bool constrained) {
  std::mt19937 rng(seed);
  Case c;
  MpcProblem& pr = c.problem;
  pr.nx = 3;
  pr.nu = 2;
  pr.nv = 1;
  pr.ny = 2;
  pr.prediction_horizon = 8;
  pr.move_blocks = {1, 2, 5};
  pr.output_weight = RandomMatrix(&rng, 2, 8).cwiseAbs().array() + 0.5;
  pr.input_weight = RandomMatrix(&rng, 2, 1, 0.2).cwiseAbs();
  pr.input_rate_weight = RandomMatrix(&rng, 2, 8, 0.3).cwiseAbs().array() + 0.1;
  if (constrained) {
    pr.u_min = Eigen::Vector2d(-0.6, -0.5);
    pr.u_max = Eigen::Vector2d(0.5, 0.6);
    pr.du_min = Eigen::Vector2d(-0.3, -std::numeric_limits<double>::infinity());
    pr.du_max = Eigen::Vector2d(0.3, std::numeric_limits<double>::infinity());
    pr.y_min = Eigen::Vector2d(-1.0, -20.0);
    pr.y_max = Eigen::Vector2d(0.4, 20.0);
    pr.y_max_soft = {true, false};
    pr.y_min_soft = {true, false};
    pr.slack_weight = 1e3;
  }
  MpcStepData& d = c.data;
  const int n_models = ltv ? 8 : 1;
  for (int i = 0; i < n_models; ++i) d.models.push_back(RandomStage(&rng, 3, 2, 1, 2));
  d.x0 = RandomMatrix(&rng, 3, 1);
  d.u_prev = RandomMatrix(&rng, 2, 1, 0.1);
  d.y_ref = RandomMatrix(&rng, 2, 8, 0.5);
  d.u_ref = RandomMatrix(&rng, 2, 1, 0.1);
  d.v = RandomMatrix(&rng, 1, 9, 0.5);
  return c;
}

// u trajectory (nu × p) of a condensed z.
Eigen::MatrixXd CondensedInputs(const MpcProblem& pr, const MpcStepData& d,
                                const Eigen::VectorXd& z) {
  const std::vector<int> blocks = pr.Blocks();
  Eigen::MatrixXd u(pr.nu, pr.prediction_horizon);
  Eigen::VectorXd cur = d.u_prev;
  int i = 0;
  for (std::size_t b = 0; b < blocks.size(); ++b) {
    cur += z.segment(b * pr.nu, pr.nu);
    for (int k = 0; k < blocks[b]; ++k) u.col(i++) = cur;
  }
  return u;
}

TEST(MpcCondensed, ObjectiveEqualsSimulatedCost) {
  for (bool ltv : {false, true}) {
    Case c = MakeCase(1, ltv, true);
    CondensedMpcBuilder b;
    b.Setup(c.problem, c.data);
    std::mt19937 rng(7);
    for (int trial = 0; trial < 5; ++trial) {
      Eigen::VectorXd z = RandomMatrix(&rng, b.qp().n(), 1);
      z.tail(b.num_slacks()) = z.tail(b.num_slacks()).cwiseAbs();
      const Eigen::MatrixXd u = CondensedInputs(c.problem, c.data, z);
      Eigen::MatrixXd y;
      const double J = SimulateCost(c.problem, c.data, u, z.tail(b.num_slacks()), &y);
      EXPECT_NEAR(b.qp().Objective(z), J, 1e-9 * (1.0 + std::abs(J))) << "ltv " << ltv;
      MpcPlan plan;
      b.ExtractPlan(z, &plan);
      EXPECT_LT((plan.u - u).cwiseAbs().maxCoeff(), 1e-12);
      EXPECT_LT((plan.y - y).cwiseAbs().maxCoeff(), 1e-10);
      EXPECT_NEAR(plan.cost, J, 1e-9 * (1.0 + std::abs(J)));
    }
  }
}

TEST(MpcSparse, ObjectiveEqualsSimulatedCostAndDynamicsRowsHold) {
  for (bool ltv : {false, true}) {
    Case c = MakeCase(2, ltv, true);
    SparseMpcBuilder b;
    b.Setup(c.problem, c.data);
    const MpcProblem& pr = c.problem;
    std::mt19937 rng(8);
    const std::vector<int> blocks = pr.Blocks();
    for (int trial = 0; trial < 5; ++trial) {
      // A dynamically consistent z: random block inputs, states by simulation.
      Eigen::VectorXd z = Eigen::VectorXd::Zero(b.qp().n());
      Eigen::MatrixXd u(pr.nu, pr.prediction_horizon);
      int i = 0;
      for (std::size_t k = 0; k < blocks.size(); ++k) {
        const Eigen::VectorXd ub = RandomMatrix(&rng, pr.nu, 1);
        z.segment(b.input_offset(static_cast<int>(k)), pr.nu) = ub;
        for (int s = 0; s < blocks[k]; ++s) u.col(i++) = ub;
      }
      Eigen::VectorXd x = c.data.x0;
      for (int s = 0; s < pr.prediction_horizon; ++s) {
        const MpcStageModel& m =
            c.data.models.size() == 1 ? c.data.models[0] : c.data.models[s];
        x = m.A * x + m.Bu * u.col(s) + m.Bv * c.data.v.col(s);
        z.segment(b.state_offset(s), pr.nx) = x;
      }
      const Eigen::VectorXd ax = b.qp().A.ToDense() * z;
      const int n_dyn = pr.nx * pr.prediction_horizon;
      EXPECT_LT((ax.head(n_dyn) - b.qp().l.head(n_dyn)).cwiseAbs().maxCoeff(), 1e-12);
      EXPECT_EQ(b.qp().l.head(n_dyn), b.qp().u.head(n_dyn));
      Eigen::MatrixXd y;
      const Eigen::VectorXd slack = Eigen::VectorXd::Zero(b.num_slacks());
      const double J = SimulateCost(pr, c.data, u, slack, &y);
      EXPECT_NEAR(b.qp().Objective(z), J, 1e-9 * (1.0 + std::abs(J)));
      MpcPlan plan;
      b.ExtractPlan(z, &plan);
      EXPECT_LT((plan.u - u).cwiseAbs().maxCoeff(), 1e-12);
      EXPECT_LT((plan.y - y).cwiseAbs().maxCoeff(), 1e-10);
    }
  }
}

TEST(MpcStagewise, ObjectiveEqualsSimulatedCostAndDynamicsRowsHold) {
  for (bool ltv : {false, true}) {
    Case c = MakeCase(2, ltv, true);
    StagewiseMpcBuilder b;
    b.Setup(c.problem, c.data);
    const MpcProblem& pr = c.problem;
    const int p = pr.prediction_horizon, nx = pr.nx, nu = pr.nu;
    ASSERT_TRUE(b.qp().stages != nullptr);
    const QpStageStructure& st = *b.qp().stages;
    EXPECT_EQ(st.Validate(b.qp().n(), b.qp().m()), "");
    EXPECT_EQ(st.num_stages(), p + 1);
    std::mt19937 rng(8);
    const std::vector<int> blocks = pr.Blocks();
    for (int trial = 0; trial < 5; ++trial) {
      // A dynamically consistent z: random block inputs, x̃_k = [x_k; u_{k−1}].
      Eigen::VectorXd z = Eigen::VectorXd::Zero(b.qp().n());
      Eigen::MatrixXd u(nu, p);
      int i = 0;
      for (std::size_t k = 0; k < blocks.size(); ++k) {
        const Eigen::VectorXd ub = RandomMatrix(&rng, nu, 1);
        z.segment(b.input_offset(static_cast<int>(k)), nu) = ub;
        for (int s = 0; s < blocks[k]; ++s) u.col(i++) = ub;
      }
      Eigen::VectorXd x = c.data.x0;
      for (int s = 0; s < p; ++s) {
        const MpcStageModel& m =
            c.data.models.size() == 1 ? c.data.models[0] : c.data.models[s];
        x = m.A * x + m.Bu * u.col(s) + m.Bv * c.data.v.col(s);
        z.segment(b.state_offset(s + 1), nx) = x;
        z.segment(b.state_offset(s + 1) + nx, nu) = u.col(s);
      }
      const Eigen::VectorXd ax = b.qp().A.ToDense() * z;
      for (int k = 0; k < p; ++k) {
        const int r0 = st.dynamics_row[k];
        EXPECT_LT((ax.segment(r0, nx + nu) - b.qp().l.segment(r0, nx + nu))
                      .cwiseAbs()
                      .maxCoeff(),
                  1e-12)
            << "stage " << k;
        EXPECT_EQ(b.qp().l.segment(r0, nx + nu), b.qp().u.segment(r0, nx + nu));
      }
      Eigen::MatrixXd y;
      const Eigen::VectorXd slack = Eigen::VectorXd::Zero(b.num_slacks());
      const double J = SimulateCost(pr, c.data, u, slack, &y);
      EXPECT_NEAR(b.qp().Objective(z), J, 1e-9 * (1.0 + std::abs(J)));
      MpcPlan plan;
      b.ExtractPlan(z, &plan);
      EXPECT_LT((plan.u - u).cwiseAbs().maxCoeff(), 1e-12);
      EXPECT_LT((plan.y - y).cwiseAbs().maxCoeff(), 1e-10);
      EXPECT_NEAR(plan.cost, J, 1e-9 * (1.0 + std::abs(J)));
    }
  }
}

TEST(MpcStagewise, EveryRowStaysInsideOneStage) {
  // The structure's promise: a stage's bound and general rows touch only its own
  // variables, its dynamics rows also x̃ of the next stage.
  Case c = MakeCase(4, true, true);
  StagewiseMpcBuilder b;
  b.Setup(c.problem, c.data);
  const QpStageStructure& st = *b.qp().stages;
  const int stages = st.num_stages();
  std::vector<int> var_stage(b.qp().n(), -1), row_stage(b.qp().m(), -1);
  std::vector<char> dynamics(b.qp().m(), 0);
  for (int k = 0; k < stages; ++k) {
    for (int i = 0; i < st.nx[k]; ++i) var_stage[st.x_offset[k] + i] = k;
    for (int i = 0; i < st.nu[k]; ++i) var_stage[st.u_offset[k] + i] = k;
    for (int r = 0; r < st.num_bound_rows[k]; ++r) row_stage[st.bound_row[k] + r] = k;
    for (int r = 0; r < st.num_general_rows[k]; ++r) row_stage[st.general_row[k] + r] = k;
    if (k + 1 < stages) {
      for (int r = 0; r < st.nx[k + 1]; ++r) {
        row_stage[st.dynamics_row[k] + r] = k;
        dynamics[st.dynamics_row[k] + r] = 1;
      }
    }
  }
  const SparseMatrixd& A = b.qp().A.sparse();
  int entries = 0;
  for (int col = 0; col < A.outerSize(); ++col) {
    for (SparseMatrixd::InnerIterator it(A, col); it; ++it) {
      const int k = row_stage[it.row()], j = var_stage[col];
      EXPECT_TRUE(j == k || (dynamics[it.row()] != 0 && j == k + 1))
          << "row " << it.row() << " (stage " << k << ") meets a variable of stage " << j;
      ++entries;
    }
  }
  EXPECT_GT(entries, 0);
  // Move blocking {1, 2, 5}: inputs only where a block starts, the per-constraint slacks
  // of output 0 (soft) on every stage.
  EXPECT_EQ(st.nu[0], 2 + 1);
  EXPECT_EQ(st.nu[1], 2 + 1);
  EXPECT_EQ(st.nu[2], 0 + 1);
  EXPECT_EQ(st.nu[3], 2 + 1);
  EXPECT_EQ(st.nu[8], 0);
  EXPECT_EQ(b.num_slacks(), 8);
}

TEST(MpcStagewise, SharedSlackModesAreRefusedByName) {
  Case c = MakeCase(5, false, true);
  for (MpcSlackMode mode : {MpcSlackMode::kPerOutput, MpcSlackMode::kSingle}) {
    c.problem.slack_mode = mode;
    StagewiseMpcBuilder b;
    EXPECT_THAT([&] { b.Setup(c.problem, c.data); },
                ::testing::ThrowsMessage<std::invalid_argument>(
                    ::testing::HasSubstr("StagewiseMpcBuilder: slack_mode")));
  }
  // Without soft bounds the mode is irrelevant, and accepted.
  Case hard = MakeCase(5, false, true);
  hard.problem.y_min_soft.clear();
  hard.problem.y_max_soft.clear();
  hard.problem.slack_mode = MpcSlackMode::kSingle;
  StagewiseMpcBuilder b;
  EXPECT_NO_THROW(b.Setup(hard.problem, hard.data));
  EXPECT_EQ(b.num_slacks(), 0);
}

TEST(MpcBuilders, OutputBoundRowsMatchPredictions) {
  // For the plan of a random z, each output row's slack-free value minus its bound
  // equals y − y_max (upper) or y − y_min (lower), in both formulations.
  Case c = MakeCase(3, true, true);
  CondensedMpcBuilder cb;
  cb.Setup(c.problem, c.data);
  std::mt19937 rng(9);
  Eigen::VectorXd z = RandomMatrix(&rng, cb.qp().n(), 1);
  z.tail(cb.num_slacks()).setZero();
  MpcPlan plan;
  cb.ExtractPlan(z, &plan);
  const Eigen::VectorXd az = cb.qp().A.ToDense() * z;
  int checked = 0;
  // Row order: u rows, Δu rows, y rows (stage-major: lower then upper per output), ε.
  const int nu_rows = 3 * 2, ndu_rows = 3 * 1;
  int row = nu_rows + ndu_rows;
  for (int i = 0; i < 8; ++i) {
    for (int j = 0; j < 2; ++j) {
      EXPECT_NEAR(az(row) - cb.qp().l(row), plan.y(j, i) - c.problem.y_min(j), 1e-10);
      ++row;
      EXPECT_NEAR(az(row) - cb.qp().u(row), plan.y(j, i) - c.problem.y_max(j), 1e-10);
      ++row;
      checked += 2;
    }
  }
  EXPECT_EQ(checked, 32);
  EXPECT_EQ(row + cb.num_slacks(), cb.qp().m());
}

TEST(MpcBuilders, CondensedAndSparseAgreeWithoutInequalities) {
  // Test-only KKT solve: no bounds, so the only finite rows are the sparse dynamics.
  for (bool ltv : {false, true}) {
    for (unsigned seed : {11u, 12u, 13u}) {
      Case c = MakeCase(seed, ltv, false);
      CondensedMpcBuilder cb;
      SparseMpcBuilder sb;
      StagewiseMpcBuilder wb;
      cb.Setup(c.problem, c.data);
      sb.Setup(c.problem, c.data);
      wb.Setup(c.problem, c.data);
      MpcPlan pc, ps, pw;
      cb.ExtractPlan(SolveEqualityQp(cb.qp()), &pc);
      sb.ExtractPlan(SolveEqualityQp(sb.qp()), &ps);
      wb.ExtractPlan(SolveEqualityQp(wb.qp()), &pw);
      for (const MpcPlan* other : {&ps, &pw}) {
        EXPECT_LT((pc.u - other->u).cwiseAbs().maxCoeff(), 1e-8) << "ltv " << ltv;
        EXPECT_LT((pc.du - other->du).cwiseAbs().maxCoeff(), 1e-8);
        EXPECT_LT((pc.y - other->y).cwiseAbs().maxCoeff(), 1e-8);
        EXPECT_NEAR(pc.cost, other->cost, 1e-8 * (1.0 + std::abs(pc.cost)));
      }
      // Optimality: the condensed gradient vanishes at the solution.
      const Eigen::VectorXd zc = SolveEqualityQp(cb.qp());
      const Eigen::VectorXd g = cb.qp().P.dense() * zc + cb.qp().q;
      EXPECT_LT(g.cwiseAbs().maxCoeff(), 1e-9);
    }
  }
}

TEST(MpcBuilders, UpdateEqualsFreshSetup) {
  for (bool ltv : {false, true}) {
    Case a = MakeCase(21, ltv, true);
    Case b = MakeCase(22, ltv, true);
    for (MpcFormulation f : AllFormulations()) {
      std::unique_ptr<MpcQpBuilder> updated = MakeMpcQpBuilder(f);
      std::unique_ptr<MpcQpBuilder> fresh = MakeMpcQpBuilder(f);
      updated->Setup(a.problem, a.data);
      EXPECT_FALSE(updated->Update(a.data)) << "same models: no matrix change";
      EXPECT_TRUE(updated->Update(b.data));
      fresh->Setup(a.problem, b.data);
      const QpProblem& u = updated->qp();
      const QpProblem& r = fresh->qp();
      EXPECT_EQ(u.P.ToDense(), r.P.ToDense()) << to_string(f);
      EXPECT_EQ(u.A.ToDense(), r.A.ToDense());
      EXPECT_EQ(u.q, r.q);
      EXPECT_EQ(u.l, r.l);
      EXPECT_EQ(u.u, r.u);
      EXPECT_EQ(u.r, r.r);
      if (!u.P.is_dense()) {
        EXPECT_EQ(u.P.sparse().nonZeros(), r.P.sparse().nonZeros());
        EXPECT_EQ(u.A.sparse().nonZeros(), r.A.sparse().nonZeros());
      }
      EXPECT_EQ(u.stages != nullptr, f == MpcFormulation::kStagewise);
      if (u.stages != nullptr) {
        EXPECT_EQ(u.stages->x_offset, r.stages->x_offset);
        EXPECT_EQ(u.stages->general_row, r.stages->general_row);
        EXPECT_EQ(u.stages->dynamics_row, r.stages->dynamics_row);
      }
    }
  }
}

TEST(MpcBuilders, ShiftMovesPlanOneStage) {
  // p = 4 with unit blocks (m = p): the shifted z is the plan one stage later.
  std::mt19937 rng(5);
  MpcProblem pr;
  pr.nx = 2;
  pr.nu = 1;
  pr.ny = 1;
  pr.prediction_horizon = 4;
  pr.control_horizon = 4;
  pr.output_weight = Eigen::MatrixXd::Ones(1, 1);
  pr.input_rate_weight = Eigen::MatrixXd::Ones(1, 1);
  MpcStepData d;
  d.models.push_back(RandomStage(&rng, 2, 1, 0, 1));
  d.x0 = Eigen::Vector2d(1.0, -1.0);
  d.u_prev = Eigen::VectorXd::Zero(1);
  d.y_ref = Eigen::MatrixXd::Zero(1, 1);
  CondensedMpcBuilder cb;
  cb.Setup(pr, d);
  const Eigen::VectorXd z = Eigen::Vector4d(1, 2, 3, 4);
  Eigen::VectorXd zn, yn;
  cb.ShiftSolution(z, Eigen::VectorXd(), &zn, &yn);
  EXPECT_EQ(zn, Eigen::Vector4d(2, 3, 4, 0));
  EXPECT_EQ(yn.size(), 0);
  SparseMpcBuilder sb;
  sb.Setup(pr, d);
  Eigen::VectorXd zs(sb.qp().n());
  for (int k = 0; k < zs.size(); ++k) zs(k) = k;
  sb.ShiftSolution(zs, Eigen::VectorXd::LinSpaced(sb.qp().m(), 0, sb.qp().m() - 1), &zn,
                   &yn);
  for (int i = 0; i < 4; ++i) {
    const int src = std::min(i + 1, 3);
    EXPECT_EQ(zn(sb.input_offset(i)), zs(sb.input_offset(src)));
    EXPECT_EQ(zn.segment(sb.state_offset(i), 2), zs.segment(sb.state_offset(src), 2));
    EXPECT_EQ(yn.segment(2 * i, 2), Eigen::Vector2d(2 * src, 2 * src + 1));
  }
  StagewiseMpcBuilder wb;
  wb.Setup(pr, d);
  Eigen::VectorXd zw(wb.qp().n());
  for (int k = 0; k < zw.size(); ++k) zw(k) = k;
  const Eigen::VectorXd yw = Eigen::VectorXd::LinSpaced(wb.qp().m(), 0, wb.qp().m() - 1);
  wb.ShiftSolution(zw, yw, &zn, &yn);
  const QpStageStructure& st = *wb.qp().stages;
  for (int i = 0; i < 4; ++i) {
    const int src = std::min(i + 1, 3);
    EXPECT_EQ(zn(wb.input_offset(i)), zw(wb.input_offset(src)));
    // x̃_{i+1} = [x_{i+1}; u_i] takes x̃_{i+2}; its dynamics rows those one stage on.
    const int xs = std::min(i + 2, 4);
    EXPECT_EQ(zn.segment(wb.state_offset(i + 1), 3), zw.segment(wb.state_offset(xs), 3));
    EXPECT_EQ(yn.segment(st.dynamics_row[i], 3), yw.segment(st.dynamics_row[src], 3));
  }
}

TEST(MpcProblemValidate, NamesTheBadField) {
  Case c = MakeCase(1, false, true);
  using ::testing::HasSubstr;
  const auto expect_throw = [](const MpcProblem& pr, const char* what) {
    try {
      pr.Validate();
      ADD_FAILURE() << "no throw, expected " << what;
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(e.what(), HasSubstr(what));
    }
  };
  MpcProblem pr = c.problem;
  pr.move_blocks = {1, 2, 4};
  expect_throw(pr, "move_blocks sum to 7, expected prediction_horizon = 8");
  pr = c.problem;
  pr.move_blocks.clear();
  pr.control_horizon = 9;
  expect_throw(pr, "control_horizon 9");
  pr = c.problem;
  pr.output_weight = Eigen::MatrixXd::Ones(3, 1);
  expect_throw(pr, "output_weight is 3×1, expected 2×1 or 2×8");
  pr = c.problem;
  pr.input_rate_weight(0, 0) = -1.0;
  expect_throw(pr, "input_rate_weight must be finite and >= 0");
  pr = c.problem;
  pr.y_min(1) = 25.0;
  expect_throw(pr, "y_min(1) > y_max(1)");
  pr = c.problem;
  pr.slack_weight = 0.0;
  expect_throw(pr, "slack_weight");
  pr = c.problem;
  pr.y_max_soft = {true};
  expect_throw(pr, "y_max_soft has size 1, expected 2");

  MpcStepData d = c.data;
  d.models[0].Bu = Eigen::MatrixXd::Zero(3, 3);
  EXPECT_THAT([&] { d.Validate(c.problem); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("models[0]: Bu is 3×3, expected 3×2")));
  d = c.data;
  d.y_ref = Eigen::MatrixXd::Zero(2, 5);
  EXPECT_THAT([&] { d.Validate(c.problem); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  HasSubstr("y_ref is 2×5, expected 2×1 or 2×8")));
  CondensedMpcBuilder b;
  EXPECT_THROW(b.Update(c.data), std::invalid_argument);
  b.Setup(c.problem, c.data);
  d = c.data;
  d.models.assign(8, c.data.models[0]);
  EXPECT_THROW(b.Update(d), std::invalid_argument);  // 8 models, set up with 1
}

// Through every registry backend: random LTI/LTV problems with active constraints give
// the same moves in the three formulations to 1e-8.
class MpcBackendAgreement : public ::testing::TestWithParam<const char*> {};

TEST_P(MpcBackendAgreement, AllFormulationsGiveTheSameMoves) {
  const std::string id = GetParam();
  bool available = false;
  for (const QpSolverInfo& info : ListQpSolvers())
    available |= info.id == id && info.available;
  ASSERT_TRUE(available) << "backend '" << id << "' is listed for the MPC tests but not "
                         << "available in this build";
  QpSettings settings = QpSettings::HighAccuracy();
  settings.eps_abs = 1e-9;
  int active_total = 0;
  int admm_limited = 0;
  for (bool ltv : {false, true}) {
    for (unsigned seed : {31u, 32u, 33u, 34u}) {
      Case c = MakeCase(seed, ltv, true);
      c.data.x0 *= 3.0;  // push the outputs onto their bounds
      MpcPlan plans[3];
      bool limited[3] = {false, false, false};
      for (MpcFormulation f : AllFormulations()) {
        std::unique_ptr<MpcQpBuilder> b = MakeMpcQpBuilder(f);
        b->Setup(c.problem, c.data);
        std::unique_ptr<QpSolver> solver = MakeQpSolver(id);
        const QpResult res = solver->Solve(b->qp(), settings);
        // admm on the stage-wise QP (output rows through the dynamics, C A and C B)
        // converges more slowly: one of these eight cases stops at the 100000 iteration
        // limit short of 1e-9; it is compared to 1e-6 below.
        const bool admm_limit = id == "admm" && f == MpcFormulation::kStagewise &&
                                res.status == QpStatus::kMaxIterations;
        admm_limited += admm_limit ? 1 : 0;
        ASSERT_TRUE(res.status == QpStatus::kSolved || admm_limit)
            << id << " " << to_string(f) << " ltv " << ltv << " seed " << seed << ": "
            << to_string(res.status) << " " << res.message;
        limited[static_cast<int>(f)] = admm_limit;
        b->ExtractPlan(res.x, &plans[static_cast<int>(f)]);
        if (f == MpcFormulation::kCondensed) {
          // Count active inequality rows so the case is known to be constrained.
          const Eigen::VectorXd az = b->qp().A.ToDense() * res.x;
          for (int r = 0; r < b->qp().m(); ++r) {
            if (std::abs(az(r) - b->qp().u(r)) < 1e-7 ||
                std::abs(az(r) - b->qp().l(r)) < 1e-7)
              ++active_total;
          }
        }
      }
      for (int f = 1; f < 3; ++f) {
        SCOPED_TRACE(to_string(static_cast<MpcFormulation>(f)));
        const double tol = limited[f] ? 1e-6 : 1e-8;
        EXPECT_LT((plans[0].u - plans[f].u).cwiseAbs().maxCoeff(), tol)
            << id << " ltv " << ltv << " seed " << seed;
        EXPECT_LT((plans[0].du - plans[f].du).cwiseAbs().maxCoeff(), tol);
        EXPECT_LT((plans[0].y - plans[f].y).cwiseAbs().maxCoeff(), 10 * tol);
        // The limited run is not quite feasible: its cost may sit below J* by ~1e-6·J*.
        const double cost_tol = limited[f] ? 1e-5 : tol;
        EXPECT_NEAR(plans[0].cost, plans[f].cost,
                    cost_tol * (1.0 + std::abs(plans[0].cost)));
      }
      // Slacks are not moves: compared to 1e-7 (ipopt gives 1.2e-8–2.4e-8 here); ipm
      // 1e-6 (it gives 1.3e-7–7.2e-7): on a weakly active slack bound (s = 0 with
      // multiplier 0) an interior point leaves s ≈ √μ, which the moves and the cost do
      // not feel (they agree to 1e-8 above).
      const double slack_tol = id == "ipm" ? 1e-6 : 1e-7;
      EXPECT_LT((plans[0].slack - plans[1].slack).cwiseAbs().maxCoeff(), slack_tol);
      EXPECT_LT((plans[0].slack - plans[2].slack).cwiseAbs().maxCoeff(),
                limited[2] ? 1e-5 : slack_tol);
    }
  }
  EXPECT_GT(active_total, 8) << "the cases should have active constraints";
  EXPECT_LE(admm_limited, 1) << "admm on the stage-wise QP: at most the one known case";
}

INSTANTIATE_TEST_SUITE_P(Registry, MpcBackendAgreement,
                         ::testing::ValuesIn(testing::MpcTestBackends()),
                         [](const auto& info) { return std::string(info.param); });

}  // namespace
}  // namespace ampc
