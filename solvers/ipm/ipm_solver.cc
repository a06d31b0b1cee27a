// The ipm backend's method (see the file comment of ipm_solver.h): set-up (the engine,
// the rows' classification, the scaling), updates, and the proximal interior-point
// iteration, step by step; the Newton systems are the engine's
// (ipm_engine_internal.h).

#include "ampc/solvers/ipm/ipm_solver.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "ampc/solvers/ipm/ipm_engine_internal.h"
#include "ampc/solvers/linalg/csc_kernels_internal.h"
#include "ampc/solvers/linalg/ruiz_scaling_internal.h"
#include "ampc/solvers/qp/qp_solve_prologue_internal.h"
#include "ampc/solvers/qp/stage_qp.h"

namespace ampc {

namespace {

using internal::IpmEngineMatrix;
using internal::IpmPhase;
using internal::IpmRows;
using internal::IpmStageMap;
using internal::kEqualityRow;
using internal::kFreeRow;
using internal::kIpmNoBound;
using internal::Multiply;
using internal::MultiplyTransposed;

constexpr double kInf = std::numeric_limits<double>::infinity();

bool SamePattern(const SparseMatrixd& a, const SparseMatrixd& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() && a.nonZeros() == b.nonZeros() &&
         a.isCompressed() && b.isCompressed() &&
         std::equal(a.outerIndexPtr(), a.outerIndexPtr() + a.cols() + 1,
                    b.outerIndexPtr()) &&
         std::equal(a.innerIndexPtr(), a.innerIndexPtr() + a.nonZeros(),
                    b.innerIndexPtr());
}

// Writes the values of IpmEngineMatrix(m) (m with its exact zeros dropped) into the
// compressed *out when they have out's pattern, without allocating; false (out's values
// then partly written) when the pattern differs.
bool EngineValuesInto(const QpMatrix& m, SparseMatrixd* out) {
  if (m.rows() != out->rows() || m.cols() != out->cols() || !out->isCompressed())
    return false;
  const int* outer = out->outerIndexPtr();
  const int* inner = out->innerIndexPtr();
  double* values = out->valuePtr();
  const Eigen::Index nnz = out->nonZeros();
  Eigen::Index k = 0;
  const auto put = [&](Eigen::Index row, double v) {
    if (v == 0.0) return true;
    if (k >= nnz || inner[k] != row) return false;
    values[k++] = v;
    return true;
  };
  for (Eigen::Index c = 0; c < m.cols(); ++c) {
    if (k != outer[c]) return false;
    if (m.is_dense()) {
      for (Eigen::Index r = 0; r < m.rows(); ++r)
        if (!put(r, m.dense()(r, c))) return false;
    } else {
      for (SparseMatrixd::InnerIterator it(m.sparse(), c); it; ++it)
        if (!put(it.index(), it.value())) return false;
    }
  }
  return k == nnz;
}

// A stall rule's window on a residual: Stalled when the residual has not halved over
// `limit` watched iterations; the window restarts at each halving, at a stall and
// whenever the rule does not watch (Restart).
struct IpmStallWindow {
  double start = kInf;  // The residual when the count started.
  int iterations = 0;

  void Restart(double residual) {
    start = residual;
    iterations = 0;
  }
  bool Stalled(double residual, int limit) {
    if (residual < 0.5 * start) {
      Restart(residual);
      return false;
    }
    if (++iterations < limit) return false;
    Restart(residual);
    return true;
  }
};

// The state of one Solve's iteration besides the iterate: the measures of the last
// iterate, the certificates' counts and what the stall rules keep.
struct Iteration {
  QpStatus status = QpStatus::kMaxIterations;
  int iter = 0;
  int primal_inf = 0;
  int dual_inf = 0;
  double prim = kInf, dual = kInf, gap = kInf, eps_p = 0, eps_d = 0, eps_g = 0;
  double mu = 0.0;
  int failures = 0;
  double last_ap = 0.0, last_ad = 0.0;  // Step lengths of the last iteration.
  double iteration_start = 0.0, iteration_time = 0.0;  // s.
  bool have_fallback = false;
  double fallback_gap = kInf, previous_gap = kInf;
  int relative_ok = 0;
  double delta_floor = 0.0;  // Lower bound of δ now (reg_min, down to delta_min).
  int gap_stalled = 0;
  double gap_before = kInf;
  IpmStallWindow prim_window;  // Whether the primal residual stalls (δ's floor).
  double mu_floor = 0.0;       // Centring floor (unscaled complementarity).
  int stalled = 0;
  double previous_worst = kInf;
  double rho_floor = 0.0;      // Lower bound of ρ now (reg_min, down to delta_min).
  IpmStallWindow dual_window;  // Whether the dual residual stalls (ρ's balance, floor).
  bool rebalance = false;      // A dual stall asks for reg_balance = c (DoSolve).
};

}  // namespace

struct IpmSolver::Workspace {
  bool ok = false;
  std::string error;
  int factorizations = 0;

  internal::IpmData d;     // The problem as the engine sees it (scaled).
  internal::IpmNewton nt;  // The Newton system of the iteration.
  internal::RuizScaling ruiz;
  std::unique_ptr<internal::IpmLinearEngine> engine;  // Reads d: declared after it.

  // Set by DoCanSolve on the solver's own problem (Setup's call, engine riccati) and
  // taken by the DoSetup that follows: its unscaled P0, A0 and stage map, not computed
  // twice. DoUpdateMatrices and DoUpdateVectors clear it.
  bool checked = false;
  SparseMatrixd checked_P0, checked_A0;
  IpmStageMap checked_map;
  // DoUpdateMatrices' new P0 and A0, with d.P0's and d.A0's pattern (swapped with them
  // on a values-only update, so that the storage is kept); DoUpdateVectors' copy of
  // the row classes.
  SparseMatrixd next_P0, next_A0;
  std::vector<signed char> old_kind;
  std::vector<char> old_l, old_u;

  // Iterate (scaled): x, y (equality rows), slacks and multipliers per side.
  Eigen::VectorXd x, y, sl, su, zl, zu;
  // Work vectors.
  Eigen::VectorXd ax, px, yfull, aty, rd, rp, rl, ru, gl, gu, dzl, dzu, dsl, dsu, rcl,
      rcu, step_y, tmp_n, fallback_x, fallback_y;
  IpmSettings opt;  // settings().ipm, as set up.
  // The Ruiz passes the set-up chose (the updates take as many); 0: D = 1, E = 1, c = 1.
  int scaling_passes = 0;
  double rho = 0.0;
  double delta = 0.0;
  // δ of the equality rows: not below reg_min, where redundant equalities (QBEACONF)
  // need it; inequality rows take δ lower after a stalled primal residual, as the
  // method of multipliers on an ill-conditioned AAᵀ (LISWET: second differences)
  // converges only as fast as δ is small against it.
  double DeltaEq() const { return std::max(delta, opt.reg_min); }

