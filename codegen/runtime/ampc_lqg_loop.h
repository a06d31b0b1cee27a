/* ampc_lqg_loop.h: one LQG loop with integral action, as the toolkit's LqgLoop
 * (core/loops/lqg_loop.h): a steady-state Kalman filter in current-estimator form on a
 * discrete SISO model (A, B, C), LQI state feedback u = sat(-K [x_{k|k}; z_k]), and the
 * integrator z_{k+1} = z_k + ts (r_k - y_k), held while saturated in the direction of the
 * error (conditional integration). */
#ifndef AMPC_LQG_LOOP_H
#define AMPC_LQG_LOOP_H

#include "ampc_real.h"

/* The largest design-model order of the exported LQG loops (ampc_config.h). */
#ifndef AMPC_LQG_MAX_NX
#error "ampc_lqg_loop.h: ampc_config.h must define AMPC_LQG_MAX_NX"
#endif

/* The constant data of one LQG loop (ampc_data.c); matrices row-major. */
typedef struct {
  int nx;             /* design-model order, 1..AMPC_LQG_MAX_NX */
  const ampc_real* A; /* nx x nx discrete state matrix (ZOH at ts) */
  const ampc_real* B; /* nx input column */
  const ampc_real* C; /* nx output row */
  const ampc_real* M; /* nx innovation gain: x_{k|k} = x_{k|k-1} + M e_k */
  const ampc_real* L; /* nx predictor gain: x_{k+1|k} = A x_{k|k-1} + B u_k + L e_k */
  const ampc_real* K; /* nx + 1 LQI gain, the integrator's last */
  ampc_real ts;       /* sample time, s */
  ampc_real limit;    /* |u| bound (> 0; INFINITY for none) */
} ampc_lqg_loop_data;

/* The state of one LQG loop: x_{k|k-1} is x[current]; each step writes x_{k+1|k} into the
 * other row and flips current (no copy, which compilers may turn into a memcpy call). */
typedef struct {
  ampc_real x[2][AMPC_LQG_MAX_NX]; /* x_{k|k-1} in row `current` */
  int current;                     /* 0 or 1 */
  ampc_real integral;              /* z_k */
} ampc_lqg_loop_state;

/* Estimate and integrator back to zero. */
void ampc_lqg_loop_reset(ampc_lqg_loop_state* s, const ampc_lqg_loop_data* d);

/* One sample: reference r_k and measurement y_k; returns u_k within the limit. */
ampc_real ampc_lqg_loop_step(ampc_lqg_loop_state* s, const ampc_lqg_loop_data* d,
                             ampc_real reference, ampc_real measurement);

#endif /* AMPC_LQG_LOOP_H */
