/*
 * ampc_qp_dense.c: Goldfarb-Idnani dual active-set solver (see ampc_qp_dense.h). The
 * steps and their order follow the toolkit's ActiveSetSolver (exact mode) so that the
 * two agree to rounding; comments name the toolkit's functions.
 */
#include "ampc_qp_dense.h"

#include <tgmath.h>

#define RL(x) ((ampc_real)(x))

/* Dependence test on a new normal: |(J'n)_2| <= kDependence |J'n|. */
#define AMPC_QP_DEPENDENCE RL(1e-12)
/* Fraction of eps_abs above which a row counts as violated. */
#define AMPC_QP_FEASIBILITY_FRACTION RL(0.1)
/* Refinements (x, multipliers recomputed from the factors) per solve. */
#define AMPC_QP_MAX_REFINEMENTS 3
/* Exact mode: smallest squared pivot at least this fraction of the largest. */
#define AMPC_QP_EXACT_PIVOT_RATIO RL(1e-10)
/* Residuals within this factor of eps_abs: AMPC_QP_SOLVED_INACCURATE. */
#define AMPC_QP_INACCURATE_FACTOR RL(1e3)

static int is_finite(ampc_real v) { return v == v && v - v == v - v; }

static ampc_real max2(ampc_real a, ampc_real b) { return a > b ? a : b; }

static int has_lower(const ampc_qp* qp, int i) { return qp->l[i] > -RL(AMPC_QP_INF); }

static int has_upper(const ampc_qp* qp, int i) { return qp->u[i] < RL(AMPC_QP_INF); }

/* Bound of row i on side sign: l_i (+1) or -u_i (-1). */
static ampc_real bound(const ampc_qp* qp, int i, int sign) {
  return sign > 0 ? qp->l[i] : -qp->u[i];
}

/* Givens rotation (c, s) with [c s; -s c] [a; b] = [h; 0]. */
static void givens(ampc_real a, ampc_real b, ampc_real* c, ampc_real* s, ampc_real* h) {
  ampc_real r;
  if (b == RL(0)) {
    *c = RL(1);
    *s = RL(0);
    *h = a;
    return;
  }
  r = hypot(a, b);
  *c = a / r;
  *s = b / r;
  *h = r;
}

/* Rotates columns j and k of J. */
static void rotate_columns(ampc_qp* qp, ampc_real c, ampc_real s, int j, int k) {
  int i;
  for (i = 0; i < qp->n; ++i) {
    const ampc_real t1 = qp->J[i][j];
    const ampc_real t2 = qp->J[i][k];
    qp->J[i][j] = c * t1 + s * t2;
    qp->J[i][k] = -s * t1 + c * t2;
  }
}

void ampc_qp_init(ampc_qp* qp) {
  int i;
  qp->eps_abs = RL(1e-6);
  qp->max_iterations = 500;
  qp->status = AMPC_QP_NOT_SOLVED;
  qp->iterations = 0;
  qp->factor_ok = 0;
  qp->nact = 0;
  qp->nwarm = 0;
  for (i = 0; i < AMPC_QP_NC; ++i) qp->position[i] = -1;
}

/* Row kinds from l and u (ClassifyRows). */
static void classify_rows(ampc_qp* qp) {
  int i;
  for (i = 0; i < qp->m; ++i) {
    const int lo = has_lower(qp, i), hi = has_upper(qp, i);
    if (!lo && !hi) {
      qp->row_kind[i] = 0;
    } else if (lo && hi && qp->l[i] == qp->u[i]) {
      qp->row_kind[i] = 2;
    } else {
      qp->row_kind[i] = 1;
    }
  }
}

/* J = L^-T (FormJ): column j of X = L^-1 by forward substitution on e_j, stored as
 * row j of J (J = X'), so J is upper triangular. */
