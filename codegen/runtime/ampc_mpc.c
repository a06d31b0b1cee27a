/*
 * ampc_mpc.c: the exported adaptive MPC (see ampc_mpc.h). The order of the steps and
 * of the arithmetic follows the toolkit's AdaptiveMpcController::Step, MpcSolver::Solve,
 * CondensedMpcBuilder and TimeVaryingKalmanFilter; comments name them.
 */
#include "ampc_mpc.h"

#include <tgmath.h>

#define RL(x) ((ampc_real)(x))

enum { NX = AMPC_MPC_NX, NU = AMPC_MPC_NU, NY = AMPC_MPC_NY, NP = AMPC_MPC_P };
enum { NB = AMPC_MPC_NB, ND = AMPC_MPC_ND, NV = AMPC_MPC_NV, NC = AMPC_MPC_NC };
enum { NG = AMPC_MPC_NGRID, NS = AMPC_MPC_NS };

static int is_finite(ampc_real v) { return v == v && v - v == v - v; }

static ampc_real nan_value(void) { return (ampc_real)NAN; }

void ampc_mpc_init(ampc_mpc_state* c, const ampc_mpc_data* data) {
  c->data = data;
  ampc_qp_init(&c->qp);
  ampc_mpc_reset(c);
}

void ampc_mpc_reset(ampc_mpc_state* c) {
  int i, j;
  for (i = 0; i < NX; ++i) {
    c->x_pred[i] = RL(0);
    c->x_filt[i] = RL(0);
    for (j = 0; j < NX; ++j) c->P[i][j] = i == j ? c->data->p0 : RL(0);
  }
  for (i = 0; i < NY; ++i) c->e[i] = RL(0);
  for (i = 0; i < NU; ++i) c->u_prev[i] = RL(0);
  /* The QP keeps its last working set as the next start, as the toolkit's backend does
   * across MpcSolver::Reset (the solution does not depend on it, the iterations do). */
  c->qp.n = NV;
  c->qp.m = NC;
  c->qp.eps_abs = c->data->qp_eps_abs;
  c->qp.max_iterations = c->data->qp_max_iterations;
  c->have_plan = 0;
  c->plan_age = 0;
  c->have_warm = 0;
  c->solved_once = 0;
  for (i = 0; i < NV; ++i) c->z_prev[i] = RL(0);
  for (i = 0; i < NC; ++i) c->y_prev[i] = RL(0);
  c->diag.qp_status = AMPC_QP_NOT_SOLVED;
  c->diag.iterations = 0;
  c->diag.slack = RL(0);
  c->diag.cost = nan_value();
  c->diag.fallback = AMPC_MPC_FALLBACK_NONE;
  c->diag.fallback_count = 0;
  c->diag.rho_clamped = 0;
  c->diag.rho_clamped_count = 0;
}

const ampc_mpc_diagnostics* ampc_mpc_diag(const ampc_mpc_state* c) { return &c->diag; }

/* The model at rho (LpvModel::AtInto with clamping); returns whether rho was clamped. */
static int interpolate(ampc_mpc_state* c, ampc_real rho) {
  const ampc_mpc_data* d = c->data;
  int i = 0, r, k, clamped;
  ampc_real s;
  if (NG == 1) {
    for (r = 0; r < NX; ++r) {
      for (k = 0; k < NX; ++k) c->A[r][k] = d->A[0][r][k];
      for (k = 0; k < NU; ++k) c->B[r][k] = d->B[0][r][k];
    }
    for (r = 0; r < NY; ++r) {
      for (k = 0; k < NX; ++k) c->C[r][k] = d->C[0][r][k];
    }
    return 0;
  }
  clamped = rho < d->rho[0] || rho > d->rho[NG - 1];
  if (rho < d->rho[0]) rho = d->rho[0];
  if (rho > d->rho[NG - 1]) rho = d->rho[NG - 1];
  while (i + 2 < NG && rho > d->rho[i + 1]) ++i;
  s = (rho - d->rho[i]) / (d->rho[i + 1] - d->rho[i]);
  for (r = 0; r < NX; ++r) {
    for (k = 0; k < NX; ++k) {
      c->A[r][k] = (RL(1) - s) * d->A[i][r][k] + s * d->A[i + 1][r][k];
    }
    for (k = 0; k < NU; ++k) {
      c->B[r][k] = (RL(1) - s) * d->B[i][r][k] + s * d->B[i + 1][r][k];
    }
  }
  for (r = 0; r < NY; ++r) {
    for (k = 0; k < NX; ++k) {
      c->C[r][k] = (RL(1) - s) * d->C[i][r][k] + s * d->C[i + 1][r][k];
    }
  }
  return clamped;
}

