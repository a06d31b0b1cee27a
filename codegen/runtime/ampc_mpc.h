/*
 * ampc_mpc.h: the adaptive MPC of the toolkit (AdaptiveMpcController with the
 * condensed formulation, core/mpc/mpc_controller.h) as a plain C99 runtime: no heap,
 * no recursion, no I/O, libm only, every array of a compile-time size.
 *
 * Per sample, as the toolkit's Step: (1) the discrete augmented LPV model [x; x_d] is
 * interpolated at rho between the two neighbouring grid points (LpvModel::AtInto,
 * A = (1 - s) A_i + s A_i+1, likewise B and C); rho outside the grid takes the end
 * point's model and is flagged; (2) the time-varying Kalman filter's measurement update
 * (paper eq. 26: L, M from P and the model at rho, x(k|k) = x(k|k-1) + M e);
 * (3) the condensed QP over the blocked moves and the output slacks
 * (CondensedMpcBuilder, paper eq. 21-25) from x(k|k), u(k-1) and the reference held
 * over the horizon; (4) the QP solved by ampc_qp_dense (Goldfarb-Idnani, exact mode)
 * warm-started from the previous solution shifted by one stage (its multipliers'
 * signs give the initial working set); (5) on a failed solve the MpcSolver fallback:
 * the next input of the last successful plan while it has inputs left, else u(k-1);
 * (6) the filter's time update with the input applied.
 *
 * Configuration: ampc_mpc.h includes "ampc_config.h", which a generated export
 * (or a test) supplies; it must define the sizes
 *   AMPC_MPC_NX     states of the augmented model (plant states + disturbances)
 *   AMPC_MPC_NU     manipulated inputs
 *   AMPC_MPC_NY     measured and controlled outputs
 *   AMPC_MPC_P      prediction horizon p
 *   AMPC_MPC_NB     move blocks (the control horizon m)
 *   AMPC_MPC_NGRID  grid points of the LPV model (1: a fixed model)
 *   AMPC_MPC_NS     slack variables (0 without soft output bounds)
 *   AMPC_MPC_NC     QP constraint rows (>= 1)
 * and may define AMPC_REAL (double by default; float for single precision, e.g.
 * -DAMPC_REAL=float). The QP has AMPC_MPC_NV = NB NU + NS variables.
 *
 * Data: an ampc_mpc_data (constant; may live in flash) that the exporter fills from
 * the toolkit's controller: the grid of augmented discrete models, the Kalman
 * covariances, the weights per stage, the bounds, and the QP row layout with its
 * warm-start shift maps (rows in the condensed builder's order: u bounds, du bounds,
 * output bounds, eps >= 0). State and workspace: an ampc_mpc_state, which the caller owns
 * (static or on its stack); the runtime keeps no static state, so several controllers
 * of the same sizes may run side by side.
 *
 * Where it differs from the toolkit's controller:
 * - the QP solver has the exact mode only (ampc_qp_dense.h): a Hessian that is not
 *   well positive definite is AMPC_QP_NUMERICAL_ERROR and takes the fallback, where
 *   the toolkit's backend would continue in its proximal loop; there is no time limit;
 * - rho off the grid is always clamped (and flagged); with clamp = 0, where the
 *   toolkit would throw, the step also returns AMPC_MPC_RHO_OUTSIDE; a non-finite rho
 *   returns AMPC_MPC_BAD_RHO with u(k-1) held;
 * - an innovation covariance that is not positive definite (the toolkit throws) makes
 *   the estimate NaN, so the MPC takes its fallback until ampc_mpc_reset;
 * - the reference is held over the horizon, u^r = 0, no measured disturbances, one
 *   frozen model for all stages (as AdaptiveMpcController uses the MPC).
 *
 * Compilation: IEEE arithmetic is assumed (no -ffast-math: NaN tests and infinite
 * bounds). At -O2 GCC may turn plain loops into calls of memset, memcpy or memmove;
 * -fno-tree-loop-distribute-patterns keeps the objects' undefined symbols to libm's.
 * In float the QP tolerance (qp_eps_abs) must suit single precision, about 1e-4 for
 * the paper's problem, whose Hessian carries 2 rho_eps = 2e5 on its slack diagonal.
 */
#ifndef AMPC_MPC_H_
#define AMPC_MPC_H_

#include "ampc_qp_dense.h"

#define AMPC_MPC_ND (AMPC_MPC_NB * AMPC_MPC_NU) /**< Move variables. */
#define AMPC_MPC_NV (AMPC_MPC_ND + AMPC_MPC_NS) /**< QP variables. */
#define AMPC_MPC_NPY (AMPC_MPC_P * AMPC_MPC_NY) /**< Stacked predictions. */