static void inverse_factor(ampc_qp* qp) {
  const int n = qp->n;
  int i, j, k;
  for (j = 0; j < n; ++j) {
    for (i = 0; i < n; ++i) qp->J[j][i] = RL(0);
    qp->J[j][j] = RL(1);
    for (k = j; k < n; ++k) {
      const ampc_real xk = qp->J[j][k] / qp->G[k][k];
      qp->J[j][k] = xk;
      for (i = k + 1; i < n; ++i) qp->J[j][i] -= xk * qp->G[i][k];
    }
  }
}

int ampc_qp_factor(ampc_qp* qp) {
  const int n = qp->n;
  int i, j, k;
  ampc_real pmin, pmax;
  qp->factor_ok = 0;
  if (n < 1 || n > AMPC_QP_NV || qp->m < 0 || qp->m > AMPC_QP_NC) {
    return AMPC_QP_INVALID_INPUT;
  }
  for (i = 0; i < qp->m; ++i) {
    ampc_real s2 = RL(0), s1 = RL(0);
    for (j = 0; j < n; ++j) {
      s2 += qp->A[i][j] * qp->A[i][j];
      s1 += fabs(qp->A[i][j]);
    }
    qp->row_norm[i] = sqrt(s2);
    qp->row_norm1[i] = s1;
  }
  /* Left-looking Cholesky of P into the lower triangle of G (CholeskyInPlace). */
  for (i = 0; i < n; ++i) {
    for (j = 0; j <= i; ++j) qp->G[i][j] = qp->P[i][j];
  }
  for (j = 0; j < n; ++j) {
    ampc_real pivot, ljj;
    for (i = j; i < n; ++i) {
      ampc_real s = qp->G[i][j];
      for (k = 0; k < j; ++k) s -= qp->G[i][k] * qp->G[j][k];
      qp->G[i][j] = s;
    }
    pivot = qp->G[j][j];
    if (!(pivot > RL(0)) || !is_finite(pivot)) return AMPC_QP_NUMERICAL_ERROR;
    ljj = sqrt(pivot);
    qp->G[j][j] = ljj;
    for (i = j + 1; i < n; ++i) qp->G[i][j] /= ljj;
  }
  /* Exact mode only (Factorize): the pivots must not be too small. */
  pmin = pmax = qp->G[0][0] * qp->G[0][0];
  for (j = 1; j < n; ++j) {
    const ampc_real p2 = qp->G[j][j] * qp->G[j][j];
    if (p2 < pmin) pmin = p2;
    if (p2 > pmax) pmax = p2;
  }
  if (!(pmin >= AMPC_QP_EXACT_PIVOT_RATIO * pmax)) return AMPC_QP_NUMERICAL_ERROR;
  /* L^-T must be finite (the toolkit's J0 test); it is formed again at every rebuild. */
  inverse_factor(qp);
  for (i = 0; i < n; ++i) {
    for (j = 0; j < n; ++j) {
      if (!is_finite(qp->J[i][j])) return AMPC_QP_NUMERICAL_ERROR;
    }
  }
  qp->factor_ok = 1;
  return AMPC_QP_NOT_SOLVED;
}

void ampc_qp_warm_start(ampc_qp* qp, const ampc_real* y) {
  int i;
  qp->nwarm = 0;
  for (i = 0; i < qp->m; ++i) {
    if (y[i] > RL(0) && has_upper(qp, i)) {
      qp->warm_row[qp->nwarm] = i;
      qp->warm_sign[qp->nwarm++] = -1;
    } else if (y[i] < RL(0) && has_lower(qp, i)) {
      qp->warm_row[qp->nwarm] = i;
      qp->warm_sign[qp->nwarm++] = 1;
    }
  }
}

/* J = L^-T, R = 0, empty working set (ResetFactors + FormJ). */
static void reset_factors(ampc_qp* qp) {
  int i, j;
  for (j = 0; j < qp->nact; ++j) qp->position[qp->active_row[j]] = -1;
  qp->nact = 0;
  inverse_factor(qp);
  for (i = 0; i < qp->n; ++i) {
    for (j = 0; j < qp->n; ++j) qp->R[i][j] = RL(0);
  }
}