/* L = A P C' S^-1, M = P C' S^-1 with S = C P C' + R (ComputeGains); 0 when S is not
 * positive definite. */
static int kalman_gains(ampc_mpc_state* c) {
  int i, j, k;
  for (i = 0; i < NX; ++i) {
    for (j = 0; j < NY; ++j) {
      ampc_real s = RL(0);
      for (k = 0; k < NX; ++k) s += c->P[i][k] * c->C[j][k];
      c->pct[i][j] = s;
    }
  }
  for (i = 0; i < NY; ++i) {
    for (j = 0; j < NY; ++j) {
      ampc_real s = c->data->R[i][j];
      for (k = 0; k < NX; ++k) s += c->C[i][k] * c->pct[k][j];
      c->S[i][j] = s;
    }
  }
  for (i = 0; i < NX; ++i) {
    for (j = 0; j < NY; ++j) {
      ampc_real s = RL(0);
      for (k = 0; k < NX; ++k) s += c->A[i][k] * c->pct[k][j];
      c->apct[i][j] = s;
    }
  }
  /* Cholesky S = F F' in the lower triangle of S. */
  for (j = 0; j < NY; ++j) {
    ampc_real pivot;
    for (i = j; i < NY; ++i) {
      ampc_real s = c->S[i][j];
      for (k = 0; k < j; ++k) s -= c->S[i][k] * c->S[j][k];
      c->S[i][j] = s;
    }
    pivot = c->S[j][j];
    if (!(pivot > RL(0)) || !is_finite(pivot)) return 0;
    c->S[j][j] = sqrt(pivot);
    for (i = j + 1; i < NY; ++i) c->S[i][j] /= c->S[j][j];
  }
  /* Row i of L (of M) solves S l' = apct(i, :)': forward with F, back with F'. */
  for (i = 0; i < NX; ++i) {
    for (j = 0; j < NY; ++j) {
      ampc_real sl = c->apct[i][j], sm = c->pct[i][j];
      for (k = 0; k < j; ++k) {
        sl -= c->S[j][k] * c->L[i][k];
        sm -= c->S[j][k] * c->M[i][k];
      }
      c->L[i][j] = sl / c->S[j][j];
      c->M[i][j] = sm / c->S[j][j];
    }
    for (j = NY - 1; j >= 0; --j) {
      ampc_real sl = c->L[i][j], sm = c->M[i][j];
      for (k = j + 1; k < NY; ++k) {
        sl -= c->S[k][j] * c->L[i][k];
        sm -= c->S[k][j] * c->M[i][k];
      }
      c->L[i][j] = sl / c->S[j][j];
      c->M[i][j] = sm / c->S[j][j];
    }
  }
  return 1;
}

/* x(k|k) from y (TimeVaryingKalmanFilter::Correct, gains already computed). */
static void kalman_correct(ampc_mpc_state* c, const ampc_real* y) {
  int i, k;
  for (i = 0; i < NY; ++i) {
    ampc_real s = y[i];
    for (k = 0; k < NX; ++k) s -= c->C[i][k] * c->x_pred[k];
    c->e[i] = s;
  }
  for (i = 0; i < NX; ++i) {
    ampc_real s = c->x_pred[i];
    for (k = 0; k < NY; ++k) s += c->M[i][k] * c->e[k];
    c->x_filt[i] = s;
  }
}