#ifdef __cplusplus
extern "C" {
#endif

/** Kinds of QP rows in ampc_mpc_data::row_kind. */
enum {
  AMPC_MPC_ROW_U = 0,  /**< u_min <= u <= u_max on block row_a, channel row_b. */
  AMPC_MPC_ROW_DU = 1, /**< du_min <= du <= du_max on block row_a, channel row_b. */
  AMPC_MPC_ROW_Y = 2, /**< y bound on stage row_a, output row_b (row_upper, row_slack). */
  AMPC_MPC_ROW_SLACK = 3 /**< eps_row_a >= 0. */
};

/** What was applied at a sample (the toolkit's MpcFallback). */
enum {
  AMPC_MPC_FALLBACK_NONE = 0,    /**< The QP solved: the first move of the new plan. */
  AMPC_MPC_FALLBACK_SHIFTED = 1, /**< The next input of the last successful plan. */
  AMPC_MPC_FALLBACK_HOLD = 2     /**< u(k) = u(k-1). */
};

/** Return codes of ampc_mpc_step. */
enum {
  AMPC_MPC_OK = 0, /**< A move was computed (a QP fallback is in the diagnostics). */
  AMPC_MPC_RHO_OUTSIDE =
      1,               /**< rho off the grid with clamp = 0: the end point was used. */
  AMPC_MPC_BAD_RHO = 2 /**< rho not finite: u(k-1) held, the state not advanced. */
};

/** The constant description of one exported adaptive MPC (sizes from ampc_config.h).
 */
typedef struct {
  ampc_real rho[AMPC_MPC_NGRID]; /**< Grid, strictly increasing. */
  ampc_real A[AMPC_MPC_NGRID][AMPC_MPC_NX][AMPC_MPC_NX]; /**< Augmented discrete A_i. */
  ampc_real B[AMPC_MPC_NGRID][AMPC_MPC_NX][AMPC_MPC_NU]; /**< Manipulated-input B_i. */
  ampc_real C[AMPC_MPC_NGRID][AMPC_MPC_NY][AMPC_MPC_NX]; /**< Output C_i. */
  int clamp; /**< 1: rho off the grid is clamped silently (counted); 0: also
                AMPC_MPC_RHO_OUTSIDE. */

  ampc_real Q[AMPC_MPC_NX]
             [AMPC_MPC_NX]; /**< Process covariance on [x; x_d], symmetric. */
  ampc_real R[AMPC_MPC_NY]
             [AMPC_MPC_NY]; /**< Measurement covariance, positive definite. */
  ampc_real p0;             /**< P(0|-1) = p0 I, > 0. */

  ampc_real wy[AMPC_MPC_P][AMPC_MPC_NY];  /**< w^y of stage i, output j. */
  ampc_real wu[AMPC_MPC_P][AMPC_MPC_NU];  /**< w^u of stage i, input j. */
  ampc_real wdu[AMPC_MPC_P][AMPC_MPC_NU]; /**< w^du of stage i, input j. */
  int block_start[AMPC_MPC_NB];           /**< First stage of each move block. */
  int block_of_stage[AMPC_MPC_P];         /**< Block of each stage. */
  ampc_real u_lo[AMPC_MPC_NU];            /**< u_min (-INFINITY: none). */
  ampc_real u_hi[AMPC_MPC_NU];            /**< u_max (INFINITY: none). */
  ampc_real du_lo[AMPC_MPC_NU];           /**< du_min per sample. */
  ampc_real du_hi[AMPC_MPC_NU];           /**< du_max per sample. */
  ampc_real y_lo[AMPC_MPC_NY];            /**< y_min. */
  ampc_real y_hi[AMPC_MPC_NY];            /**< y_max. */
  ampc_real slack_weight;                 /**< rho_eps, quadratic slack weight, > 0. */
  ampc_real slack_linear_weight;          /**< rho_eps,1, linear slack weight, >= 0. */

  signed char row_kind[AMPC_MPC_NC];  /**< AMPC_MPC_ROW_* of each QP row. */
  int row_a[AMPC_MPC_NC];             /**< Block, stage or slack of the row. */
  int row_b[AMPC_MPC_NC];             /**< Channel or output of the row. */
  signed char row_upper[AMPC_MPC_NC]; /**< y rows: 1 for y <= y_max (+eps), 0 for y >=
                                         y_min (-eps). */
  int row_slack[AMPC_MPC_NC]; /**< y rows: slack softening the row, or -1 (hard). */
  int var_shift[AMPC_MPC_NV]; /**< Warm start: z_next(k) = z(var_shift[k]), -1: 0. */
  int row_shift[AMPC_MPC_NC]; /**< Warm start: y_next(k) = y(row_shift[k]). */

  ampc_real qp_eps_abs;  /**< QP residual tolerance (the toolkit's qp_tolerance). */
  int qp_max_iterations; /**< Worst-case bound on working-set changes per solve. */
  int warm_start;        /**< 1: warm-start every solve from the shifted solution. */
  int accept_inaccurate; /**< 1: AMPC_QP_SOLVED_INACCURATE is applied (else a fallback).
                          */
} ampc_mpc_data;

/** What one sample reports (the toolkit's MpcStepReport). */
typedef struct {
  int qp_status;         /**< AMPC_QP_* outcome of this sample's solve. */
  int iterations;        /**< Working-set changes of this sample's solve. */
  ampc_real slack;       /**< Largest slack of the plan applied (NaN on a fallback). */
  ampc_real cost;        /**< J of eq. 23 at the new plan (NaN on a fallback). */
  int fallback;          /**< AMPC_MPC_FALLBACK_* applied this sample. */
  int fallback_count;    /**< Fallbacks since init or reset. */
  int rho_clamped;       /**< rho was outside the grid this sample. */
  int rho_clamped_count; /**< Clamped samples since init or reset. */
} ampc_mpc_diagnostics;

/** State and workspace of one exported adaptive MPC. */
typedef struct {
  const ampc_mpc_data* data; /**< The description (not copied). */

  /* Model at rho(k). */
  ampc_real A[AMPC_MPC_NX][AMPC_MPC_NX]; /**< A(rho). */
  ampc_real B[AMPC_MPC_NX][AMPC_MPC_NU]; /**< B(rho). */
  ampc_real C[AMPC_MPC_NY][AMPC_MPC_NX]; /**< C(rho). */

  /* Time-varying Kalman filter. */
  ampc_real x_pred[AMPC_MPC_NX];            /**< x(k|k-1). */
  ampc_real x_filt[AMPC_MPC_NX];            /**< x(k|k). */
  ampc_real P[AMPC_MPC_NX][AMPC_MPC_NX];    /**< P(k|k-1). */
  ampc_real L[AMPC_MPC_NX][AMPC_MPC_NY];    /**< Predictor gain. */
  ampc_real M[AMPC_MPC_NX][AMPC_MPC_NY];    /**< Innovation gain. */
  ampc_real apct[AMPC_MPC_NX][AMPC_MPC_NY]; /**< A P C'. */
  ampc_real pct[AMPC_MPC_NX][AMPC_MPC_NY];  /**< P C'. */
  ampc_real S[AMPC_MPC_NY][AMPC_MPC_NY];    /**< Cholesky factor of C P C' + R. */
  ampc_real e[AMPC_MPC_NY];                 /**< Innovation. */
  ampc_real u_prev[AMPC_MPC_NU];            /**< u(k-1). */

  /* Condensed prediction. */
  ampc_real ca[2][AMPC_MPC_NY][AMPC_MPC_NX]; /**< C A^i (two buffers). */
  ampc_real markov[AMPC_MPC_P + 1][AMPC_MPC_NY]
                  [AMPC_MPC_NU];            /**< G_k = sum_{l<k} C A^l B. */
  ampc_real sx[AMPC_MPC_NPY][AMPC_MPC_NX];  /**< S_x. */
  ampc_real su1[AMPC_MPC_NPY][AMPC_MPC_NU]; /**< S_u-1. */
  ampc_real su[AMPC_MPC_NPY][AMPC_MPC_ND];  /**< S_u on the blocks' moves. */
  ampc_real wsu[AMPC_MPC_NPY][AMPC_MPC_ND]; /**< W_y^2 S_u. */
  ampc_real y_free[AMPC_MPC_NPY];           /**< Free response. */
  ampc_real err[AMPC_MPC_NPY];              /**< Free response - reference. */
  ampc_real r_const;                        /**< J at zero moves. */

  /* QP and MpcSolver state. */
  ampc_qp qp;                                /**< The dense QP and its solver. */
  ampc_real plan_u[AMPC_MPC_P][AMPC_MPC_NU]; /**< Inputs of the last successful plan. */
  int have_plan;                             /**< plan_u is valid. */
  int plan_age;                              /**< Samples since that plan. */
  int have_warm;                             /**< z_prev, y_prev hold a solution. */
  int solved_once;                           /**< A QP was built (warm start possible). */
  ampc_real z_prev[AMPC_MPC_NV];             /**< Last solution (shifted on fallbacks). */
  ampc_real y_prev[AMPC_MPC_NC];             /**< Its multipliers. */
  ampc_real z_warm[AMPC_MPC_NV];             /**< Shift workspace. */
  ampc_real y_warm[AMPC_MPC_NC];             /**< Shift workspace. */
  ampc_mpc_diagnostics diag;                 /**< The last step's report. */
} ampc_mpc_state;

/** Binds the controller to its data, empties the QP's working set and resets it
 * (ampc_mpc_reset). */
void ampc_mpc_init(ampc_mpc_state* c, const ampc_mpc_data* data);

/** Restarts the estimator at x(0|-1) = 0, P(0|-1) = p0 I, u(-1) = 0, and forgets the
 * plan, the shifted warm start and the counters (the QP's last working set stays its next
 * start, as in the toolkit). */
void ampc_mpc_reset(ampc_mpc_state* c);

/** One sample: y (NY) measured at k, the reference r (NY, held over the horizon), rho(k);
 * writes u(k) (NU) and returns an AMPC_MPC_* code. */
int ampc_mpc_step(ampc_mpc_state* c, const ampc_real* y, const ampc_real* reference,
                  ampc_real rho, ampc_real* u);

/** The last step's diagnostics. */
const ampc_mpc_diagnostics* ampc_mpc_diag(const ampc_mpc_state* c);

#ifdef __cplusplus
}
#endif

#endif /* AMPC_MPC_H_ */