/* d = J' (sign a_row) (ComputeNormalProduct). */
static void normal_product(ampc_qp* qp, int row, int sign) {
  int j, k;
  for (j = 0; j < qp->n; ++j) qp->d[j] = RL(0);
  for (k = 0; k < qp->n; ++k) {
    const ampc_real a = qp->A[row][k];
    if (a == RL(0)) continue;
    {
      const ampc_real sa = (ampc_real)sign * a;
      for (j = 0; j < qp->n; ++j) qp->d[j] += sa * qp->J[k][j];
    }
  }
}

static ampc_real norm_from(const ampc_real* v, int from, int n) {
  ampc_real s = RL(0);
  int j;
  for (j = from; j < n; ++j) s += v[j] * v[j];
  return sqrt(s);
}

/* Adds row (d computed) to the working set (AddToFactors); 0 when dependent. */
static int add_to_factors(ampc_qp* qp, int row, int sign, int equality) {
  const int n = qp->n, q = qp->nact;
  const ampc_real norm_d = norm_from(qp->d, 0, n);
  const ampc_real norm_d2 = norm_from(qp->d, q, n);
  int j;
  if (!(norm_d2 > AMPC_QP_DEPENDENCE * norm_d)) return 0;
  for (j = n - 1; j > q; --j) {
    ampc_real c, s, h;
    givens(qp->d[j - 1], qp->d[j], &c, &s, &h);
    if (s == RL(0)) continue;
    qp->d[j - 1] = h;
    qp->d[j] = RL(0);
    rotate_columns(qp, c, s, j - 1, j);
  }
  for (j = 0; j <= q; ++j) qp->R[j][q] = qp->d[j];
  qp->active_row[q] = row;
  qp->active_sign[q] = (signed char)sign;
  qp->active_eq[q] = (signed char)(equality ? 1 : 0);
  qp->mult[q] = RL(0);
  qp->position[row] = q;
  qp->nact = q + 1;
  return 1;
}

/* Removes working-set entry k (DropFromFactors). */
static void drop_from_factors(ampc_qp* qp, int k) {
  const int q = qp->nact;
  int i, j, col;
  qp->position[qp->active_row[k]] = -1;
  for (j = k; j < q - 1; ++j) {
    for (i = 0; i < j + 2; ++i) qp->R[i][j] = qp->R[i][j + 1];
    qp->active_row[j] = qp->active_row[j + 1];
    qp->active_sign[j] = qp->active_sign[j + 1];
    qp->active_eq[j] = qp->active_eq[j + 1];
    qp->mult[j] = qp->mult[j + 1];
    qp->position[qp->active_row[j]] = j;
  }
  for (j = k; j < q - 1; ++j) {
    ampc_real c, s, h;
    givens(qp->R[j][j], qp->R[j + 1][j], &c, &s, &h);
    qp->R[j][j] = h;
    qp->R[j + 1][j] = RL(0);
    if (s == RL(0)) continue;
    for (col = j + 1; col < q - 1; ++col) {
      const ampc_real t1 = qp->R[j][col];
      const ampc_real t2 = qp->R[j + 1][col];
      qp->R[j][col] = c * t1 + s * t2;
      qp->R[j + 1][col] = -s * t1 + c * t2;
    }
    rotate_columns(qp, c, s, j, j + 1);
  }
  qp->nact = q - 1;
  for (i = 0; i < qp->n; ++i) qp->R[i][q - 1] = RL(0);
}

/* x and the multipliers of the working set from the factors (ComputeEqpSolution):
 * x = -J2 J2' q + J1 R^-T b, u = R^-1 (R^-T b + J1' q). */