/* x(k+1|k) and P(k+1|k) (TimeVaryingKalmanFilter::Predict). */
static void kalman_predict(ampc_mpc_state* c, const ampc_real* u) {
  ampc_real ap[NX][NX], pn[NX][NX];
  int i, j, k;
  for (i = 0; i < NX; ++i) {
    ampc_real s = RL(0);
    for (k = 0; k < NX; ++k) s += c->A[i][k] * c->x_pred[k];
    for (k = 0; k < NU; ++k) s += c->B[i][k] * u[k];
    for (k = 0; k < NY; ++k) s += c->L[i][k] * c->e[k];
    c->x_filt[i] = s; /* scratch */
  }
  for (i = 0; i < NX; ++i) c->x_pred[i] = c->x_filt[i];
  for (i = 0; i < NX; ++i) {
    for (j = 0; j < NX; ++j) {
      ampc_real s = RL(0);
      for (k = 0; k < NX; ++k) s += c->A[i][k] * c->P[k][j];
      ap[i][j] = s;
    }
  }
  /* P+ = Q + A P A' - (A P C') L'. */
  for (i = 0; i < NX; ++i) {
    for (j = 0; j < NX; ++j) {
      ampc_real s = RL(0), t = RL(0);
      for (k = 0; k < NX; ++k) s += ap[i][k] * c->A[j][k];
      for (k = 0; k < NY; ++k) t += c->apct[i][k] * c->L[j][k];
      pn[i][j] = c->data->Q[i][j] + s - t;
    }
  }
  for (i = 0; i < NX; ++i) {
    for (j = 0; j < NX; ++j) c->P[i][j] = RL(0.5) * (pn[i][j] + pn[j][i]);
  }
  for (i = 0; i < NY; ++i) c->e[i] = RL(0);
}

/* S_x, S_u-1, S_u from one model for all stages, then P and the model rows of A
 * (CondensedMpcBuilder::UpdateModelParts). */
