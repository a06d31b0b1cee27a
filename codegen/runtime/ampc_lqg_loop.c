/* ampc_lqg_loop.c: the LQG loop of ampc_lqg_loop.h, in the toolkit's order of
 * operations (Correct, feedback, conditional integration, Predict). */
#include "ampc_lqg_loop.h"

void ampc_lqg_loop_reset(ampc_lqg_loop_state* s, const ampc_lqg_loop_data* d) {
  int i;
  for (i = 0; i < AMPC_LQG_MAX_NX; ++i) {
    s->x[0][i] = AMPC_R(0.0);
    s->x[1][i] = AMPC_R(0.0);
  }
  s->current = 0;
  s->integral = AMPC_R(0.0);
  (void)d;
}

ampc_real ampc_lqg_loop_step(ampc_lqg_loop_state* s, const ampc_lqg_loop_data* d,
                             ampc_real reference, ampc_real measurement) {
  const int n = d->nx;
  const ampc_real* x_predicted = s->x[s->current];
  ampc_real* x_next = s->x[1 - s->current];
  ampc_real x_filtered[AMPC_LQG_MAX_NX];
  ampc_real cx = AMPC_R(0.0), kx = AMPC_R(0.0);
  ampc_real innovation, unsaturated, u, error, du_dz;
  int saturated_high, saturated_low, i, j;
  /* Correct: e = y - C x_{k|k-1}, x_{k|k} = x_{k|k-1} + M e. */
  for (j = 0; j < n; ++j) cx += d->C[j] * x_predicted[j];
  innovation = measurement - cx;
  for (i = 0; i < n; ++i) x_filtered[i] = x_predicted[i] + d->M[i] * innovation;
  /* Feedback u = sat(-K [x_{k|k}; z_k]). */
  for (j = 0; j < n; ++j) kx += d->K[j] * x_filtered[j];
  unsaturated = -kx - d->K[n] * s->integral;
  u = AMPC_CLAMP(unsaturated, -d->limit, d->limit);
  /* Conditional integration: not while that pushes further into saturation. */
  error = reference - measurement;
  du_dz = -d->K[n];
  saturated_high = unsaturated > d->limit && du_dz * error > AMPC_R(0.0);
  saturated_low = unsaturated < -d->limit && du_dz * error < AMPC_R(0.0);
  if (!saturated_high && !saturated_low) s->integral += d->ts * error;
  /* Predict: x_{k+1|k} = A x_{k|k-1} + B u + L e. */
  for (i = 0; i < n; ++i) {
    ampc_real ax = AMPC_R(0.0);
    for (j = 0; j < n; ++j) ax += d->A[i * n + j] * x_predicted[j];
    x_next[i] = ax + d->B[i] * u;
    x_next[i] += d->L[i] * innovation;
  }
  s->current = 1 - s->current;
  return u;
}
