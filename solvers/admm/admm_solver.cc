#include "ampc/solvers/admm/admm_solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "ampc/solvers/linalg/csc_kernels_internal.h"
#include "ampc/solvers/linalg/ruiz_scaling_internal.h"
#include "ampc/solvers/linalg/sparse_ldl_internal.h"
#include "ampc/solvers/qp/qp_solve_prologue_internal.h"

namespace ampc {

namespace {

using internal::Multiply;
using internal::MultiplyTransposed;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kSigma = 1e-6;                // Proximal term σ on x (OSQP default).
constexpr double kRhoMin = 1e-6;               // ρ of free rows, and lower clamp.
constexpr double kRhoMax = 1e6;                // Upper clamp of ρ.
constexpr double kEqualityRhoFactor = 1e3;     // ρ multiplier on equality rows.
constexpr double kEqualityTolerance = 1e-4;    // Scaled u − l below which a row is "=".
constexpr double kEpsPrimalInfeasible = 1e-6;  // OSQP: 1e-4 (see the header).
constexpr double kEpsDualInfeasible = 1e-6;    // OSQP: 1e-4 (see the header).
constexpr int kCheckInterval = 5;              // Termination check every 5 iterations.
constexpr int kAdaptInterval = 25;             // ρ adaptation considered every 25.
constexpr double kAdaptTolerance = 5.0;        // Refactorize when ρ changes by 5×.
constexpr double kPolishDelta = 1e-6;          // Regularization of the polish KKT.
constexpr int kPolishRefinements = 8;          // Iterative refinement steps.
constexpr int kPolishRounds = 4;               // Active-set corrections per polish.
constexpr int kInfeasibleChecks = 4;        // Consecutive checks a certificate must hold.
constexpr double kInaccurateFactor = 10.0;  // Relaxed tolerance for "inaccurate".

// Copies the values of `m` into `pattern` (same sizes). Returns false when `m` has a
// nonzero outside the pattern (then `pattern` is unspecified).
bool GatherValues(const QpMatrix& m, SparseMatrixd* pattern) {
  int* outer = pattern->outerIndexPtr();
  int* inner = pattern->innerIndexPtr();
  double* val = pattern->valuePtr();
  if (!m.is_dense()) {
    const SparseMatrixd& s = m.sparse();
    if (s.nonZeros() != pattern->nonZeros() ||
        !std::equal(outer, outer + pattern->cols() + 1, s.outerIndexPtr()) ||
        !std::equal(inner, inner + pattern->nonZeros(), s.innerIndexPtr())) {
      return false;
    }
    std::copy(s.valuePtr(), s.valuePtr() + s.nonZeros(), val);
    return true;
  }
  const Eigen::MatrixXd& d = m.dense();
  for (int j = 0; j < d.cols(); ++j) {
    int k = outer[j];
    for (int i = 0; i < d.rows(); ++i) {
      if (k < outer[j + 1] && inner[k] == i) {
        val[k++] = d(i, j);
      } else if (d(i, j) != 0.0) {
        return false;
      }
    }
  }
  return true;
}

}  // namespace

struct AdmmSolver::Workspace {
  int n = 0;
  int m = 0;
  bool ok = false;  // Setup succeeded numerically.
  std::string error;
  int factorizations = 0;
  double factor_time_s = 0.0;  // Wall time of the last numeric factorization.

  // Unscaled matrices (the pattern and values of the problem) and the scaled copies.
  SparseMatrixd P0, A0, P, A;
  // Scaling: x = D x̄, z = E⁻¹ z̄, y = E ȳ / c, cost scaled by c.
  Eigen::VectorXd D, Dinv, E, Einv;
  double c = 1.0;
  Eigen::VectorXd q, l, u;  // Scaled vectors (±∞ for absent bounds).
  internal::RuizScaling ruiz;

  // ρ per row and its type: -1 free, 0 inequality, 1 equality.
  double rho = 0.1;
  Eigen::VectorXd rho_vec, rho_inv;
  std::vector<signed char> row_type;

  // KKT matrix (both triangles, CSC), maps from P and A entries into it.
  std::vector<int> kp, ki;
  std::vector<double> kx, kx_polish;
  std::vector<int> p_map, a_map, at_map, diag;
  internal::SparseLdl ldl;
  internal::SparseLdl::Factor admm_factor, polish_factor;