static void build_model_parts(ampc_mpc_state* c) {
  const ampc_mpc_data* d = c->data;
  ampc_qp* qp = &c->qp;
  int i, r, k, col, b, j, cur = 0;
  for (r = 0; r < NY; ++r) {
    for (k = 0; k < NX; ++k) c->ca[0][r][k] = c->C[r][k];
    for (col = 0; col < NU; ++col) c->markov[0][r][col] = RL(0);
  }
  for (i = 0; i < NP; ++i) {
    const int nxt = 1 - cur;
    for (col = 0; col < NU; ++col) {
      for (r = 0; r < NY; ++r) {
        ampc_real g = c->markov[i][r][col];
        for (k = 0; k < NX; ++k) g += c->ca[cur][r][k] * c->B[k][col];
        c->markov[i + 1][r][col] = g;
      }
    }
    for (col = 0; col < NX; ++col) {
      for (r = 0; r < NY; ++r) {
        ampc_real h = RL(0);
        for (k = 0; k < NX; ++k) h += c->ca[cur][r][k] * c->A[k][col];
        c->ca[nxt][r][col] = h;
      }
    }
    cur = nxt;
    for (r = 0; r < NY; ++r) {
      for (k = 0; k < NX; ++k) c->sx[i * NY + r][k] = c->ca[cur][r][k];
      for (col = 0; col < NU; ++col) c->su1[i * NY + r][col] = c->markov[i + 1][r][col];
    }
  }
  for (b = 0; b < NB; ++b) {
    const int start = d->block_start[b];
    for (i = 0; i < NP; ++i) {
      for (r = 0; r < NY; ++r) {
        for (col = 0; col < NU; ++col) {
          c->su[i * NY + r][b * NU + col] =
              i < start ? RL(0) : c->markov[i - start + 1][r][col];
        }
      }
    }
  }
  for (i = 0; i < NP; ++i) {
    for (r = 0; r < NY; ++r) {
      const ampc_real w = d->wy[i][r];
      for (k = 0; k < ND; ++k) c->wsu[i * NY + r][k] = (w * w) * c->su[i * NY + r][k];
    }
  }
  /* P = 2 (Hc + S_u' W_y^2 S_u) on the moves, 2 rho_eps on the slacks. */
  for (b = 0; b < NB; ++b) {
    for (j = 0; j < NU; ++j) {
      const int row = b * NU + j;
      int cb, cj;
      for (cb = 0; cb < NB; ++cb) {
        for (cj = 0; cj < NU; ++cj) {
          const int colv = cb * NU + cj;
          ampc_real h = RL(0), s = RL(0);
          if (cj == j) {
            const int later = b > cb ? b : cb;
            for (i = 0; i < NP; ++i) {
              if (d->block_of_stage[i] >= later) h += d->wu[i][j] * d->wu[i][j];
            }
            if (b == cb) h += d->wdu[d->block_start[b]][j] * d->wdu[d->block_start[b]][j];
          }
          for (k = 0; k < AMPC_MPC_NPY; ++k) s += c->su[k][row] * c->wsu[k][colv];
          qp->P[row][colv] = RL(2) * (h + s);
        }
      }
      for (k = ND; k < NV; ++k) qp->P[row][k] = RL(0);
    }
  }
  for (k = ND; k < NV; ++k) {
    for (j = 0; j < NV; ++j) qp->P[k][j] = k == j ? RL(2) * d->slack_weight : RL(0);
  }
  /* Constraint rows. */
  for (r = 0; r < NC; ++r) {
    const int a = d->row_a[r], ch = d->row_b[r];
    for (k = 0; k < NV; ++k) qp->A[r][k] = RL(0);
    switch (d->row_kind[r]) {
      case AMPC_MPC_ROW_U:
        for (b = 0; b <= a; ++b) qp->A[r][b * NU + ch] = RL(1);
        break;
      case AMPC_MPC_ROW_DU:
        qp->A[r][a * NU + ch] = RL(1);
        break;
      case AMPC_MPC_ROW_Y:
        for (k = 0; k < ND; ++k) qp->A[r][k] = c->su[a * NY + ch][k];
        if (NS > 0 && d->row_slack[r] >= 0) {
          qp->A[r][ND + d->row_slack[r]] = d->row_upper[r] ? -RL(1) : RL(1);
        }
        break;
      default: /* eps_a >= 0 (only with slacks) */
        if (NS > 0) qp->A[r][ND + a] = RL(1);
        break;
    }
  }
}

/* q, the constant r and the bounds for x(k|k), u(k-1) and the reference
 * (CondensedMpcBuilder::UpdateVectorParts). */
static void build_vector_parts(ampc_mpc_state* c, const ampc_real* reference) {
  const ampc_mpc_data* d = c->data;
  ampc_qp* qp = &c->qp;
  ampc_real r = RL(0);
  int i, j, k, b;
  for (i = 0; i < AMPC_MPC_NPY; ++i) {
    ampc_real s = RL(0), t = RL(0);
    for (k = 0; k < NX; ++k) s += c->sx[i][k] * c->x_filt[k];
    for (k = 0; k < NU; ++k) t += c->su1[i][k] * c->u_prev[k];
    c->y_free[i] = s + t;
    c->err[i] = c->y_free[i] - reference[i % NY];
  }
  for (k = 0; k < ND; ++k) {
    ampc_real s = RL(0);
    for (i = 0; i < AMPC_MPC_NPY; ++i) s += c->wsu[i][k] * c->err[i];
    qp->q[k] = RL(2) * s;
  }
  for (i = 0; i < NP; ++i) {
    for (j = 0; j < NY; ++j) {
      const ampc_real w = d->wy[i][j], e = c->err[i * NY + j];
      r += e * ((w * w) * e);
    }
  }
  for (i = 0; i < NP; ++i) {
    for (j = 0; j < NU; ++j) {
      const ampc_real w = d->wu[i][j];
      const ampc_real e = c->u_prev[j];
      r += w * w * e * e;
      for (b = 0; b <= d->block_of_stage[i]; ++b) qp->q[b * NU + j] += RL(2) * w * w * e;
    }
  }
  for (k = ND; k < NV; ++k) qp->q[k] = d->slack_linear_weight;
  c->r_const = r;
  for (k = 0; k < NC; ++k) {
    const int a = d->row_a[k], ch = d->row_b[k];
    switch (d->row_kind[k]) {
      case AMPC_MPC_ROW_U:
        qp->l[k] = d->u_lo[ch] - c->u_prev[ch];
        qp->u[k] = d->u_hi[ch] - c->u_prev[ch];
        break;
      case AMPC_MPC_ROW_DU:
        qp->l[k] = d->du_lo[ch];
        qp->u[k] = d->du_hi[ch];
        break;
      case AMPC_MPC_ROW_Y:
        if (d->row_upper[k]) {
          qp->l[k] = -(ampc_real)INFINITY;
          qp->u[k] = d->y_hi[ch] - c->y_free[a * NY + ch];
        } else {
          qp->l[k] = d->y_lo[ch] - c->y_free[a * NY + ch];
          qp->u[k] = (ampc_real)INFINITY;
        }
        break;
      default:
        qp->l[k] = RL(0);
        qp->u[k] = (ampc_real)INFINITY;
        break;
    }
  }
}