static void eqp_solution(ampc_qp* qp) {
  const int n = qp->n, q = qp->nact;
  int i, j;
  for (j = 0; j < n; ++j) {
    ampc_real s = RL(0);
    for (i = 0; i < n; ++i) s += qp->J[i][j] * qp->q[i];
    qp->w[j] = s;
  }
  for (j = 0; j < q; ++j) qp->v[j] = bound(qp, qp->active_row[j], qp->active_sign[j]);
  if (q > 0) {
    /* R' v = b (forward substitution). */
    for (j = 0; j < q; ++j) {
      ampc_real s = qp->v[j];
      for (i = 0; i < j; ++i) s -= qp->R[i][j] * qp->v[i];
      qp->v[j] = s / qp->R[j][j];
    }
    for (j = 0; j < q; ++j) qp->mult[j] = qp->v[j] + qp->w[j];
    /* R u = u (back substitution). */
    for (j = q - 1; j >= 0; --j) {
      ampc_real s = qp->mult[j];
      for (i = j + 1; i < q; ++i) s -= qp->R[j][i] * qp->mult[i];
      qp->mult[j] = s / qp->R[j][j];
    }
    for (j = 0; j < q; ++j) qp->w[j] = qp->v[j];
  }
  for (j = q; j < n; ++j) qp->w[j] = -qp->w[j];
  for (i = 0; i < n; ++i) {
    ampc_real s = RL(0);
    for (j = 0; j < n; ++j) s += qp->J[i][j] * qp->w[j];
    qp->x[i] = s;
  }
}

/* Drops the most negative inequality multiplier while one is below -1e-12 scale
 * (DropNegativeMultipliers). */
static void drop_negative_multipliers(ampc_qp* qp) {
  while (qp->nact > 0) {
    ampc_real scale = RL(1), most;
    int j, worst = -1;
    for (j = 0; j < qp->nact; ++j) scale = max2(scale, fabs(qp->mult[j]));
    most = -RL(1e-12) * scale;
    for (j = 0; j < qp->nact; ++j) {
      if (!qp->active_eq[j] && qp->mult[j] < most) {
        most = qp->mult[j];
        worst = j;
      }
    }
    if (worst < 0) break;
    drop_from_factors(qp, worst);
    eqp_solution(qp);
    ++qp->iterations;
  }
}

/* The working set from the warm rows, equalities first (RebuildWorkingSet). */
static void rebuild_working_set(ampc_qp* qp) {
  int i, k;
  reset_factors(qp);
  for (i = 0; i < qp->m && qp->nact < qp->n; ++i) {
    if (qp->row_kind[i] != 2) continue;
    normal_product(qp, i, 1);
    add_to_factors(qp, i, 1, 1);
  }
  for (k = 0; k < qp->nwarm && qp->nact < qp->n; ++k) {
    const int row = qp->warm_row[k], sign = qp->warm_sign[k];
    ampc_real b;
    if (row >= qp->m || qp->row_kind[row] != 1 || qp->position[row] >= 0) continue;
    b = bound(qp, row, sign);
    if (!is_finite(b) || fabs(b) >= RL(AMPC_QP_INF)) continue;
    normal_product(qp, row, sign);
    add_to_factors(qp, row, sign, 0);
  }
}

static ampc_real row_dot_x(const ampc_qp* qp, int row) {
  ampc_real s = RL(0);
  int k;
  for (k = 0; k < qp->n; ++k) s += qp->A[row][k] * qp->x[k];
  return s;
}

enum { kInnerOptimal, kInnerInfeasible, kInnerMaxIterations };

