/*
 * ampc_qp_dense.h: a dense strictly convex QP solver in plain C99 for the exported
 * adaptive MPC (no heap, no recursion, no I/O, libm only).
 *
 * Problem: min 1/2 x'Px + q'x  subject to  l <= A x <= u, with P (n x n) positive
 * definite and A (m x n); a row with l = u is an equality, a side with |bound| >=
 * AMPC_QP_INF is absent, a row with both sides absent is ignored.
 *
 * Method: the dual active-set method of Goldfarb and Idnani (Math. Programming 27,
 * 1983) on the Cholesky factor P = L L', with J = L^-T Q and R from the QR
 * factorization of L^-1 N (N the normals of the working set), updated by Givens
 * rotations as constraints enter and leave; the most violated row (per unit row norm)
 * enters first. It follows the toolkit's "active_set" backend
 * (solvers/active_set/active_set_solver.cc) in its exact mode: the MPC Hessian is
 * positive definite, so the proximal outer loop that backend wraps around the same
 * inner method for singular P is not needed and not implemented. A P whose Cholesky
 * factor fails, or whose smallest squared pivot is below 1e-10 of its largest (where
 * the toolkit would switch to its proximal loop), is reported as
 * AMPC_QP_NUMERICAL_ERROR. There is no time limit; the work is bounded by
 * max_iterations working-set changes plus at most six refinements.
 *
 * Sizes: the arrays are fixed at AMPC_QP_NV variables and AMPC_QP_NC constraints
 * (compile-time constants, by default the MPC's NB NU + NS and NC of
 * ampc_config.h); a problem may use n <= AMPC_QP_NV and m <= AMPC_QP_NC of them.
 *
 * Precision: every number is an AMPC_REAL (double unless the configuration header or
 * the compiler command line defines it, e.g. -DAMPC_REAL=float).
 */
#ifndef AMPC_QP_DENSE_H_
#define AMPC_QP_DENSE_H_

#include "ampc_config.h"

#ifndef AMPC_REAL
#define AMPC_REAL double /**< The arithmetic type: double or float. */
#endif

#ifndef AMPC_QP_NV
#define AMPC_QP_NV (AMPC_MPC_NB * AMPC_MPC_NU + AMPC_MPC_NS) /**< Largest n. */
#endif
#ifndef AMPC_QP_NC
#define AMPC_QP_NC AMPC_MPC_NC /**< Largest m. */
#endif

/** A bound whose magnitude is at least this is absent (as the toolkit's kQpInfinity). */
#define AMPC_QP_INF 1e20