/* The shifted warm start (MpcQpBuilder::ShiftSolution). */
static void shift_solution(ampc_mpc_state* c) {
  const ampc_mpc_data* d = c->data;
  int k;
  for (k = 0; k < NV; ++k) {
    c->z_warm[k] = d->var_shift[k] >= 0 ? c->z_prev[d->var_shift[k]] : RL(0);
  }
  for (k = 0; k < NC; ++k) c->y_warm[k] = c->y_prev[d->row_shift[k]];
}

/* The plan from z: inputs, largest slack and cost (ExtractPlan). */
static void extract_plan(ampc_mpc_state* c) {
  const ampc_mpc_data* d = c->data;
  const ampc_qp* qp = &c->qp;
  ampc_real du[NP][NU];
  ampc_real pz, qz = RL(0), zpz = RL(0), slack = RL(0);
  int i, j, b;
  for (i = 0; i < NP; ++i) {
    for (j = 0; j < NU; ++j) du[i][j] = RL(0);
  }
  for (b = 0; b < NB; ++b) {
    for (j = 0; j < NU; ++j) du[d->block_start[b]][j] = qp->x[b * NU + j];
  }
  for (j = 0; j < NU; ++j) c->plan_u[0][j] = c->u_prev[j] + du[0][j];
  for (i = 1; i < NP; ++i) {
    for (j = 0; j < NU; ++j) c->plan_u[i][j] = c->plan_u[i - 1][j] + du[i][j];
  }
  for (i = ND; i < NV; ++i) {
    if (qp->x[i] > slack) slack = qp->x[i];
  }
  for (i = 0; i < NV; ++i) {
    pz = RL(0);
    for (j = 0; j < NV; ++j) pz += qp->P[i][j] * qp->x[j];
    zpz += qp->x[i] * pz;
    qz += qp->q[i] * qp->x[i];
  }
  c->diag.slack = slack;
  c->diag.cost = RL(0.5) * zpz + qz + c->r_const;
}

/* MpcSolver::Fallback. */
static void fallback(ampc_mpc_state* c, ampc_real* u) {
  int j;
  ++c->diag.fallback_count;
  c->diag.slack = nan_value();
  c->diag.cost = nan_value();
  if (c->have_plan && c->plan_age + 1 < NP) {
    ++c->plan_age;
    for (j = 0; j < NU; ++j) u[j] = c->plan_u[c->plan_age][j];
    c->diag.fallback = AMPC_MPC_FALLBACK_SHIFTED;
  } else {
    c->have_plan = 0;
    for (j = 0; j < NU; ++j) u[j] = c->u_prev[j];
    c->diag.fallback = AMPC_MPC_FALLBACK_HOLD;
  }
}