/* The dual active-set iterations (SolveInner). */
static int solve_inner(ampc_qp* qp) {
  const int n = qp->n;
  const ampc_real feasibility_tol = AMPC_QP_FEASIBILITY_FRACTION * qp->eps_abs;
  int refinements = 0, infeasible_refinements = 0, just_refined = 1, i, j;
  eqp_solution(qp);
  drop_negative_multipliers(qp);
  for (i = 0; i < qp->m; ++i) qp->set_aside[i] = 0;
  for (;;) {
    int pick = -1, pick_sign = 0, equality;
    ampc_real best = RL(0), b, u_plus = RL(0);
    if (qp->iterations >= qp->max_iterations) return kInnerMaxIterations;
    /* Step 1: the most violated row per unit row norm. */
    for (i = 0; i < qp->m; ++i) qp->ax[i] = row_dot_x(qp, i);
    for (i = 0; i < qp->m; ++i) {
      ampc_real below, above, viol, score;
      if (qp->row_kind[i] == 0 || qp->position[i] >= 0 || qp->set_aside[i]) continue;
      below = has_lower(qp, i) ? qp->l[i] - qp->ax[i] : -RL(AMPC_QP_INF) * RL(10);
      above = has_upper(qp, i) ? qp->ax[i] - qp->u[i] : -RL(AMPC_QP_INF) * RL(10);
      viol = max2(below, above);
      if (!(viol > feasibility_tol)) continue;
      if (qp->row_norm[i] == RL(0)) return kInnerInfeasible;
      score = viol / qp->row_norm[i];
      if (score > best) {
        best = score;
        pick = i;
        pick_sign = below >= above ? 1 : -1;
      }
    }
    if (pick < 0) {
      if (just_refined || refinements >= AMPC_QP_MAX_REFINEMENTS) return kInnerOptimal;
      ++refinements;
      just_refined = 1;
      eqp_solution(qp);
      drop_negative_multipliers(qp);
      continue;
    }
    just_refined = 0;
    equality = qp->row_kind[pick] == 2;
    b = bound(qp, pick, pick_sign);
    /* Step 2: move towards row pick, dropping blocking constraints. */
    for (;;) {
      const int q = qp->nact;
      ampc_real norm_d, norm_d2, t1, t2, t, slack;
      int dependent, drop = -1;
      ++qp->iterations;
      if (qp->iterations > qp->max_iterations) return kInnerMaxIterations;
      normal_product(qp, pick, pick_sign);
      norm_d = norm_from(qp->d, 0, n);
      norm_d2 = norm_from(qp->d, q, n);
      dependent = !(norm_d2 > AMPC_QP_DEPENDENCE * norm_d);
      /* r = R^-1 d(0..q-1). */
      for (j = q - 1; j >= 0; --j) {
        ampc_real s = qp->d[j];
        for (i = j + 1; i < q; ++i) s -= qp->R[j][i] * qp->r[i];
        qp->r[j] = s / qp->R[j][j];
      }
      t1 = -RL(1);
      if (q > 0) {
        ampc_real rmax = RL(0), r_tol;
        for (j = 0; j < q; ++j) rmax = max2(rmax, fabs(qp->r[j]));
        r_tol = RL(1e-12) * rmax;
        for (j = 0; j < q; ++j) {
          ampc_real ratio;
          if (qp->active_eq[j] || !(qp->r[j] > r_tol)) continue;
          ratio = max2(RL(0), qp->mult[j]) / qp->r[j];
          if (t1 < RL(0) || ratio < t1) {
            t1 = ratio;
            drop = j;
          }
        }
      }
      slack = (ampc_real)pick_sign * row_dot_x(qp, pick) - b;
      t2 = -RL(1);
      if (!dependent) t2 = max2(RL(0), -slack) / (norm_d2 * norm_d2);
      /* t1 < 0 and t2 < 0 stand for the toolkit's infinite step lengths. */
      if (drop < 0 && dependent && infeasible_refinements < AMPC_QP_MAX_REFINEMENTS) {
        ++infeasible_refinements;
        eqp_solution(qp);
        drop_negative_multipliers(qp);
        break;
      }
      if (drop < 0 && dependent) {
        ampc_real xmax = RL(0), noise, tol;
        for (i = 0; i < n; ++i) xmax = max2(xmax, fabs(qp->x[i]));
        noise = max2(RL(1), max2(fabs(b), qp->row_norm1[pick] * xmax)) * RL(1e-9);
        tol = max2(qp->eps_abs, noise);
        if (-slack > tol) return kInnerInfeasible;
        qp->set_aside[pick] = 1;
        break;
      }
      if (drop < 0) {
        t = t2;
      } else if (dependent) {
        t = t1;
      } else {
        t = t1 < t2 ? t1 : t2;
      }
      if (!dependent) {
        for (i = 0; i < n; ++i) {
          ampc_real s = RL(0);
          for (j = q; j < n; ++j) s += qp->J[i][j] * qp->d[j];
          qp->z[i] = s;
        }
        for (i = 0; i < n; ++i) qp->x[i] += t * qp->z[i];
      }
      for (j = 0; j < q; ++j) qp->mult[j] -= t * qp->r[j];
      u_plus += t;
      if (!dependent && (drop < 0 || t2 <= t1)) {
        add_to_factors(qp, pick, pick_sign, equality);
        qp->mult[qp->nact - 1] = u_plus;
        break;
      }
      drop_from_factors(qp, drop);
    }
  }
}