  // Iterates (scaled) and work vectors.
  Eigen::VectorXd x, z, y, x_prev, y_prev, rhs, ax, px, aty, dx, dy, tmp_m, tmp_n;
  // Polish work.
  std::vector<signed char> active;  // -1 lower, +1 upper, 0 inactive.
  Eigen::VectorXd sol, res, x_pol, y_pol, z_pol;

  internal::QpWarmStart ws;  // Warm start (unscaled): previous solution or given.
  Eigen::VectorXd ws_z;      // With the previous solution: its z (unscaled).

  void BuildKktPattern();
  void Scale(int iterations);
  void ScaleVectors(const QpProblem& problem);
  bool SetRhoVector();  // Returns whether any row changed type.
  void FillAdmmKkt();
  void FillPolishKkt();
  bool FactorAdmm();
  bool PositiveSemidefinite(double shift);

  struct Residuals {
    double prim = 0, dual = 0, eps_prim = 0, eps_dual = 0;
    double prim_scaled = 0, dual_scaled = 0, prim_norm_scaled = 0, dual_norm_scaled = 0;
  };
  Residuals ComputeResiduals(const QpSettings& s);
  bool PrimalInfeasible();
  bool DualInfeasible();
  bool Polish(const QpSettings& s);
};

void AdmmSolver::Workspace::BuildKktPattern() {
  const int nk = n + m;
  std::vector<int> count(nk, 0);
  const int* p_outer = P.outerIndexPtr();
  const int* p_inner = P.innerIndexPtr();
  const int* a_outer = A.outerIndexPtr();
  const int* a_inner = A.innerIndexPtr();
  for (int j = 0; j < n; ++j) {
    bool has_diag = false;
    for (int k = p_outer[j]; k < p_outer[j + 1]; ++k) has_diag |= p_inner[k] == j;
    count[j] = (p_outer[j + 1] - p_outer[j]) + (has_diag ? 0 : 1) +
               (a_outer[j + 1] - a_outer[j]);
    for (int k = a_outer[j]; k < a_outer[j + 1]; ++k) ++count[n + a_inner[k]];
  }
  for (int i = 0; i < m; ++i) ++count[n + i];  // Diagonal −1/ρ.
  kp.assign(nk + 1, 0);
  for (int j = 0; j < nk; ++j) kp[j + 1] = kp[j] + count[j];
  ki.assign(std::max(1, kp[nk]), 0);
  kx.assign(ki.size(), 0.0);
  kx_polish.assign(ki.size(), 0.0);
  p_map.assign(P.nonZeros(), 0);
  a_map.assign(A.nonZeros(), 0);
  at_map.assign(A.nonZeros(), 0);
  diag.assign(nk, 0);
  std::vector<int> next(m, 0);
  for (int i = 0; i < m; ++i) next[i] = kp[n + i];
  for (int j = 0; j < n; ++j) {
    int pos = kp[j];
    bool diag_done = false;
    for (int k = p_outer[j]; k < p_outer[j + 1]; ++k) {
      const int i = p_inner[k];
      if (!diag_done && i > j) {
        diag[j] = pos;
        ki[pos++] = j;
        diag_done = true;
      }
      if (i == j) {
        diag[j] = pos;
        diag_done = true;
      }
      p_map[k] = pos;
      ki[pos++] = i;
    }
    if (!diag_done) {
      diag[j] = pos;
      ki[pos++] = j;
    }
    for (int k = a_outer[j]; k < a_outer[j + 1]; ++k) {
      a_map[k] = pos;
      ki[pos++] = n + a_inner[k];
      const int row = a_inner[k];
      at_map[k] = next[row];
      ki[next[row]++] = j;
    }
  }
  for (int i = 0; i < m; ++i) {
    diag[n + i] = next[i];
    ki[next[i]] = n + i;
  }
}

// Ruiz equilibration with cost scaling (RuizScaling) of the scaled copies P, A.
void AdmmSolver::Workspace::Scale(int iterations) {
  std::copy(P0.valuePtr(), P0.valuePtr() + P0.nonZeros(), P.valuePtr());
  std::copy(A0.valuePtr(), A0.valuePtr() + A0.nonZeros(), A.valuePtr());
  ruiz.Equilibrate(&P, &A, q, iterations);  // q holds the unscaled q on entry.
  D = ruiz.D();
  E = ruiz.E();
  c = ruiz.c();
  Dinv = D.cwiseInverse();
  Einv = E.cwiseInverse();
}

void AdmmSolver::Workspace::ScaleVectors(const QpProblem& problem) {
  q = c * D.cwiseProduct(problem.q);
  for (int i = 0; i < m; ++i) {
    l[i] = problem.l[i] <= -kQpInfinity ? -kInf : E[i] * problem.l[i];
    u[i] = problem.u[i] >= kQpInfinity ? kInf : E[i] * problem.u[i];
  }
}

bool AdmmSolver::Workspace::SetRhoVector() {
  bool changed = false;
  for (int i = 0; i < m; ++i) {
    signed char type = 0;
    if (l[i] == -kInf && u[i] == kInf) {
      type = -1;
    } else if (u[i] - l[i] < kEqualityTolerance) {
      type = 1;
    }
    changed |= type != row_type[i];
    row_type[i] = type;
    rho_vec[i] = type == -1 ? kRhoMin : type == 1 ? kEqualityRhoFactor * rho : rho;
    rho_inv[i] = 1.0 / rho_vec[i];
  }
  return changed;
}

void AdmmSolver::Workspace::FillAdmmKkt() {
  std::fill(kx.begin(), kx.end(), 0.0);
  for (int k = 0; k < P.nonZeros(); ++k) kx[p_map[k]] += P.valuePtr()[k];
  for (int j = 0; j < n; ++j) kx[diag[j]] += kSigma;
  for (int k = 0; k < A.nonZeros(); ++k) {
    kx[a_map[k]] = A.valuePtr()[k];
    kx[at_map[k]] = A.valuePtr()[k];
  }
  for (int i = 0; i < m; ++i) kx[diag[n + i]] = -rho_inv[i];
}

void AdmmSolver::Workspace::FillPolishKkt() {
  std::fill(kx_polish.begin(), kx_polish.end(), 0.0);
  for (int k = 0; k < P.nonZeros(); ++k) kx_polish[p_map[k]] += P.valuePtr()[k];
  for (int j = 0; j < n; ++j) kx_polish[diag[j]] += kPolishDelta;
  const int* a_inner = A.innerIndexPtr();
  for (int k = 0; k < A.nonZeros(); ++k) {
    const double v = active[a_inner[k]] != 0 ? A.valuePtr()[k] : 0.0;
    kx_polish[a_map[k]] = v;
    kx_polish[at_map[k]] = v;
  }
  for (int i = 0; i < m; ++i)
    kx_polish[diag[n + i]] = active[i] != 0 ? -kPolishDelta : -1.0;
}

// The convexity test of the seam's definition (ConvexityShift) on the KKT pattern, its
// symbolic analysis and the polish factor's storage: the block-diagonal values
// [P + shift·I, 0; 0, −I] (unscaled P) factor with n positive pivots iff P + shift·I ≻ 0
// (Sylvester's law of inertia).
bool AdmmSolver::Workspace::PositiveSemidefinite(double shift) {
  std::fill(kx_polish.begin(), kx_polish.end(), 0.0);
  for (int k = 0; k < P0.nonZeros(); ++k) kx_polish[p_map[k]] += P0.valuePtr()[k];
  for (int j = 0; j < n; ++j) kx_polish[diag[j]] += shift;
  for (int i = 0; i < m; ++i) kx_polish[diag[n + i]] = -1.0;
  if (!ldl.Numeric(kp, ki, kx_polish, &polish_factor)) return false;
  return polish_factor.PositivePivots() == n;
}

bool AdmmSolver::Workspace::FactorAdmm() {
  ++factorizations;
  const auto start = std::chrono::steady_clock::now();
  const bool ok = ldl.Numeric(kp, ki, kx, &admm_factor);
  factor_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return ok;
}

AdmmSolver::Workspace::Residuals AdmmSolver::Workspace::ComputeResiduals(
    const QpSettings& s) {
  Residuals r;
  Multiply(A, x, &ax);
  Multiply(P, x, &px);
  MultiplyTransposed(A, y, &aty);
  double ax_norm = 0, z_norm = 0, ax_norm_s = 0, z_norm_s = 0;
  for (int i = 0; i < m; ++i) {
    const double d = ax[i] - z[i];
    r.prim = std::max(r.prim, Einv[i] * std::abs(d));
    r.prim_scaled = std::max(r.prim_scaled, std::abs(d));
    ax_norm = std::max(ax_norm, Einv[i] * std::abs(ax[i]));
    z_norm = std::max(z_norm, Einv[i] * std::abs(z[i]));
    ax_norm_s = std::max(ax_norm_s, std::abs(ax[i]));
    z_norm_s = std::max(z_norm_s, std::abs(z[i]));
  }
  double px_norm = 0, aty_norm = 0, q_norm = 0, px_norm_s = 0, aty_norm_s = 0,
         q_norm_s = 0;
  for (int j = 0; j < n; ++j) {
    const double g = px[j] + q[j] + aty[j];
    r.dual = std::max(r.dual, Dinv[j] * std::abs(g));
    r.dual_scaled = std::max(r.dual_scaled, std::abs(g));
    px_norm = std::max(px_norm, Dinv[j] * std::abs(px[j]));
    aty_norm = std::max(aty_norm, Dinv[j] * std::abs(aty[j]));
    q_norm = std::max(q_norm, Dinv[j] * std::abs(q[j]));
    px_norm_s = std::max(px_norm_s, std::abs(px[j]));
    aty_norm_s = std::max(aty_norm_s, std::abs(aty[j]));
    q_norm_s = std::max(q_norm_s, std::abs(q[j]));
  }
  r.dual /= c;
  r.eps_prim = s.eps_abs + s.eps_rel * std::max(ax_norm, z_norm);
  r.eps_dual = s.eps_abs + s.eps_rel * std::max({px_norm, aty_norm, q_norm}) / c;
  r.prim_norm_scaled = std::max(ax_norm_s, z_norm_s);
  r.dual_norm_scaled = std::max({px_norm_s, aty_norm_s, q_norm_s});
  return r;
}

bool AdmmSolver::Workspace::PrimalInfeasible() {
  // δy projected onto the polar of the recession cone of [l, u] (OSQP 1.0).
  double norm = 0.0;
  for (int i = 0; i < m; ++i) {
    double d = y[i] - y_prev[i];
    if (u[i] == kInf) d = std::min(d, 0.0);
    if (l[i] == -kInf) d = std::max(d, 0.0);
    dy[i] = d;
    norm = std::max(norm, E[i] * std::abs(d));
  }
  if (!(norm > 1e-30)) return false;
  double support = 0.0;
  for (int i = 0; i < m; ++i) {
    if (dy[i] > 0.0) support += u[i] * dy[i];
    if (dy[i] < 0.0) support += l[i] * dy[i];
  }
  if (!(support < -kEpsPrimalInfeasible * norm)) return false;
  MultiplyTransposed(A, dy, &tmp_n);
  double at_norm = 0.0;
  for (int j = 0; j < n; ++j) at_norm = std::max(at_norm, Dinv[j] * std::abs(tmp_n[j]));
  return at_norm < kEpsPrimalInfeasible * norm;
}

bool AdmmSolver::Workspace::DualInfeasible() {
  double norm = 0.0;
  for (int j = 0; j < n; ++j) {
    dx[j] = x[j] - x_prev[j];
    norm = std::max(norm, D[j] * std::abs(dx[j]));
  }
  if (!(norm > 1e-30)) return false;
  if (!(q.dot(dx) < -c * kEpsDualInfeasible * norm)) return false;
  Multiply(P, dx, &tmp_n);
  for (int j = 0; j < n; ++j) {
    if (Dinv[j] * std::abs(tmp_n[j]) > c * kEpsDualInfeasible * norm) return false;
  }
  Multiply(A, dx, &tmp_m);
  const double tol = kEpsDualInfeasible * norm;
  for (int i = 0; i < m; ++i) {
    const double v = Einv[i] * tmp_m[i];
    if (u[i] < kInf && v > tol) return false;
    if (l[i] > -kInf && v < -tol) return false;
  }
  return true;
}

// Solves the equality-constrained QP on the active set guessed from (z, y), corrects
// the guess a few times, and accepts the point only when it meets the tolerances with
// correctly signed multipliers. On success x, y, z hold the polished point.
bool AdmmSolver::Workspace::Polish(const QpSettings& s) {
  const int nk = n + m;
  for (int i = 0; i < m; ++i) {
    active[i] = 0;
    if (row_type[i] == 1) {
      active[i] = -1;  // Equality: keep it, bound l.
    } else if (z[i] - l[i] < -y[i]) {
      active[i] = -1;
    } else if (u[i] - z[i] < y[i]) {
      active[i] = 1;
    }
  }
  for (int round = 0; round < kPolishRounds; ++round) {
    FillPolishKkt();
    ++factorizations;
    if (!ldl.Numeric(kp, ki, kx_polish, &polish_factor)) return false;
    // Right-hand side [−q; b_active; 0].
    for (int j = 0; j < n; ++j) sol[j] = -q[j];
    for (int i = 0; i < m; ++i)
      sol[n + i] = active[i] < 0 ? l[i] : active[i] > 0 ? u[i] : 0.0;
    for (int k = 0; k < nk; ++k) rhs[k] = sol[k];
    ldl.Solve(polish_factor, sol.data());
    // Iterative refinement against the unregularized system.
    for (int it = 0; it < kPolishRefinements; ++it) {
      x_pol = sol.head(n);
      for (int i = 0; i < m; ++i) y_pol[i] = active[i] != 0 ? sol[n + i] : 0.0;
      Multiply(P, x_pol, &tmp_n);
      MultiplyTransposed(A, y_pol, &px);  // px used as scratch for Aᵀy.
      Multiply(A, x_pol, &tmp_m);
      double err = 0.0;
      for (int j = 0; j < n; ++j) {
        res[j] = rhs[j] - tmp_n[j] - px[j];
        err = std::max(err, std::abs(res[j]));
      }
      for (int i = 0; i < m; ++i) {
        // Active rows: A_i x = b_i; inactive rows: −y_i = 0.
        res[n + i] = active[i] != 0 ? rhs[n + i] - tmp_m[i] : sol[n + i];
        err = std::max(err, std::abs(res[n + i]));
      }
      if (err < 1e-14) break;
      ldl.Solve(polish_factor, res.data());
      for (int k = 0; k < nk; ++k) sol[k] += res[k];
    }
    x_pol = sol.head(n);
    for (int i = 0; i < m; ++i) y_pol[i] = active[i] != 0 ? sol[n + i] : 0.0;
    if (!x_pol.allFinite() || !y_pol.allFinite()) return false;
    // Judge on the unscaled problem.
    Multiply(A, x_pol, &tmp_m);
    Multiply(P, x_pol, &tmp_n);
    MultiplyTransposed(A, y_pol, &px);
    double prim = 0, ax_norm = 0, z_norm = 0;
    bool changed = false;
    for (int i = 0; i < m; ++i) {
      const double zi = std::min(std::max(tmp_m[i], l[i]), u[i]);
      z_pol[i] = zi;
      prim = std::max(prim, Einv[i] * std::abs(tmp_m[i] - zi));
      ax_norm = std::max(ax_norm, Einv[i] * std::abs(tmp_m[i]));
      z_norm = std::max(z_norm, Einv[i] * std::abs(zi));
    }
    double dual = 0, px_norm = 0, aty_norm = 0, q_norm = 0;
    for (int j = 0; j < n; ++j) {
      dual = std::max(dual, Dinv[j] * std::abs(tmp_n[j] + q[j] + px[j]));
      px_norm = std::max(px_norm, Dinv[j] * std::abs(tmp_n[j]));
      aty_norm = std::max(aty_norm, Dinv[j] * std::abs(px[j]));
      q_norm = std::max(q_norm, Dinv[j] * std::abs(q[j]));
    }
    dual /= c;
    const double eps_prim = s.eps_abs + s.eps_rel * std::max(ax_norm, z_norm);
    const double eps_dual =
        s.eps_abs + s.eps_rel * std::max({px_norm, aty_norm, q_norm}) / c;
    // Multiplier signs (unscaled y = E ȳ / c) and violated inactive rows.
    for (int i = 0; i < m; ++i) {
      if (row_type[i] == 1) continue;
      const double yi = E[i] * y_pol[i] / c;
      if (active[i] < 0 && yi > eps_dual) {
        active[i] = 0;
        changed = true;
      } else if (active[i] > 0 && yi < -eps_dual) {
        active[i] = 0;
        changed = true;
      } else if (active[i] == 0 && Einv[i] * (l[i] - tmp_m[i]) > eps_prim) {
        active[i] = -1;
        changed = true;
      } else if (active[i] == 0 && Einv[i] * (tmp_m[i] - u[i]) > eps_prim) {
        active[i] = 1;
        changed = true;
      }
    }
    if (!changed && prim <= eps_prim && dual <= eps_dual) {
      x = x_pol;
      y = y_pol;
      z = z_pol;
      return true;
    }
    if (!changed) return false;
  }
  return false;
}

AdmmSolver::AdmmSolver() : w_(std::make_unique<Workspace>()) {}
AdmmSolver::~AdmmSolver() = default;

double AdmmSolver::rho() const {
  return w_->ok ? w_->rho : std::numeric_limits<double>::quiet_NaN();
}

int AdmmSolver::factorizations() const { return w_->factorizations; }

void AdmmSolver::DoSetup() {
  Workspace& w = *w_;
  const QpProblem& p = problem();
  w = Workspace{};
  w.n = p.n();
  w.m = p.m();
  w.P0 = p.P.ToSparse();
  w.A0 = w.m > 0 ? p.A.ToSparse() : SparseMatrixd(0, w.n);
  w.P0.makeCompressed();
  w.A0.makeCompressed();
  w.P = w.P0;
  w.A = w.A0;
  w.BuildKktPattern();
  if (!w.ldl.Analyze(w.n + w.m, w.kp, w.ki)) {
    w.error = "AMD ordering of the KKT matrix failed";
    return;
  }
  w.ldl.Allocate(&w.admm_factor);
  w.ldl.Allocate(&w.polish_factor);
  if (!w.PositiveSemidefinite(ConvexityShift(p.P))) {
    RejectProblem(NotConvexMessage(p.P));
    return;
  }
  const int n = w.n;
  const int m = w.m;
  for (Eigen::VectorXd* v : {&w.x, &w.x_prev, &w.px, &w.aty, &w.dx, &w.tmp_n, &w.x_pol})
    v->setZero(n);
  for (Eigen::VectorXd* v : {&w.z, &w.y, &w.y_prev, &w.ax, &w.dy, &w.tmp_m, &w.y_pol,
                             &w.z_pol, &w.l, &w.u, &w.rho_vec, &w.rho_inv})
    v->setZero(m);
  for (Eigen::VectorXd* v : {&w.rhs, &w.sol, &w.res}) v->setZero(n + m);
  w.ws.Reset(n, m);
  w.ws_z.setZero(m);
  w.active.assign(m, 0);
  w.row_type.assign(m, 0);
  w.rho = settings().admm.rho;
  w.q = p.q;
  w.Scale(settings().admm.scaling_iterations);
  w.ScaleVectors(p);
  w.SetRhoVector();
  w.FillAdmmKkt();
  if (!w.FactorAdmm()) {
    w.error = "LDL factorization of the KKT matrix failed";
    return;
  }
  w.ok = true;
}

void AdmmSolver::DoUpdateVectors() {
  Workspace& w = *w_;
  if (!w.ok) return;
  w.ScaleVectors(problem());
  if (w.SetRhoVector()) {
    w.FillAdmmKkt();
    if (!w.FactorAdmm()) {
      w.ok = false;
      w.error = "LDL factorization of the KKT matrix failed";
    }
  }
}

void AdmmSolver::DoUpdateMatrices() {
  Workspace& w = *w_;
  const QpProblem& p = problem();
  if (w.kp.empty() || !GatherValues(p.P, &w.P0) ||
      (w.m > 0 && !GatherValues(p.A, &w.A0))) {
    // A new pattern: the symbolic analysis must be redone. Keep the warm start.
    const internal::QpWarmStart kept = w.ws;
    const Eigen::VectorXd wz = w.ws_z;
    DoSetup();
    w_->ws.KeepAcrossSetup(kept, kept.x.size() == w_->n);
    w_->ws_z = wz;
    return;
  }
  if (!w.PositiveSemidefinite(ConvexityShift(p.P))) {
    w.ok = false;
    RejectProblem(NotConvexMessage(p.P));
    return;
  }
  w.q = p.q;
  w.Scale(settings().admm.scaling_iterations);
  w.ScaleVectors(p);
  w.SetRhoVector();
  w.FillAdmmKkt();
  w.ok = w.FactorAdmm();
  if (!w.ok) w.error = "LDL factorization of the KKT matrix failed";
}

void AdmmSolver::DoWarmStart(const Eigen::VectorXd& x, const Eigen::VectorXd& y) {
  w_->ws.Give(x, y);
}

void AdmmSolver::DoSolve(QpResult* result) {
  Workspace& w = *w_;
  const QpSettings& s = settings();
  const int n = w.n;
  const int m = w.m;
  if (!internal::QpSetupSucceeded(w.ok, w.error, result)) return;
  const internal::QpSolveClock clock(s.time_limit_s);

  // Starting point (scaled).
  const bool use_prev = s.warm_start && w.ws.has_previous;
  if (w.ws.user_x || use_prev) {
    w.x = w.Dinv.cwiseProduct(w.ws.x);
  } else {
    w.x.setZero();
  }
  if (w.ws.user_x) {
    Multiply(w.A, w.x, &w.z);
    for (int i = 0; i < m; ++i) w.z[i] = std::min(std::max(w.z[i], w.l[i]), w.u[i]);
  } else if (use_prev) {
    w.z = w.E.cwiseProduct(w.ws_z);
  } else {
    w.z.setZero();
    for (int i = 0; i < m; ++i) w.z[i] = std::min(std::max(0.0, w.l[i]), w.u[i]);
  }
  if (w.ws.user_y || (use_prev && !w.ws.user_x)) {
    w.y = w.c * w.Einv.cwiseProduct(w.ws.y);
  } else {
    w.y.setZero();
  }
  w.ws.Consumed();

  QpStatus status = QpStatus::kMaxIterations;
  const double alpha = s.admm.alpha;
  double polish_threshold = 1e3;
  int last_polish = 0;
  int primal_infeasible_checks = 0;
  int dual_infeasible_checks = 0;
  Workspace::Residuals r;
  bool have_residuals = false;
  int iter = 0;
  for (iter = 1; iter <= s.max_iterations; ++iter) {
    // KKT solve.
    for (int j = 0; j < n; ++j) w.rhs[j] = kSigma * w.x[j] - w.q[j];
    for (int i = 0; i < m; ++i) w.rhs[n + i] = w.z[i] - w.rho_inv[i] * w.y[i];
    w.ldl.Solve(w.admm_factor, w.rhs.data());
    w.x_prev = w.x;
    w.y_prev = w.y;
    for (int j = 0; j < n; ++j) w.x[j] = alpha * w.rhs[j] + (1.0 - alpha) * w.x_prev[j];
    for (int i = 0; i < m; ++i) {
      const double zt = w.z[i] + w.rho_inv[i] * (w.rhs[n + i] - w.y[i]);
      const double zr = alpha * zt + (1.0 - alpha) * w.z[i];
      const double zn = std::min(std::max(zr + w.rho_inv[i] * w.y[i], w.l[i]), w.u[i]);
      w.y[i] += w.rho_vec[i] * (zr - zn);
      w.z[i] = zn;
    }
    const bool last = iter == s.max_iterations;
    const bool out_of_time = clock.timed() && clock.elapsed() > s.time_limit_s;
    if (iter % kCheckInterval != 0 && !last && !out_of_time) continue;

    r = w.ComputeResiduals(s);
    have_residuals = true;
    if (!std::isfinite(r.prim) || !std::isfinite(r.dual)) {
      status = QpStatus::kNumericalError;
      result->message = "ADMM iterates diverged";
      break;
    }
    if (s.verbose) {
      std::fprintf(stderr, "admm %6d  prim %.3e  dual %.3e  rho %.2e\n", iter, r.prim,
                   r.dual, w.rho);
    }
    if (r.prim <= r.eps_prim && r.dual <= r.eps_dual) {
      status = QpStatus::kSolved;
      if (s.admm.polish &&
          (!clock.timed() || clock.elapsed() + w.factor_time_s < s.time_limit_s)) {
        w.Polish(s);  // Keeps the ADMM point unless polishing meets the tolerances.
      }
      break;
    }
    // A certificate must hold at several consecutive checks: early iterates can pass
    // the tests for one step on feasible, bounded problems (QPCBOEI2, PRIMALC8).
    primal_infeasible_checks = w.PrimalInfeasible() ? primal_infeasible_checks + 1 : 0;
    dual_infeasible_checks = w.DualInfeasible() ? dual_infeasible_checks + 1 : 0;
    if (primal_infeasible_checks >= kInfeasibleChecks) {
      status = QpStatus::kPrimalInfeasible;
      break;
    }
    if (dual_infeasible_checks >= kInfeasibleChecks) {
      status = QpStatus::kDualInfeasible;
      break;
    }
    if (out_of_time) {
      status = QpStatus::kTimeLimit;
      break;
    }
    const double ratio = std::max(r.prim / r.eps_prim, r.dual / r.eps_dual);
    // Polish when the residuals first come within 10³, 10², 10× the tolerance, and
    // while ADMM stalls within 10³× at doubling iteration counts.
    const bool stalled = ratio < 1e3 && iter >= 2 * last_polish;
    // A factorization cannot be interrupted: none is started that would overrun the
    // time limit.
    const bool can_factor =
        !clock.timed() || clock.elapsed() + w.factor_time_s < s.time_limit_s;
    if (s.admm.polish && can_factor && (ratio < polish_threshold || stalled)) {
      while (ratio < polish_threshold) polish_threshold /= 10.0;
      last_polish = iter;
      if (w.Polish(s)) {
        status = QpStatus::kSolved;
        break;
      }
    }
    if (last) break;
    if (s.admm.adaptive_rho && can_factor && iter % kAdaptInterval == 0) {
      const double prim_rel = r.prim_scaled / (r.prim_norm_scaled + 1e-30);
      const double dual_rel = r.dual_scaled / (r.dual_norm_scaled + 1e-30);
      const double estimate =
          std::clamp(w.rho * std::sqrt(prim_rel / (dual_rel + 1e-30)), kRhoMin, kRhoMax);
      if (estimate > kAdaptTolerance * w.rho || estimate < w.rho / kAdaptTolerance) {
        w.rho = estimate;
        w.SetRhoVector();
        for (int i = 0; i < m; ++i) w.kx[w.diag[n + i]] = -w.rho_inv[i];
        if (!w.FactorAdmm()) {
          status = QpStatus::kNumericalError;
          result->message = "LDL refactorization after a rho update failed";
          w.ok = false;
          break;
        }
      }
    }
  }
  iter = std::min(iter, s.max_iterations);
  if ((status == QpStatus::kMaxIterations || status == QpStatus::kTimeLimit) &&
      have_residuals && r.prim <= kInaccurateFactor * r.eps_prim &&
      r.dual <= kInaccurateFactor * r.eps_dual) {
    status = QpStatus::kSolvedInaccurate;
  }

  // Unscale into the result; remember the point for the next warm start.
  result->x.resize(n);
  result->y.resize(m);
  for (int j = 0; j < n; ++j) result->x[j] = w.D[j] * w.x[j];
  for (int i = 0; i < m; ++i) result->y[i] = w.E[i] * w.y[i] / w.c;
  result->status = status;
  result->iterations = iter;
  if (status == QpStatus::kSolved || status == QpStatus::kSolvedInaccurate ||
      status == QpStatus::kMaxIterations || status == QpStatus::kTimeLimit) {
    w.ws.Remember(result->x, result->y);
    for (int i = 0; i < m; ++i) w.ws_z[i] = w.Einv[i] * w.z[i];
  }
}

std::unique_ptr<QpSolver> MakeAdmmSolver() { return std::make_unique<AdmmSolver>(); }

}  // namespace ampc
