/* ampc_lqg_loop.c: the LQG loop of ampc_lqg_loop.h, in the toolkit's order of
 * operations (Correct, feedback, conditional integration, Predict). */
#include "ampc_lqg_loop.h"

void ampc_lqg_loop_reset(ampc_lqg_loop_state* s, const ampc_lqg_loop_data* d) {
  int i;
  for (i = 0; i < AMPC_LQG_MAX_NX; ++i) {
    s->x_predicted[i] = AMPC_R(0.0);
    s->x_filtered[i] = AMPC_R(0.0);
  }
  s->innovation = AMPC_R(0.0);
  s->integral = AMPC_R(0.0);
  (void)d;
}

ampc_real ampc_lqg_loop_step(ampc_lqg_loop_state* s, const ampc_lqg_loop_data* d,
                             ampc_real reference, ampc_real measurement) {
  const int n = d->nx;
  ampc_real cx = AMPC_R(0.0), kx = AMPC_R(0.0);
  ampc_real unsaturated, u, error, du_dz, next[AMPC_LQG_MAX_NX];
  int saturated_high, saturated_low, i, j;
  /* Correct: e = y - C x_{k|k-1}, x_{k|k} = x_{k|k-1} + M e. */
  for (j = 0; j < n; ++j) cx += d->C[j] * s->x_predicted[j];
  s->innovation = measurement - cx;
  for (i = 0; i < n; ++i) s->x_filtered[i] = s->x_predicted[i] + d->M[i] * s->innovation;
  /* Feedback u = sat(-K [x_{k|k}; z_k]). */
  for (j = 0; j < n; ++j) kx += d->K[j] * s->x_filtered[j];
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
    for (j = 0; j < n; ++j) ax += d->A[i * n + j] * s->x_predicted[j];
    next[i] = ax + d->B[i] * u;
    next[i] += d->L[i] * s->innovation;
  }
  for (i = 0; i < n; ++i) {
    s->x_predicted[i] = next[i];
    s->x_filtered[i] = next[i];
  }
  s->innovation = AMPC_R(0.0);
  return u;
}
