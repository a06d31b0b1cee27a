// The real-time iteration's stage-wise QP (core/mpc/nmpc_rti.h) against the sparse QP
// the NLP's own derivatives give (the QP of NmpcRtiQp::kSparse, rebuilt here densely):
// the same objective and constraint residuals at every feasible point, the same optimum;
// and NonlinearMpc's moves with either form, on every QP backend, ipm's engines each.

#include "ampc/core/mpc/nmpc_rti.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "ampc/solvers/ipm/ipm_solver.h"
#include "support/nmpc_cart_pole.h"

namespace ampc {
namespace {

using testing::NmpcCartPole;
using testing::NmpcCartPoleDynamics;
using testing::NmpcCartPoleParams;
using testing::NmpcCartPoleSettings;

// The sparse form's QP in Δw, dense: P = ∇²f, q = ∇f, rows J Δw ∈ [g_l − g, g_u − g]
// then the variable bounds x_l − w ≤ Δw ≤ x_u − w (all of them, infinite ones too).
struct DenseRtiQp {
  Eigen::MatrixXd P, A;
  Eigen::VectorXd q, l, u;
};

DenseRtiQp SparseFormQp(const MultipleShootingNlp& p, const Eigen::VectorXd& w) {
  const int n = p.num_variables(), m = p.num_constraints();
  DenseRtiQp d;
  Eigen::VectorXd xl(n), xu(n), gl(m), gu(m), g(m);
  p.Bounds(xl, xu, gl, gu);
  p.Constraints(w, g);
  d.q.resize(n);
  p.Gradient(w, d.q);
  const NlpSparsity hs = p.HessianStructure();
  Eigen::VectorXd hv(hs.nonzeros());
  p.HessianValues(w, 1.0, Eigen::VectorXd::Zero(m), hv);
  d.P.setZero(n, n);
  for (int i = 0; i < hs.nonzeros(); ++i) {
    d.P(hs.rows[i], hs.cols[i]) += hv(i);
    if (hs.rows[i] != hs.cols[i]) d.P(hs.cols[i], hs.rows[i]) += hv(i);
  }
  const NlpSparsity js = p.JacobianStructure();
  Eigen::VectorXd jv(js.nonzeros());
  p.JacobianValues(w, jv);
  d.A.setZero(m + n, n);
  for (int i = 0; i < js.nonzeros(); ++i) d.A(js.rows[i], js.cols[i]) += jv(i);
  d.A.bottomRows(n).setIdentity();
  d.l.resize(m + n);
  d.u.resize(m + n);
  d.l << gl - g, xl - w;
  d.u << gu - g, xu - w;
  return d;
}

// The stage-wise z of a step Δw (the inverse of RtiStagewiseQp::Step on the points that
// satisfy the carried rows).
Eigen::VectorXd StageZ(const MultipleShootingNlp& p, const QpStageStructure& st,
                       const Eigen::VectorXd& dw, bool soft) {
  const int nx = p.dynamics().nx(), nu = p.dynamics().nu(), n = p.horizon();
  Eigen::VectorXd z = Eigen::VectorXd::Zero(st.x_offset.back() + st.nx.back());
  for (int k = 0; k <= n; ++k) {
    if (k > 0) {
      z.segment(st.x_offset[k], nx) = dw.segment(p.StateIndex(k), nx);
      if (k < n) {
        z.segment(st.x_offset[k] + nx, nu) = dw.segment(p.InputIndex(k - 1), nu);
      } else if (soft) {
        z(st.x_offset[k] + nx) = dw(p.SlackIndex(n));
      }
    }
    if (k < n) {
      z.segment(st.u_offset[k], nu) = dw.segment(p.InputIndex(k), nu);
      if (soft) z(st.u_offset[k] + nu) = dw(p.SlackIndex(k));
      if (soft && k + 1 == n) z(st.u_offset[k] + nu + 1) = dw(p.SlackIndex(n));
    }
  }
  return z;
}

// The NLP at a random linearization point w̄ (slacks ≥ 0, some θ beyond the soft bound).
struct RandomPoint {
  std::unique_ptr<NmpcCartPoleDynamics> f;
  std::unique_ptr<MultipleShootingNlp> nlp;
  Eigen::VectorXd w;
};

RandomPoint MakePoint(const NmpcSettings& s, unsigned seed) {
  RandomPoint r;
  r.f = std::make_unique<NmpcCartPoleDynamics>(NmpcCartPole{}, 0.05, 1);
  r.nlp = std::make_unique<MultipleShootingNlp>(*r.f, s);
  r.nlp->SetData(Eigen::Vector4d(0.1, 0.35, -0.2, 0.4),
                 Eigen::Vector4d(0.5, 0.0, 0.0, 0.0), Eigen::VectorXd::Constant(1, 1.5),
                 NmpcCartPoleParams(0.2));
  std::srand(seed);
  r.w = 0.4 * Eigen::VectorXd::Random(r.nlp->num_variables());
  r.w.head(4) = r.nlp->initial_state();
  for (int k = 0; k <= s.horizon; ++k) {
    const int i = r.nlp->SlackIndex(k);
    r.w(i) = s.soft_state >= 0 ? std::abs(r.w(i)) : 0.0;
  }
  return r;
}

// At every step Δw the stage-wise QP's objective is the sparse form's (its constant 0),
// its rows are the sparse form's rows (dynamics, soft bounds, input and slack bounds:
// the same residuals against the same bounds), and Step maps z back to Δw; the
// optimum of both is the same Δw. A layout error (a block on the wrong stage, a sign,
// a carried input off by one stage) breaks one of these.
TEST(RtiStagewiseQpTest, IsTheSparseFormInStageVariables) {
  for (const bool soft : {true, false}) {
    NmpcSettings s = NmpcCartPoleSettings(6);
    if (!soft) s.soft_state = -1;
    for (unsigned seed : {3u, 11u}) {
      RandomPoint pt = MakePoint(s, seed);
      const MultipleShootingNlp& p = *pt.nlp;
      RtiStagewiseQp b(p);
      b.Update(pt.w);
      const QpProblem& qp = b.qp();
      ASSERT_TRUE(qp.stages);
      ASSERT_EQ(qp.stages->Validate(qp.n(), qp.m()), "");
      const DenseRtiQp d = SparseFormQp(p, pt.w);
      const int n = p.num_variables(), m = p.num_constraints();
      // A step with Δs_0 = 0 (s̄_0 = ŝ) and, without a soft bound, no slack steps.
      Eigen::VectorXd dw = 0.3 * Eigen::VectorXd::Random(n);
      dw.head(4).setZero();
      if (!soft) {
        for (int k = 0; k <= s.horizon; ++k) dw(p.SlackIndex(k)) = 0.0;
      }
      const Eigen::VectorXd z = StageZ(p, *qp.stages, dw, soft);
      Eigen::VectorXd back;
      b.Step(z, &back);
      EXPECT_LT((back - dw).lpNorm<Eigen::Infinity>(), 1e-15);
      const double f_sparse = 0.5 * dw.dot(d.P * dw) + d.q.dot(dw);
      EXPECT_NEAR(qp.Objective(z), f_sparse, 1e-10 * (1.0 + std::abs(f_sparse)))
          << "soft " << soft << " seed " << seed;
      // Rows: A z against [l, u] as J Δw against the sparse bounds.
      const Eigen::VectorXd az = qp.A.ToDense() * z;
      const Eigen::VectorXd jd = d.A * dw;
      const QpStageStructure& st = *qp.stages;
      const auto same_row = [&](int stage_row, int sparse_row, const std::string& what) {
        EXPECT_NEAR(az(stage_row) - qp.l(stage_row), jd(sparse_row) - d.l(sparse_row),
                    1e-12)
            << what;
        EXPECT_NEAR(qp.u(stage_row) - az(stage_row), d.u(sparse_row) - jd(sparse_row),
                    1e-12)
            << what;
      };
      const auto finite_or_same = [](double a, double b) {
        return (std::isinf(a) && std::isinf(b) && (a > 0) == (b > 0)) || a == b;
      };
      int rows_checked = 0;
      for (int k = 0; k < s.horizon; ++k) {
        for (int i = 0; i < 4; ++i) {
          same_row(st.dynamics_row[k] + i, p.DynamicsRow(k) + i,
                   "dynamics " + std::to_string(k));
          ++rows_checked;
        }
        // Input bound row of Δu_k: the sparse form's variable bound.
        const int ub = st.bound_row[k];
        EXPECT_DOUBLE_EQ(az(ub), dw(p.InputIndex(k)));
        EXPECT_DOUBLE_EQ(qp.l(ub), d.l(m + p.InputIndex(k)));
        EXPECT_DOUBLE_EQ(qp.u(ub), d.u(m + p.InputIndex(k)));
        if (soft) {
          EXPECT_DOUBLE_EQ(az(ub + 1), dw(p.SlackIndex(k)));
          EXPECT_DOUBLE_EQ(qp.l(ub + 1), d.l(m + p.SlackIndex(k)));
          EXPECT_TRUE(finite_or_same(qp.u(ub + 1), d.u(m + p.SlackIndex(k))));
        }
      }
      if (soft) {
        const int base = 4 + s.horizon * 4;
        for (int k = 0; k <= s.horizon; ++k) {
          const int g = st.general_row[k];
          // One-sided rows: the finite side agrees (the other is infinite in both).
          EXPECT_NEAR(qp.u(g) - az(g), d.u(base + 2 * k) - jd(base + 2 * k), 1e-12);
          EXPECT_NEAR(az(g + 1) - qp.l(g + 1),
                      jd(base + 2 * k + 1) - d.l(base + 2 * k + 1), 1e-12);
          EXPECT_TRUE(std::isinf(qp.l(g)) && std::isinf(qp.u(g + 1)));
          rows_checked += 2;
        }
        // Δε_N ≥ −ε̄_N on the last interval's input, carried into x̃_N.
        const int ub = st.bound_row[s.horizon - 1] + 2;
        EXPECT_DOUBLE_EQ(qp.l(ub), d.l(m + p.SlackIndex(s.horizon)));
      }
      EXPECT_EQ(rows_checked, 4 * s.horizon + (soft ? 2 * (s.horizon + 1) : 0));
      // The carried rows hold at z: every dynamics row was compared or is a carry.
      for (int k = 0; k < s.horizon; ++k) {
        for (int r = 4; r < st.nx[k + 1]; ++r) {
          EXPECT_NEAR(az(st.dynamics_row[k] + r), qp.l(st.dynamics_row[k] + r), 1e-15);
        }
      }
      // The same optimum.
      QpSettings hi = QpSettings::HighAccuracy();
      const QpResult rs = MakeQpSolver("active_set")->Solve(qp, hi);
      ASSERT_EQ(rs.status, QpStatus::kSolved) << rs.message;
      QpProblem dense;
      dense.P = d.P;
      dense.q = d.q;
      dense.A = d.A;
      dense.l = d.l.cwiseMax(-kQpInfinity);
      dense.u = d.u.cwiseMin(kQpInfinity);
      const QpResult rd = MakeQpSolver("active_set")->Solve(dense, hi);
      ASSERT_EQ(rd.status, QpStatus::kSolved) << rd.message;
      b.Step(rs.x, &back);
      EXPECT_LT((back - rd.x).lpNorm<Eigen::Infinity>(), 1e-7)
          << "soft " << soft << " seed " << seed;
      EXPECT_NEAR(rs.objective, rd.objective, 1e-8 * (1.0 + std::abs(rd.objective)));
      // Multipliers land on the NLP's rows: the dynamics rows' agree.
      Eigen::VectorXd lambda;
      b.Multipliers(rs.y, &lambda);
      ASSERT_EQ(lambda.size(), m);
      EXPECT_LT((lambda.segment(4, 4 * s.horizon) - rd.y.segment(4, 4 * s.horizon))
                    .lpNorm<Eigen::Infinity>(),
                1e-5 * (1.0 + rd.y.lpNorm<Eigen::Infinity>()));
      // Objective at a point: MultipleShootingNlp::Objective's value.
      EXPECT_NEAR(b.Objective(pt.w + dw), p.Objective(pt.w + dw),
                  1e-12 * (1.0 + std::abs(p.Objective(pt.w + dw))));
    }
  }
}

// Every QP backend of the registry and every engine of ipm (Riccati forced among them)
// on the stage-wise QP of a closed loop of the cart-pole (60 samples from θ = 0.25 rad,
// bounds and the soft bound active at the start): the moves are those of the sparse
// form on active_set (NmpcRtiQp::kSparse, the RTI before the stage-wise QP), sample by
// sample, fed the same states.
TEST(NonlinearMpcRtiTest, StagewiseMovesAreTheSparseMovesOnEveryBackend) {
  auto f = std::make_shared<NmpcCartPoleDynamics>(NmpcCartPole{}, 0.05, 1);
  NmpcSettings base = NmpcCartPoleSettings(15);
  base.u_min(0) = -4.0;
  base.u_max(0) = 4.0;
  base.mode = NmpcMode::kRealTimeIteration;
  base.qp = QpSettings::HighAccuracy();
  struct Case {
    std::string backend;
    IpmEngine engine;
    double tolerance;
  };
  std::vector<Case> cases;
  for (const QpSolverInfo& info : ListQpSolvers()) {
    if (!info.available) continue;
    if (info.id == "ipm") {
      for (IpmEngine e : {IpmEngine::kAuto, IpmEngine::kKkt, IpmEngine::kNormal,
                          IpmEngine::kDense, IpmEngine::kRiccati}) {
        cases.push_back({info.id, e, 1e-6});
      }
    } else {
      cases.push_back({info.id, IpmEngine::kAuto, 1e-6});
    }
  }
  ASSERT_GE(cases.size(), 7u);
  for (const Case& c : cases) {
    SCOPED_TRACE(c.backend + " / " + std::string(to_string(c.engine)));
    NmpcSettings sparse = base;
    sparse.rti_qp = NmpcRtiQp::kSparse;
    NmpcSettings stage = base;
    stage.qp_backend = c.backend;
    stage.qp.ipm.engine = c.engine;
    NonlinearMpc a(f, sparse, 0.05), b(f, stage, 0.05);
    Eigen::VectorXd s = Eigen::Vector4d(0.0, 0.25, 0.0, 0.0);
    Eigen::VectorXd u_prev = Eigen::VectorXd::Zero(1), next;
    const Eigen::VectorXd p = NmpcCartPoleParams(0.1);
    double worst = 0.0;
    int saturated = 0;
    for (int k = 0; k < 60; ++k) {
      const Eigen::Vector4d ref(k < 30 ? 0.0 : 0.5, 0.0, 0.0, 0.0);
      const NmpcStepReport ra = a.Step(s, ref, u_prev, p);
      const NmpcStepReport& rb = b.Step(s, ref, u_prev, p);
      ASSERT_EQ(ra.fallback, MpcFallback::kNone) << "sample " << k;
      ASSERT_EQ(rb.fallback, MpcFallback::kNone)
          << "sample " << k << ": " << to_string(rb.status);
      worst = std::max(worst, std::abs(ra.u(0) - rb.u(0)));
      saturated += std::abs(ra.u(0)) >= 4.0 - 1e-9 ? 1 : 0;
      f->Evaluate(s, ra.u, p, &next, nullptr);
      s = next;
      u_prev = ra.u;
    }
    EXPECT_LT(worst, c.tolerance);
    EXPECT_GT(saturated, 0);  // the torque bound was active
    ASSERT_NE(b.rti_stagewise_qp(), nullptr);
    if (c.backend == "ipm" &&
        (c.engine == IpmEngine::kRiccati || c.engine == IpmEngine::kAuto)) {
      const auto* ipm = dynamic_cast<const IpmSolver*>(b.rti_qp_solver());
      ASSERT_NE(ipm, nullptr);
      EXPECT_TRUE(ipm->uses_riccati());
    }
  }
}

}  // namespace
}  // namespace ampc