  internal::QpWarmStart ws;  // Warm start (unscaled): previous solution or given.
  IpmProfile profile;        // Of the last Setup and Solve (IpmSolver::profile).
  bool profiling = false;    // Whether the phases are timed (set_profiling).
  // κ: the Newton matrix takes κρ and δ/κ (1 until a dual stall, then the cost scaling
  // c < 1): the regularization the problem with its cost unscaled would have, ρδ kept.
  double reg_balance = 1.0;

  void Scale();  // scaling_passes passes.
  void ScaleVectors(const QpProblem& p);
  bool Factor();  // With the current Θ, ρ, δ.
  void ComputeResiduals();
  // dz, ds per side from dx, dyw (the engine's Solve) and the complementarity
  // right-hand sides rcl, rcu, and in the same pass the longest steps from `limit`
  // down that keep s ≥ 0 (*ap) and z ≥ 0 (*ad).
  void RecoverWithSteps(double limit, double* ap, double* ad);
  void Allocate();
  void ZeroOffRows();
  void ColdStart();
  void WarmStartPoint(const Eigen::VectorXd& x_un, const Eigen::VectorXd* y_un);

  // The iteration's steps (DoSolve).
  // The residuals rd, rp, ru, rl (scaled) from ComputeResiduals' products, and the
  // unscaled residuals, the gap, their tolerances and μ of the iterate.
  void Measure(const QpSettings& s, const QpProblem& p, Iteration* it);
  // Whether the iteration ends here: diverged or solved (with the relative gap's
  // fallback).
  bool Converged(const QpSettings& s, Iteration* it, QpResult* result);
  // The stall rules: δ's floor and the centring floor.
  void AdaptToStalls(Iteration* it) const;
  // Θ and the weights of the sides at the iterate.
  void SetSideWeights();
  // The Newton matrix at the iterate; on a lost inertia the regularization grows.
  bool FactorNewtonMatrix();
  // Mehrotra's predictor and corrector; the step lengths. False when the step is not
  // finite.
  bool ComputeStep(const Iteration& it, double* alpha_p, double* alpha_d);
  // The infeasibility certificates' counts from the steps.
  void UpdateCertificates(Iteration* it);
  // x, y, s, z moved by the step lengths.
  void TakeStep(double alpha_p, double alpha_d);
  // The proximal weights follow the barrier parameter down.
  void FollowBarrier(const Iteration& it);
  // Status, solution and warm start after the iteration.
  void Finish(const QpSettings& s, Iteration* it, QpResult* result);
};

// Ruiz equilibration with cost scaling (RuizScaling) of P0, A0 into P, A. No pass is
// the identity (D = 1, E = 1, c = 1: what Equilibrate gives for 0 passes), without the
// sweep over the values that Equilibrate makes before its passes.
void IpmSolver::Workspace::Scale() {
  profile.scaling_passes = scaling_passes;
  d.P = d.P0;
  d.A = d.A0;
  if (scaling_passes == 0) {
    d.D.setOnes(d.n);
    d.E.setOnes(d.m);
    d.c = 1.0;
    return;
  }
  ruiz.Equilibrate(&d.P, &d.A, d.q, scaling_passes);
  d.D = ruiz.D();
  d.E = ruiz.E();
  d.c = ruiz.c();
}

void IpmSolver::Workspace::ScaleVectors(const QpProblem& p) {
  d.q = d.c * d.D.cwiseProduct(p.q);
  for (int i = 0; i < d.m; ++i) {
    d.l[i] = p.l[i] <= -kIpmNoBound ? -kInf : d.E[i] * p.l[i];
    d.u[i] = p.u[i] >= kIpmNoBound ? kInf : d.E[i] * p.u[i];
  }
  d.rows.SetBoundValues(d.A);
}

void IpmSolver::Workspace::Allocate() {
  const int n = d.n;
  const int m = d.m;
  for (Eigen::VectorXd* v :
       {&x, &tmp_n, &px, &aty, &rd, &nt.rhs_x, &nt.dx, &fallback_x}) {
    v->setZero(n);
  }
  for (Eigen::VectorXd* v :
       {&y,        &sl,      &su,       &zl,     &zu,     &ax,     &yfull,     &rp,  &rl,
        &ru,       &gl,      &gu,       &dzl,    &dzu,    &dsl,    &dsu,       &rcl, &rcu,
        &nt.theta, &nt.cvec, &nt.rhs_e, &nt.dyw, &nt.adx, &step_y, &fallback_y}) {
    v->setZero(m);
  }
}

bool IpmSolver::Workspace::Factor() {
  ++factorizations;
  ++profile.factorizations;
  nt.rho = reg_balance * rho;
  nt.delta_eq = DeltaEq() / reg_balance;
  return engine->Factor(nt);
}

// Residuals of the KKT conditions at the iterate (scaled): the proximal terms vanish
// at their centres. Here the multipliers of every row and the products; Measure forms
// the residuals from them in its passes.
void IpmSolver::Workspace::ComputeResiduals() {
  const IpmRows& rows = d.rows;
  for (int i = 0; i < d.m; ++i) {
    yfull[i] = rows.kind[i] == kEqualityRow ? y[i]
               : rows.IsInequality(i)       ? zu[i] - zl[i]
                                            : 0.0;
  }
  engine->Products(x, yfull, &ax, &px, &aty);
  // rd, rp, ru and rl: Measure's passes, which read the same entries.
}

// The entries the iteration's loops over ineq_runs and eq_runs leave alone: 0, as the
// loops over every row made them. Once per solve: a values-only update of l and u can
// change a row's kind (Classify).
void IpmSolver::Workspace::ZeroOffRows() {
  const IpmRows& rows = d.rows;
  for (int i = 0; i < d.m; ++i) {
    if (rows.kind[i] != kEqualityRow) rp[i] = 0.0;
    if (rows.IsInequality(i)) continue;
    gu[i] = gl[i] = nt.theta[i] = nt.cvec[i] = 0.0;
    ru[i] = rl[i] = rcu[i] = rcl[i] = 0.0;
    dzu[i] = dzl[i] = dsu[i] = dsl[i] = 0.0;
  }
}

// The steps' minima are exact and s, z > 0, so taking them row by row over both sides
// gives the value of one pass per vector and side.
void IpmSolver::Workspace::RecoverWithSteps(double limit, double* ap, double* ad) {
  const IpmRows& rows = d.rows;
  const Eigen::VectorXd& adx = nt.adx;
  double a_p = limit;
  double a_d = limit;
  for (const IpmRows::RowRun& run : rows.ineq_runs) {
    for (int i = run.begin; i < run.end; ++i) {  // 0 on the other rows (ZeroOffRows).
      dzu[i] = dzl[i] = dsu[i] = dsl[i] = 0.0;
      if (rows.has_u[i]) {
        dzu[i] = gu[i] * (adx[i] + ru[i] - rcu[i] / zu[i]);
        dsu[i] = (-rcu[i] - su[i] * dzu[i]) / zu[i];
        if (dsu[i] < 0.0) a_p = std::min(a_p, -su[i] / dsu[i]);
        if (dzu[i] < 0.0) a_d = std::min(a_d, -zu[i] / dzu[i]);
      }
      if (rows.has_l[i]) {
        dzl[i] = gl[i] * (-adx[i] + rl[i] - rcl[i] / zl[i]);
        dsl[i] = (-rcl[i] - sl[i] * dzl[i]) / zl[i];
        if (dsl[i] < 0.0) a_p = std::min(a_p, -sl[i] / dsl[i]);
        if (dzl[i] < 0.0) a_d = std::min(a_d, -zl[i] / dzl[i]);
      }
    }
  }
  *ap = a_p;
  *ad = a_d;
}

void IpmSolver::Workspace::ColdStart() {
  const int m = d.m;
  const std::vector<char>& has_u = d.rows.has_u;
  const std::vector<char>& has_l = d.rows.has_l;
  const Eigen::VectorXd& u = d.u;
  const Eigen::VectorXd& l = d.l;
  // The minimiser of the regularized QP with quadratic penalties pulling each bounded
  // side to one unit inside (the Newton system at s = z = 1), then Mehrotra's shifts.
  for (int i = 0; i < m; ++i) {
    gu[i] = has_u[i] ? 1.0 / (1.0 + delta) : 0.0;
    gl[i] = has_l[i] ? 1.0 / (1.0 + delta) : 0.0;
    nt.theta[i] = gu[i] + gl[i];
    nt.cvec[i] = -((has_u[i] ? gu[i] * (u[i] - 1.0) : 0.0) +
                   (has_l[i] ? gl[i] * (l[i] + 1.0) : 0.0));
    nt.rhs_e[i] = d.rows.kind[i] == kEqualityRow ? u[i] : 0.0;
  }
  nt.rhs_x = -d.q;
  x.setZero();
  y.setZero();
  if (Factor()) {
    engine->Solve(&nt);
    if (nt.dx.allFinite() && nt.dyw.allFinite()) {
      x = nt.dx;
      for (int i = 0; i < m; ++i) y[i] = d.rows.kind[i] == kEqualityRow ? nt.dyw[i] : 0.0;
    }
  }
  Multiply(d.A, x, &ax);
  double smin = kInf;
  double ssum = 0.0;
  for (int i = 0; i < m; ++i) {
    su[i] = has_u[i] ? u[i] - ax[i] : 0.0;
    sl[i] = has_l[i] ? ax[i] - l[i] : 0.0;
    zu[i] = has_u[i] ? 1.0 : 0.0;
    zl[i] = has_l[i] ? 1.0 : 0.0;
    if (has_u[i]) smin = std::min(smin, su[i]);
    if (has_l[i]) smin = std::min(smin, sl[i]);
  }
  if (d.rows.n_ineq_sides == 0) return;
  const double shift = std::max(-1.5 * smin, 0.0);
  for (int i = 0; i < m; ++i) {
    if (has_u[i]) su[i] = std::max(su[i] + shift, 1e-4);
    if (has_l[i]) sl[i] = std::max(sl[i] + shift, 1e-4);
    ssum += (has_u[i] ? su[i] : 0.0) + (has_l[i] ? sl[i] : 0.0);
  }
  const double zsum = d.rows.n_ineq_sides;
  const double sz = ssum;  // z = 1.
  const double ds = 0.5 * sz / zsum;
  const double dz = 0.5 * sz / ssum;
  for (int i = 0; i < m; ++i) {
    if (has_u[i]) {
      su[i] += ds;
      zu[i] += dz;
    }
    if (has_l[i]) {
      sl[i] += ds;
      zl[i] += dz;
    }
  }
}

void IpmSolver::Workspace::WarmStartPoint(const Eigen::VectorXd& x_un,
                                          const Eigen::VectorXd* y_un) {
  const std::vector<char>& has_u = d.rows.has_u;
  const std::vector<char>& has_l = d.rows.has_l;
  x = x_un.cwiseQuotient(d.D);
  Multiply(d.A, x, &ax);
  for (int i = 0; i < d.m; ++i) {
    const double yi = y_un != nullptr ? d.c * (*y_un)[i] / d.E[i] : 0.0;
    y[i] = d.rows.kind[i] == kEqualityRow ? yi : 0.0;
    su[i] = has_u[i] ? std::max(d.u[i] - ax[i], opt.warm_margin) : 0.0;
    sl[i] = has_l[i] ? std::max(ax[i] - d.l[i], opt.warm_margin) : 0.0;
    zu[i] = has_u[i] ? std::max(yi, opt.warm_margin) : 0.0;
    zl[i] = has_l[i] ? std::max(-yi, opt.warm_margin) : 0.0;
  }
}

void IpmSolver::Workspace::Measure(const QpSettings& s, const QpProblem& p,
                                   Iteration* it) {
  const IpmRows& rows = d.rows;
  // Unscaled residuals and gap, the support function and μ in one pass over the rows
  // (each sum and maximum in the order of its own loop over the rows), one over the
  // columns. Unscaled data (no Ruiz pass: D = 1, E = 1, c = 1) skip the divisions by
  // the scaling, which are exact there.
  double prim = 0.0;
  double ax_norm = 0.0;
  double support = 0.0;
  double mu = 0.0;
  double dual = 0.0;
  double dnorm = 0.0;
  const auto pass = [&](auto unscaled_tag) {
    constexpr bool kUnscaled = decltype(unscaled_tag)::value;
    for (int i = 0; i < d.m; ++i) {
      const double yi = yfull[i];
      if (yi > 0.0 && d.u[i] < kInf) support += d.u[i] * yi;
      if (yi < 0.0 && d.l[i] > -kInf) support += d.l[i] * yi;
      const signed char kind = rows.kind[i];
      if (kind == kFreeRow) continue;
      if (kind == kEqualityRow) {
        rp[i] = ax[i] - d.u[i];  // 0 on the other rows (ZeroOffRows).
      } else {
        ru[i] = rows.has_u[i] ? ax[i] + su[i] - d.u[i] : 0.0;
        rl[i] = rows.has_l[i] ? -ax[i] + sl[i] + d.l[i] : 0.0;
        mu += su[i] * zu[i] + sl[i] * zl[i];
      }
      const double v = kUnscaled ? ax[i] : ax[i] / d.E[i];
      ax_norm = std::max(ax_norm, std::abs(v));
      double viol = 0.0;
      if (p.u[i] < kQpInfinity) viol = std::max(viol, v - p.u[i]);
      if (p.l[i] > -kQpInfinity) viol = std::max(viol, p.l[i] - v);
      prim = std::max(prim, viol);
    }
    for (int j = 0; j < d.n; ++j) {
      rd[j] = px[j] + d.q[j] + aty[j];
      if constexpr (kUnscaled) {
        dual = std::max(dual, std::abs(rd[j]));
        dnorm = std::max({dnorm, std::abs(px[j]), std::abs(d.q[j]), std::abs(aty[j])});
      } else {
        dual = std::max(dual, std::abs(rd[j]) / d.D[j]);
        dnorm = std::max({dnorm, std::abs(px[j]) / d.D[j], std::abs(d.q[j]) / d.D[j],
                          std::abs(aty[j]) / d.D[j]});
      }
    }
  };
  if (scaling_passes == 0) {
    pass(std::true_type{});
  } else {
    pass(std::false_type{});
    dual /= d.c;
    dnorm /= d.c;
  }
  const double xpx = x.dot(px);
  const double qx = d.q.dot(x);
  it->prim = prim;
  it->dual = dual;
  it->gap = std::abs(xpx + qx + support) / d.c;
  const double objective = (0.5 * xpx + qx) / d.c + p.r;
  it->eps_p = 0.9 * (s.eps_abs + s.eps_rel * ax_norm);
  it->eps_d = 0.9 * (s.eps_abs + s.eps_rel * dnorm);
  // The relative gap is held to a fifth of eps·max(1, |f|): the objective's error can
  // be a few times the gap where many multipliers meet a small primal residual (LISWET2
  // was accepted at 0.9: gap 2.2e-5, |f − f*| = 6.6e-5 for eps·|f| = 2.5e-5).
  it->eps_g = 0.2 * std::max(s.eps_abs, s.eps_rel) * std::max(1.0, std::abs(objective));
  const int sides = rows.n_ineq_sides;
  it->mu = sides > 0 ? mu / sides : 0.0;
  if (s.verbose) {
    std::fprintf(stderr,
                 "ipm %4d  prim %.3e  dual %.3e  gap %.3e  mu %.2e  rho %.1e  "
                 "delta %.1e  step %.2e %.2e\n",
                 it->iter, it->prim, it->dual, it->gap, it->mu, rho, delta, it->last_ap,
                 it->last_ad);
  }
}

bool IpmSolver::Workspace::Converged(const QpSettings& s, Iteration* it,
                                     QpResult* result) {
  const double prim = it->prim, dual = it->dual, gap = it->gap;
  if (!std::isfinite(prim) || !std::isfinite(dual) || !std::isfinite(gap)) {
    it->status = QpStatus::kNumericalError;
    result->message = "interior-point iterates diverged";
    return true;
  }
  // The gap is driven to eps_abs absolute where it can be (the criterion where the
  // optimal value is unknown); a relative gap ≤ eps·max(1, |f|) is accepted once it
  // has held for relative_gap_iterations iterations or stops halving (large |f|, where
  // rounding bounds the absolute gap), and kept as a fallback should the iterate
  // lose the tolerances afterwards.
  if (prim <= it->eps_p && dual <= it->eps_d && gap <= 0.9 * s.eps_abs) {
    it->status = QpStatus::kSolved;
    return true;
  }
  if (prim <= it->eps_p && dual <= it->eps_d && gap <= it->eps_g) {
    if (!it->have_fallback || gap < it->fallback_gap) {
      fallback_x = x;
      fallback_y = yfull;
      it->fallback_gap = gap;
      it->have_fallback = true;
    }
    if (++it->relative_ok >= opt.relative_gap_iterations ||
        gap > 0.5 * it->previous_gap) {
      it->status = QpStatus::kSolved;
      return true;
    }
  } else {
    it->relative_ok = 0;
  }
  it->previous_gap = gap;
  return false;
}

void IpmSolver::Workspace::AdaptToStalls(Iteration* it) const {
  const double prim = it->prim, dual = it->dual, gap = it->gap;
  const double eps_p = it->eps_p, eps_d = it->eps_d, eps_g = it->eps_g;
  // Stalled residuals at a small μ: the steps are limited by the conditioning of K,
  // so the centring floor is raised (by 100, up to mu_floor × the relative gap
  // tolerance) — PRIMALC8 and QBEACONF stall where WHLIPBAL* need the absolute gap.
  if (prim <= eps_p && dual <= eps_d && gap > eps_g) {
    // Feasible to the tolerances, but the gap grows or stalls: the multipliers grow
    // and absorb the primal steps (δ dz) while Σ z·r stays large (LISWET).
    it->gap_stalled = gap > 0.7 * it->gap_before ? it->gap_stalled + 1 : 0;
    if (it->gap_stalled >= 5) {
      it->delta_floor = std::max(opt.delta_min, 1e-1 * it->delta_floor);
      it->gap_stalled = 0;
    }
  }
  it->gap_before = gap;
  // The primal residual stalls (not halved in primal_stall_iterations) once δ is at its
  // floor, above a hundredth of its tolerance: the method of multipliers moves the
  // iterate by about δ·z per iteration, so δ goes lower (LISWET8–12 otherwise take
  // hundreds to thousands of iterations at δ = 1e-9 while the gap grows).
  if (prim > 1e-2 * eps_p && delta <= it->delta_floor &&
      it->delta_floor > opt.delta_min) {
    if (it->prim_window.Stalled(prim, opt.primal_stall_iterations))
      it->delta_floor = std::max(opt.delta_min, 1e-1 * it->delta_floor);
  } else {
    it->prim_window.Restart(prim);
  }
  // The dual residual stalls (not halved in dual_stall_iterations) at an iterate
  // feasible to its tolerance: where neither P nor an active bound curves the
  // objective (a linear variable away from its bound, QSIERRA; a free one in redundant
  // equalities, QBEACONF) the step is the proximal one, about −r_d/ρ, and ρ's floor is
  // set against the scaled cost, 1/c times larger against P and q when the cost
  // scaling c is small (2e-5 on QSIERRA). So the Newton matrix takes cρ and δ/c from
  // then on (reg_balance: ρδ, whose product bounds the LDLᵀ's accuracy, kept), and at
  // a further stall ρ's floor goes a decade lower, to delta_min.
  if (prim <= eps_p && dual > eps_d &&
      (it->rho_floor > opt.delta_min || (reg_balance == 1.0 && d.c < 1.0))) {
    if (it->dual_window.Stalled(dual, opt.dual_stall_iterations)) {
      if (reg_balance == 1.0 && d.c < 1.0) {
        it->rebalance = true;
      } else {
        it->rho_floor = std::max(opt.delta_min, 1e-1 * it->rho_floor);
      }
    }
  } else {
    it->dual_window.Restart(dual);
  }
  const int sides = d.rows.n_ineq_sides;
  if ((prim > eps_p || dual > eps_d) && it->mu * sides / d.c <= 10.0 * it->mu_floor) {
    const double worst = std::max(prim / eps_p, dual / eps_d);
    it->stalled = worst > 0.5 * it->previous_worst ? it->stalled + 1 : 0;
    it->previous_worst = std::min(it->previous_worst, worst);
    if (it->stalled >= 3) {
      it->mu_floor = std::min(100.0 * it->mu_floor, opt.mu_floor * eps_g);
      it->stalled = 0;
      it->previous_worst = kInf;
    }
  }
}

void IpmSolver::Workspace::SetSideWeights() {
  const IpmRows& rows = d.rows;
  for (const IpmRows::RowRun& run : rows.ineq_runs) {
    for (int i = run.begin; i < run.end; ++i) {
      gu[i] = rows.has_u[i] ? 1.0 / (su[i] / zu[i] + delta / reg_balance) : 0.0;
      gl[i] = rows.has_l[i] ? 1.0 / (sl[i] / zl[i] + delta / reg_balance) : 0.0;
      nt.theta[i] = gu[i] + gl[i];
    }
  }
}

bool IpmSolver::Workspace::FactorNewtonMatrix() {
  SetSideWeights();
  bool factored = Factor();
  while (!factored && (rho < opt.reg_max || delta < opt.reg_max)) {
    rho = std::min(opt.reg_max, 100.0 * rho);
    delta = std::min(opt.reg_max, 100.0 * delta);
    SetSideWeights();
    factored = Factor();
  }
  return factored;
}

bool IpmSolver::Workspace::ComputeStep(const Iteration& it, double* alpha_p,
                                       double* alpha_d) {
  const IpmRows& rows = d.rows;
  const int sides = rows.n_ineq_sides;
  // Predictor (affine scaling): r_c = s∘z.
  nt.rhs_x = -rd;
  nt.rhs_e = -rp;
  // c of row i from rcu, rcl (written in the same pass).
  const auto set_c = [&](int i) {
    const double eu = rows.has_u[i] ? gu[i] * (ru[i] - rcu[i] / zu[i]) : 0.0;
    const double el = rows.has_l[i] ? gl[i] * (rl[i] - rcl[i] / zl[i]) : 0.0;
    nt.cvec[i] = eu - el;
  };
  *alpha_p = 1.0;
  *alpha_d = 1.0;
  if (sides > 0) {
    for (const IpmRows::RowRun& run : rows.ineq_runs) {
      for (int i = run.begin; i < run.end; ++i) {
        rcu[i] = su[i] * zu[i];
        rcl[i] = sl[i] * zl[i];
        set_c(i);
      }
    }
    engine->Solve(&nt);
    double ap = 1.0;
    double ad = 1.0;
    RecoverWithSteps(1.0, &ap, &ad);
    double mu_aff = 0.0;
    for (const IpmRows::RowRun& run : rows.ineq_runs) {
      for (int i = run.begin; i < run.end; ++i) {
        if (rows.has_u[i]) mu_aff += (su[i] + ap * dsu[i]) * (zu[i] + ad * dzu[i]);
        if (rows.has_l[i]) mu_aff += (sl[i] + ap * dsl[i]) * (zl[i] + ad * dzl[i]);
      }
    }
    mu_aff /= sides;
    // The centring target σμ is kept above what the tolerance needs (mu_floor times the
    // gap tolerance, scaled, spread over the sides): driving μ further only makes K
    // ill-conditioned and the steps inaccurate (PRIMALC8 stalled at μ = 1e-300).
    const double mu = it.mu;
    const double sigma = std::pow(std::clamp(mu_aff / mu, 0.0, 1.0), 3);
    const double target = std::max(sigma * mu, it.mu_floor * d.c / sides);
    // Corrector: r_c = s∘z − σμ + Δs_aff∘Δz_aff.
    for (const IpmRows::RowRun& run : rows.ineq_runs) {
      for (int i = run.begin; i < run.end; ++i) {
        rcu[i] = rows.has_u[i] ? su[i] * zu[i] - target + dsu[i] * dzu[i] : 0.0;
        rcl[i] = rows.has_l[i] ? sl[i] * zl[i] - target + dsl[i] * dzl[i] : 0.0;
        set_c(i);
      }
    }
  }
  engine->Solve(&nt);
  // Fraction to the boundary: τ times the longest step, at most 1.
  double ap = 1.0 / opt.tau;
  double ad = 1.0 / opt.tau;
  RecoverWithSteps(1.0 / opt.tau, &ap, &ad);
  if (!nt.dx.allFinite() || !nt.dyw.allFinite()) return false;
  if (sides > 0) {
    *alpha_p = std::min(1.0, opt.tau * ap);
    *alpha_d = std::min(1.0, opt.tau * ad);
  }
  return true;
}

// Certificates from the steps: δx = α_p dx, δy = α_d dy (unscaled, as in OSQP).
void IpmSolver::Workspace::UpdateCertificates(Iteration* it) {
  const IpmRows& rows = d.rows;
  const int n = d.n;
  const int m = d.m;
  // Each certificate needs its residual above the tolerance first: where it is not,
  // the pass over the steps is skipped (its count is reset all the same).
  double ynorm = 0.0;
  double support = 0.0;
  const bool primal_open = it->prim > it->eps_p;
  for (int i = 0; i < m && primal_open; ++i) {
    double dy = 0.0;
    if (rows.kind[i] == kEqualityRow) {
      dy = nt.dyw[i];
    } else if (rows.IsInequality(i)) {
      dy = dzu[i] - dzl[i];
      if (!rows.has_u[i]) dy = std::min(dy, 0.0);  // Onto the polar of the recession
      if (!rows.has_l[i]) dy = std::max(dy, 0.0);  // cone of [l, u] (OSQP 1.0).
    }
    step_y[i] = dy;
    ynorm = std::max(ynorm, std::abs(dy) * d.E[i]);
    if (dy > 0.0) support += dy * d.u[i];
    if (dy < 0.0) support += dy * d.l[i];
  }
  bool cert = primal_open && ynorm > 1e-30 && std::isfinite(support) &&
              support < -opt.eps_infeasible * ynorm;
  if (cert) {
    MultiplyTransposed(d.A, step_y, &tmp_n);
    for (int j = 0; j < n && cert; ++j)
      cert = std::abs(tmp_n[j]) / d.D[j] <= opt.eps_infeasible * ynorm;
  }
  it->primal_inf = cert ? it->primal_inf + 1 : 0;

  double xnorm = 0.0;
  const bool dual_open = it->dual > it->eps_d;
  for (int j = 0; j < n && dual_open; ++j)
    xnorm = std::max(xnorm, std::abs(nt.dx[j]) * d.D[j]);
  cert = dual_open && xnorm > 1e-30 && d.q.dot(nt.dx) < -d.c * opt.eps_infeasible * xnorm;
  if (cert) {
    Multiply(d.P, nt.dx, &tmp_n);
    for (int j = 0; j < n && cert; ++j)
      cert = std::abs(tmp_n[j]) / d.D[j] <= d.c * opt.eps_infeasible * xnorm;
  }
  if (cert) engine->CompleteRowProducts(nt.dx, &nt.adx);
  for (int i = 0; i < m && cert; ++i) {
    if (rows.kind[i] == kFreeRow) continue;
    const double v = nt.adx[i] / d.E[i];
    const double tol = opt.eps_infeasible * xnorm;
    if (rows.kind[i] == kEqualityRow) cert = std::abs(v) <= tol;
    if (rows.has_u[i] && v > tol) cert = false;
    if (rows.has_l[i] && v < -tol) cert = false;
  }
  it->dual_inf = cert ? it->dual_inf + 1 : 0;
}

void IpmSolver::Workspace::TakeStep(double alpha_p, double alpha_d) {
  const IpmRows& rows = d.rows;
  x += alpha_p * nt.dx;
  for (const IpmRows::RowRun& run : rows.eq_runs) {
    for (int i = run.begin; i < run.end; ++i) y[i] += alpha_d * nt.dyw[i];
  }
  for (const IpmRows::RowRun& run : rows.ineq_runs) {
    for (int i = run.begin; i < run.end; ++i) {
      if (rows.has_u[i]) {
        su[i] = std::max(su[i] + alpha_p * dsu[i], 1e-300);
        zu[i] = std::max(zu[i] + alpha_d * dzu[i], 1e-300);
      }
      if (rows.has_l[i]) {
        sl[i] = std::max(sl[i] + alpha_p * dsl[i], 1e-300);
        zl[i] = std::max(zl[i] + alpha_d * dzl[i], 1e-300);
      }
    }
  }
}

void IpmSolver::Workspace::FollowBarrier(const Iteration& it) {
  const IpmRows& rows = d.rows;
  const int sides = rows.n_ineq_sides;
  double mu_new = 0.0;
  for (const IpmRows::RowRun& run : rows.ineq_runs) {
    for (int i = run.begin; i < run.end; ++i) mu_new += su[i] * zu[i] + sl[i] * zl[i];
  }
  mu_new = sides > 0 ? mu_new / sides : 0.0;
  const double mu = it.mu;
  const double factor = sides > 0 && mu > 0.0 ? std::clamp(mu_new / mu, 0.1, 0.5) : 0.1;
  rho = std::max(it.rho_floor, factor * rho);
  delta = std::max(it.delta_floor, factor * delta);
}

void IpmSolver::Workspace::Finish(const QpSettings& s, Iteration* it, QpResult* result) {
  const int n = d.n;
  const int m = d.m;
  QpStatus& status = it->status;
  it->iter = std::min(it->iter, s.max_iterations);
  if ((status == QpStatus::kMaxIterations || status == QpStatus::kTimeLimit ||
       status == QpStatus::kNumericalError) &&
      it->prim <= opt.inaccurate_factor * it->eps_p &&
      it->dual <= opt.inaccurate_factor * it->eps_d &&
      it->gap <= opt.inaccurate_factor * it->eps_g) {
    status = QpStatus::kSolvedInaccurate;
  }
  if (it->have_fallback && status != QpStatus::kSolved) {
    x = fallback_x;
    yfull = fallback_y;
    status = QpStatus::kSolved;
  }
  result->x.resize(n);
  result->y.resize(m);
  for (int j = 0; j < n; ++j) result->x[j] = d.D[j] * x[j];
  for (int i = 0; i < m; ++i) result->y[i] = d.E[i] * yfull[i] / d.c;
  if (status == QpStatus::kPrimalInfeasible || status == QpStatus::kDualInfeasible) {
    // The certificate's direction, not a solution.
    result->message = status == QpStatus::kPrimalInfeasible
                          ? "multiplier steps certify primal infeasibility"
                          : "primal steps certify an unbounded objective";
  }
  result->status = status;
  result->iterations = it->iter;
  if (status == QpStatus::kSolved || status == QpStatus::kSolvedInaccurate) {
    ws.Remember(result->x, result->y);
  }
}

IpmSolver::IpmSolver() : w_(std::make_unique<Workspace>()) {}
IpmSolver::~IpmSolver() = default;

namespace {

bool EngineIs(const std::unique_ptr<internal::IpmLinearEngine>& e, IpmEngine kind) {
  return e != nullptr && e->kind() == kind;
}

}  // namespace

bool IpmSolver::uses_dense_path() const {
  return w_->ok && EngineIs(w_->engine, IpmEngine::kDense);
}
bool IpmSolver::uses_normal_equations() const {
  return w_->ok && EngineIs(w_->engine, IpmEngine::kNormal);
}
bool IpmSolver::uses_riccati() const {
  return w_->ok && EngineIs(w_->engine, IpmEngine::kRiccati);
}
int IpmSolver::factorizations() const { return w_->factorizations; }
const IpmProfile& IpmSolver::profile() const { return w_->profile; }
void IpmSolver::set_profiling(bool on) { w_->profiling = on; }

std::string_view IpmProfile::name(Phase phase) {
  static constexpr std::array<std::string_view, kPhaseCount> kNames = {
      "scaling",       "analysis", "convexity",  "start", "residuals",    "assembly",
      "factorization", "solve",    "refinement", "step",  "certificates", "other"};
  return phase >= 0 && phase < kPhaseCount ? kNames[phase] : "?";
}

QpCapability IpmSolver::DoCanSolve(const QpProblem& problem) const {
  // A call on the solver's own copy of the problem (Setup's, whose DoSetup comes next)
  // keeps the Riccati check's work in the workspace; a call on other data writes
  // nothing. The updates clear it, so only a Setup's DoSetup takes it.
  const bool from_setup = &problem == &this->problem();
  if (settings().ipm.dense_kernels == IpmDenseKernels::kAvx2 &&
      !internal::CpuHasAvx2Fma())
    return {false, "ipm: dense_kernels avx2 needs a CPU with AVX2 and FMA"};
  if (from_setup) w_->checked = false;
  switch (settings().ipm.engine) {
    case IpmEngine::kRiccati: {
      if (!problem.stages) {
        return {false, "ipm: engine riccati needs a QP with stages (QpProblem::stages)"};
      }
      IpmStageMap map;
      SparseMatrixd P = IpmEngineMatrix(problem.P);
      SparseMatrixd A = IpmEngineMatrix(problem.A);
      std::string why =
          internal::CheckIpmStages(*problem.stages, P, A, problem.l, problem.u, &map);
      if (!why.empty()) return {false, "ipm: engine riccati: " + why};
      if (from_setup) {
        Workspace& w = *w_;
        w.checked_P0.swap(P);  // Eigen 3.4's SparseMatrix has no move: std::move copies.
        w.checked_A0.swap(A);
        w.checked_map = std::move(map);
        w.checked = true;
      }
      return {};
    }
    case IpmEngine::kDense:
      if (problem.n() > settings().ipm.dense_max_n) {
        return {false, "ipm: engine dense takes at most " +
                           std::to_string(settings().ipm.dense_max_n) +
                           " variables, the QP has " + std::to_string(problem.n())};
      }
      return {};
    default:
      return {};
  }
}

void IpmSolver::DoSetup() {
  Workspace& w = *w_;
  internal::IpmData& d = w.d;
  const QpProblem& p = problem();
  w.opt = settings().ipm;
  w.profile = IpmProfile{};
  const internal::IpmProfileScope profile_scope(&w.profile, w.profiling);
  const IpmEngine engine = w.opt.engine;
  w.engine.reset();
  w.ok = false;
  w.error.clear();
  w.ws.Forget();
  w.factorizations = 0;
  d.n = p.n();
  d.m = p.m();
  // The engine (see the file comment): Riccati where the stages fit, else as chosen.
  std::string stage_why = "the QP has no stages";
  if (w.checked) {  // Setup's DoCanSolve checked this problem (engine riccati).
    d.P0.swap(w.checked_P0);
    d.A0.swap(w.checked_A0);
    SparseMatrixd().swap(w.checked_P0);  // frees the previous set-up's matrices
    SparseMatrixd().swap(w.checked_A0);
    d.stage_map = std::move(w.checked_map);
    w.checked = false;
    stage_why.clear();
  } else {
    const IpmPhase phase(IpmProfile::kAnalysis);
    d.P0 = IpmEngineMatrix(p.P);
    d.A0 = IpmEngineMatrix(p.A);
    if (p.stages && (engine == IpmEngine::kAuto || engine == IpmEngine::kRiccati))
      stage_why = internal::CheckIpmStages(*p.stages, d.P0, d.A0, p.l, p.u, &d.stage_map);
  }
  {
    const IpmPhase phase(IpmProfile::kAnalysis);
    d.rows.Classify(d.A0, p.l, p.u);
  }
  if (engine == IpmEngine::kRiccati && !stage_why.empty()) {
    // Only after UpdateVectors turned a dynamics row into an inequality (DoCanSolve
    // checked the rest).
    w.error = "ipm: engine riccati: " + stage_why;
    return;
  }
  d.q = p.q;
  d.l.resize(d.m);
  d.u.resize(d.m);
  {
    const IpmPhase phase(IpmProfile::kScaling);
    // kSpeed: a QP that goes to the dense engine at once (MPC-sized, full P) takes at
    // most 5 Ruiz passes (the MPC benchmark set: the same iterations as with 10); one
    // whose stages fit (the Riccati engine) takes none, as HPIPM scales nothing (the
    // scaling family: the same iterations, objectives within 2e-10 relative).
    const bool speed = w.opt.mode == IpmMode::kSpeed;
    const bool fewer_passes = speed && engine == IpmEngine::kAuto && !stage_why.empty() &&
                              internal::IpmClearlyDense(d, w.opt);
    w.scaling_passes = speed && stage_why.empty() ? 0
                       : fewer_passes             ? std::min(w.opt.scaling_iterations, 5)
                                                  : w.opt.scaling_iterations;
    w.Scale();
    w.ScaleVectors(p);
  }
  w.Allocate();
  internal::IpmEngineRequest request;
  request.engine = engine;
  request.stages_fit = stage_why.empty();
  request.stages = p.stages ? &*p.stages : nullptr;
  request.dense_storage = p.P.is_dense() && p.A.is_dense();
  request.verbose = settings().verbose;
  request.settings = w.opt;
  {
    const IpmPhase phase(IpmProfile::kAnalysis);
    w.engine = internal::MakeIpmLinearEngine(request, d, &w.error);
  }
  if (w.engine == nullptr) return;
  FinishSetup();
}

// New values of P and A: the KKT and Riccati engines keep their symbolic analysis (the
// LDLᵀ's ordering and pattern, the stage blocks) when the nonzero pattern stays (exact
// zeros are dropped, so a value turning zero is a new pattern); the Ruiz scaling, the
// scaled values and the convexity test are redone. Otherwise, and for the dense and
// normal-equations engines, it is set up again.
void IpmSolver::DoUpdateMatrices() {
  Workspace& w = *w_;
  internal::IpmData& d = w.d;
  w.checked = false;  // Only Setup's DoSetup takes DoCanSolve's work.
  const QpProblem& p = problem();
  if (!w.ok || !w.engine->KeepsAnalysis()) {
    DoSetup();
    return;
  }
  // The new values go into next_P0 and next_A0, which have d's pattern (a copy of it
  // the first time): a values-only update of the same pattern allocates nothing.
  SparseMatrixd& P0 = w.next_P0;
  SparseMatrixd& A0 = w.next_A0;
  if (!SamePattern(P0, d.P0)) P0 = d.P0;
  if (!SamePattern(A0, d.A0)) A0 = d.A0;
  if (!EngineValuesInto(p.P, &P0) || !EngineValuesInto(p.A, &A0) ||
      !w.engine->AcceptsValues(p, P0, A0)) {
    DoSetup();
    return;
  }
  d.P0.swap(P0);
  d.A0.swap(A0);
  w.ws.Forget();
  w.factorizations = 0;
  d.q = p.q;
  w.profile = IpmProfile{};
  const internal::IpmProfileScope profile_scope(&w.profile, w.profiling);
  {
    const IpmPhase phase(IpmProfile::kScaling);
    w.Scale();  // As many passes as the set-up took.
    w.ScaleVectors(p);
  }
  w.engine->UpdateValues();
  w.ok = false;
  FinishSetup();
}

void IpmSolver::DoUpdateVectors() {
  Workspace& w = *w_;
  w.checked = false;  // Only Setup's DoSetup takes DoCanSolve's work.
  const QpProblem& p = problem();
  // A row changing between equality, inequality and free changes K: set up again.
  IpmRows& rows = w.d.rows;
  w.old_kind = rows.kind;  // sized once: no allocation when the rows stay
  w.old_l = rows.has_l;
  w.old_u = rows.has_u;
  rows.Classify(w.d.A0, p.l, p.u);
  if (rows.kind != w.old_kind || rows.has_l != w.old_l || rows.has_u != w.old_u) {
    const internal::QpWarmStart kept = w.ws;
    DoSetup();
    w.ws.KeepAcrossSetup(kept, w.ok);
    return;
  }
  w.ScaleVectors(p);
}

void IpmSolver::DoWarmStart(const Eigen::VectorXd& x, const Eigen::VectorXd& y) {
  w_->ws.Give(x, y);
}

// The convexity test (a P it refuses is rejected), then the solver is ready.
void IpmSolver::FinishSetup() {
  Workspace& w = *w_;
  const IpmPhase phase(IpmProfile::kConvexity);
  if (!w.engine->CheckConvex(ConvexityShift(w.d.P0))) {
    RejectProblem(NotConvexMessage(problem().P));
    return;
  }
  w.ws.Reset(w.d.n, w.d.m);
  w.ok = true;
}

// The iteration: measure the iterate and stop when it is solved, infeasible or out of
// iterations or time; else factor the Newton matrix, take Mehrotra's step, count the
// certificates and let the proximal weights follow μ.
void IpmSolver::DoSolve(QpResult* result) {
  Workspace& w = *w_;
  const QpSettings& s = settings();
  const QpProblem& p = problem();
  if (!internal::QpSetupSucceeded(w.ok, w.error, result)) return;
  const internal::QpSolveClock clock(s.time_limit_s);
  w.factorizations = 0;
  // The solve's phases and counts start afresh; the set-up's are kept.
  for (int ph = IpmProfile::kStart; ph < IpmProfile::kPhaseCount; ++ph)
    w.profile.seconds[ph] = 0.0;
  w.profile.factorizations = w.profile.solves = w.profile.refinements = 0;
  w.profile.residuals = 0;
  const internal::IpmProfileScope profile_scope(&w.profile, w.profiling);
  w.rho = w.opt.rho_init;
  w.delta = w.opt.delta_init;
  w.reg_balance = 1.0;

  {
    const IpmPhase phase(IpmProfile::kStart);
    if (w.ws.Warm(s.warm_start)) {
      w.WarmStartPoint(w.ws.x, &w.ws.y);
      // Closer to the solution: start with smaller regularization.
      w.rho = std::max(w.opt.reg_min, 1e-2 * w.opt.rho_init);
      w.delta = std::max(w.opt.delta_min, 1e-2 * w.opt.delta_init);
    } else {
      w.ColdStart();
    }
    w.ws.Consumed();
    w.ZeroOffRows();
  }

  Iteration it;
  it.mu_floor = 0.1 * s.eps_abs;
  it.delta_floor = w.opt.reg_min;
  it.rho_floor = w.opt.reg_min;
  for (it.iter = 0; it.iter <= s.max_iterations; ++it.iter) {
    {
      const IpmPhase phase(IpmProfile::kResiduals);
      w.ComputeResiduals();
      w.Measure(s, p, &it);
      if (w.Converged(s, &it, result)) break;
      w.AdaptToStalls(&it);
      if (it.rebalance) {
        w.reg_balance = w.d.c;
        it.rebalance = false;
      }
    }
    if (it.primal_inf >= w.opt.infeasible_iterations) {
      it.status = QpStatus::kPrimalInfeasible;
      break;
    }
    if (it.dual_inf >= w.opt.infeasible_iterations) {
      it.status = QpStatus::kDualInfeasible;
      break;
    }
    if (it.iter == s.max_iterations) break;
    // An iteration cannot be interrupted: none is started that the last one's time
    // says would overrun the limit.
    const double now = clock.elapsed();
    if (clock.timed() &&
        (now > s.time_limit_s || now + it.iteration_time > s.time_limit_s)) {
      it.status = QpStatus::kTimeLimit;
      break;
    }
    it.iteration_start = now;

    const IpmPhase step_phase(IpmProfile::kStep);
    if (!w.FactorNewtonMatrix()) {
      it.status = QpStatus::kNumericalError;
      result->message = "the regularized KKT matrix could not be factored";
      break;
    }
    double alpha_p = 1.0;
    double alpha_d = 1.0;
    if (!w.ComputeStep(it, &alpha_p, &alpha_d)) {
      it.status = QpStatus::kNumericalError;
      result->message = "the Newton step is not finite";
      break;
    }
    {
      const IpmPhase phase(IpmProfile::kCertificates);
      w.UpdateCertificates(&it);
    }
    it.iteration_time = clock.elapsed() - it.iteration_start;

    it.last_ap = alpha_p;
    it.last_ad = alpha_d;
    w.TakeStep(alpha_p, alpha_d);
    if (std::max(alpha_p, alpha_d) < 1e-8) {
      if (++it.failures > 5) {
        it.status = QpStatus::kNumericalError;
        result->message = "interior-point steps stalled";
        break;
      }
      w.rho = std::min(w.opt.reg_max, 100.0 * w.rho);
      w.delta = std::min(w.opt.reg_max, 100.0 * w.delta);
      continue;
    }
    w.FollowBarrier(it);
  }
  w.Finish(s, &it, result);
}

std::unique_ptr<QpSolver> MakeIpmSolver() { return std::make_unique<IpmSolver>(); }

}  // namespace ampc