static int all_finite(const ampc_mpc_state* c, const ampc_real* reference) {
  int i, k;
  for (i = 0; i < NX; ++i) {
    if (!is_finite(c->x_filt[i])) return 0;
    for (k = 0; k < NX; ++k) {
      if (!is_finite(c->A[i][k])) return 0;
    }
    for (k = 0; k < NU; ++k) {
      if (!is_finite(c->B[i][k])) return 0;
    }
  }
  for (i = 0; i < NY; ++i) {
    if (!is_finite(reference[i])) return 0;
    for (k = 0; k < NX; ++k) {
      if (!is_finite(c->C[i][k])) return 0;
    }
  }
  for (i = 0; i < NU; ++i) {
    if (!is_finite(c->u_prev[i])) return 0;
  }
  return 1;
}

/* MpcSolver::Solve for this sample's model and vectors; writes u(k). */
static void solve_mpc(ampc_mpc_state* c, const ampc_real* reference, ampc_real* u) {
  const ampc_mpc_data* d = c->data;
  ampc_qp* qp = &c->qp;
  int ok, k, finite_y;
  if (!all_finite(c, reference)) {
    c->diag.qp_status = AMPC_QP_INVALID_INPUT;
    c->diag.iterations = 0;
    fallback(c, u);
    return;
  }
  build_model_parts(c);
  build_vector_parts(c, reference);
  ampc_qp_factor(qp);
  if (c->solved_once && d->warm_start && c->have_warm) {
    shift_solution(c);
    ampc_qp_warm_start(qp, c->y_warm);
  }
  c->solved_once = 1;
  ampc_qp_solve(qp);
  c->diag.qp_status = qp->status;
  c->diag.iterations = qp->iterations;
  ok = qp->status == AMPC_QP_SOLVED ||
       (d->accept_inaccurate && qp->status == AMPC_QP_SOLVED_INACCURATE);
  for (k = 0; ok && k < NV; ++k) ok = is_finite(qp->x[k]);
  if (ok) {
    extract_plan(c);
    c->have_plan = 1;
    c->plan_age = 0;
    finite_y = 1;
    for (k = 0; k < NV; ++k) c->z_prev[k] = qp->x[k];
    for (k = 0; k < NC; ++k) finite_y = finite_y && is_finite(qp->y[k]);
    for (k = 0; k < NC; ++k) c->y_prev[k] = finite_y ? qp->y[k] : RL(0);
    c->have_warm = 1;
    for (k = 0; k < NU; ++k) u[k] = c->plan_u[0][k];
    c->diag.fallback = AMPC_MPC_FALLBACK_NONE;
  } else {
    fallback(c, u);
    if (c->have_warm) {
      shift_solution(c);
      for (k = 0; k < NV; ++k) c->z_prev[k] = c->z_warm[k];
      for (k = 0; k < NC; ++k) c->y_prev[k] = c->y_warm[k];
    }
  }
}

int ampc_mpc_step(ampc_mpc_state* c, const ampc_real* y, const ampc_real* reference,
                  ampc_real rho, ampc_real* u) {
  int clamped, k, code = AMPC_MPC_OK;
  if (!is_finite(rho)) {
    for (k = 0; k < NU; ++k) u[k] = c->u_prev[k];
    return AMPC_MPC_BAD_RHO;
  }
  clamped = interpolate(c, rho);
  if (clamped && !c->data->clamp) code = AMPC_MPC_RHO_OUTSIDE;
  if (kalman_gains(c)) {
    kalman_correct(c, y);
  } else {
    /* C P C' + R not positive definite (the toolkit throws): no correction. */
    for (k = 0; k < NX; ++k) c->x_filt[k] = (ampc_real)NAN;
  }
  solve_mpc(c, reference, u);
  c->diag.rho_clamped = clamped;
  if (clamped) ++c->diag.rho_clamped_count;
  for (k = 0; k < NU; ++k) c->u_prev[k] = u[k];
  kalman_predict(c, c->u_prev);
  return code;
}