/* Multipliers in the toolkit's sign and the residuals at (x, y). */
static void finish(ampc_qp* qp) {
  int i, j;
  ampc_real primal = RL(0), dual = RL(0);
  for (i = 0; i < qp->m; ++i) qp->y[i] = RL(0);
  for (j = 0; j < qp->nact; ++j) {
    qp->y[qp->active_row[j]] = -(ampc_real)qp->active_sign[j] * qp->mult[j];
  }
  for (i = 0; i < qp->m; ++i) {
    const ampc_real ax = row_dot_x(qp, i);
    if (has_upper(qp, i)) primal = max2(primal, ax - qp->u[i]);
    if (has_lower(qp, i)) primal = max2(primal, qp->l[i] - ax);
  }
  for (i = 0; i < qp->n; ++i) {
    ampc_real g = qp->q[i];
    for (j = 0; j < qp->n; ++j) g += qp->P[i][j] * qp->x[j];
    for (j = 0; j < qp->nact; ++j) {
      const int row = qp->active_row[j];
      g += qp->y[row] * qp->A[row][i];
    }
    dual = max2(dual, fabs(g));
  }
  qp->primal_residual = primal;
  qp->dual_residual = dual;
}

int ampc_qp_solve(ampc_qp* qp) {
  int i, inner;
  qp->iterations = 0;
  if (!qp->factor_ok) {
    for (i = 0; i < qp->n && i < AMPC_QP_NV; ++i) qp->x[i] = RL(0);
    for (i = 0; i < qp->m && i < AMPC_QP_NC; ++i) qp->y[i] = RL(0);
    qp->status = AMPC_QP_NUMERICAL_ERROR;
    return qp->status;
  }
  for (i = 0; i < qp->n; ++i) {
    if (!is_finite(qp->q[i])) {
      qp->status = AMPC_QP_INVALID_INPUT;
      return qp->status;
    }
  }
  for (i = 0; i < qp->m; ++i) {
    if (qp->l[i] != qp->l[i] || qp->u[i] != qp->u[i] || qp->l[i] > qp->u[i]) {
      qp->status = AMPC_QP_INVALID_INPUT;
      return qp->status;
    }
  }
  classify_rows(qp);
  rebuild_working_set(qp);
  inner = solve_inner(qp);
  finish(qp);
  if (inner == kInnerInfeasible) {
    qp->status = AMPC_QP_PRIMAL_INFEASIBLE;
  } else if (inner == kInnerMaxIterations) {
    qp->status = AMPC_QP_MAX_ITERATIONS;
  } else if (qp->primal_residual <= qp->eps_abs && qp->dual_residual <= qp->eps_abs) {
    qp->status = AMPC_QP_SOLVED;
  } else if (qp->primal_residual <= AMPC_QP_INACCURATE_FACTOR * qp->eps_abs &&
             qp->dual_residual <= AMPC_QP_INACCURATE_FACTOR * qp->eps_abs) {
    qp->status = AMPC_QP_SOLVED_INACCURATE;
  } else {
    qp->status = AMPC_QP_NUMERICAL_ERROR;
  }
  /* The final working set is the default warm start of the next solve. */
  qp->nwarm = qp->nact;
  for (i = 0; i < qp->nact; ++i) {
    qp->warm_row[i] = qp->active_row[i];
    qp->warm_sign[i] = qp->active_sign[i];
  }
  for (i = 0; i < qp->n; ++i) {
    if (!is_finite(qp->x[i])) {
      qp->status = AMPC_QP_NUMERICAL_ERROR;
      qp->nwarm = 0;
      break;
    }
  }
  return qp->status;
}