#ifdef __cplusplus
extern "C" {
#endif

#ifndef AMPC_REAL_H /* the export's ampc_real.h, included first, has declared it */
/** The arithmetic type of the runtime (AMPC_REAL). */
typedef AMPC_REAL ampc_real;
#endif

/* Outcomes of ampc_qp_solve: the values of the toolkit's QpStatus (in its order), the
 * same macros as the exported controller's ampc_controller.h (a repeated identical
 * definition is allowed; a different one is an error). AMPC_QP_DUAL_INFEASIBLE and
 * AMPC_QP_TIME_LIMIT are never returned here. */
#define AMPC_QP_NOT_SOLVED 0        /**< No solve yet. */
#define AMPC_QP_SOLVED 1            /**< Residuals within eps_abs. */
#define AMPC_QP_SOLVED_INACCURATE 2 /**< Residuals within 1000 eps_abs only. */
#define AMPC_QP_PRIMAL_INFEASIBLE 3 /**< A violated row cannot be made to hold. */
#define AMPC_QP_DUAL_INFEASIBLE 4   /**< (Unbounded: impossible with P > 0.) */
#define AMPC_QP_MAX_ITERATIONS 5    /**< max_iterations working-set changes. */
#define AMPC_QP_TIME_LIMIT 6        /**< (No time limit here.) */
#define AMPC_QP_NUMERICAL_ERROR \
  7                             /**< P not (well) positive definite, or residuals off. */
#define AMPC_QP_INVALID_INPUT 8 /**< Sizes out of range or a NaN in the data. */

/** The problem, the factors, the working set and the workspace of one dense QP. */
typedef struct {
  /* Problem: the caller writes n, m, P, q, A, l, u (P and A then need ampc_qp_factor). */
  int n;                               /**< Variables, 1 <= n <= AMPC_QP_NV. */
  int m;                               /**< Rows, 0 <= m <= AMPC_QP_NC. */
  ampc_real P[AMPC_QP_NV][AMPC_QP_NV]; /**< Hessian, symmetric positive definite. */
  ampc_real q[AMPC_QP_NV];             /**< Linear term. */
  ampc_real A[AMPC_QP_NC][AMPC_QP_NV]; /**< Constraint rows. */
  ampc_real l[AMPC_QP_NC];             /**< Lower bounds (<= -AMPC_QP_INF: none). */
  ampc_real u[AMPC_QP_NC];             /**< Upper bounds (>= AMPC_QP_INF: none). */
  ampc_real eps_abs;                   /**< Residual tolerance, > 0. */
  int max_iterations;                  /**< Bound on working-set changes, >= 1. */

  /* Solution of the last ampc_qp_solve. */
  ampc_real x[AMPC_QP_NV]; /**< Primal solution. */
  ampc_real y[AMPC_QP_NC]; /**< Multipliers, toolkit sign: > 0 upper active, < 0 lower. */
  int status;              /**< An AMPC_QP_* outcome. */
  int iterations;          /**< Working-set changes of the last solve. */
  ampc_real primal_residual; /**< max(Ax - u, l - Ax, 0) at x. */
  ampc_real dual_residual;   /**< |Px + q + A'y|_inf at (x, y). */

  /* Factors and working set (internal). */
  int factor_ok;                       /**< P factored and L^-T finite. */
  ampc_real G[AMPC_QP_NV][AMPC_QP_NV]; /**< Lower Cholesky factor L of P. */
  ampc_real J[AMPC_QP_NV][AMPC_QP_NV]; /**< L^-T Q. */
  ampc_real R[AMPC_QP_NV][AMPC_QP_NV]; /**< Upper triangular, q x q in the corner. */
  ampc_real row_norm[AMPC_QP_NC];      /**< |a_i|_2. */
  ampc_real row_norm1[AMPC_QP_NC];     /**< |a_i|_1. */
  signed char row_kind[AMPC_QP_NC];    /**< 0 ignored, 1 inequality, 2 equality. */
  signed char set_aside[AMPC_QP_NC];   /**< Skipped for the rest of an inner solve. */
  int position[AMPC_QP_NC];            /**< Place in the working set, or -1. */
  int nact;                            /**< Size of the working set. */
  int active_row[AMPC_QP_NV];          /**< Rows of the working set. */
  signed char active_sign[AMPC_QP_NV]; /**< +1: a_i x >= l_i, -1: a_i x <= u_i. */
  signed char active_eq[AMPC_QP_NV];   /**< 1 for equalities (never dropped). */
  ampc_real mult[AMPC_QP_NV];          /**< Working-set multipliers (>= 0 ineq). */
  int nwarm;                           /**< Rows of the next warm start. */
  int warm_row[AMPC_QP_NC];            /**< Warm-start rows, in order. */
  signed char warm_sign[AMPC_QP_NC];   /**< Their signs. */

  /* Workspace. */
  ampc_real d[AMPC_QP_NV];
  ampc_real z[AMPC_QP_NV];
  ampc_real r[AMPC_QP_NV];
  ampc_real w[AMPC_QP_NV];
  ampc_real v[AMPC_QP_NV];
  ampc_real ax[AMPC_QP_NC];
} ampc_qp;

/** Empties the working set and the warm start, and sets eps_abs 1e-6 and max_iterations
 * 500 (QpSettings::ForMpc). */
void ampc_qp_init(ampc_qp* qp);

/** Factors P (exact mode test, L^-T finite) and takes the row norms of A; call after P,
 * A, n or m change; returns AMPC_QP_NOT_SOLVED when ready, else the AMPC_QP_* failure. */
int ampc_qp_factor(ampc_qp* qp);

/** Sets the next solve's initial working set from multipliers y (m, toolkit sign), as the
 * toolkit's WarmStart: y_i > 0 with a finite u_i: upper side, y_i < 0 with a finite l_i:
 * lower side. */
void ampc_qp_warm_start(ampc_qp* qp, const ampc_real* y);

/** Solves the QP from the warm-start working set (by default the final working set of the
 * previous solve) and returns qp->status; x, y, iterations and the residuals are set. */
int ampc_qp_solve(ampc_qp* qp);

#ifdef __cplusplus
}
#endif

#endif /* AMPC_QP_DENSE_H_ */
