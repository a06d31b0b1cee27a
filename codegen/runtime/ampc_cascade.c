/* ampc_cascade.c: the cascade every exported controller shares: the position loop makes
 * the lean reference theta_ref from x_ref and x (scaled by AMPC_OUTER_OUTPUT_SCALE), the
 * lean loop makes the torque from theta_ref and theta (and the scheduling rho). Which
 * runtime unit runs each loop is fixed at compile time by AMPC_OUTER_LOOP and
 * AMPC_INNER_LOOP (ampc_config.h). */
#include <math.h>

#include "ampc_cascade_data.h"

static int ampc_all_finite(const ampc_real* v, int n) {
  int i;
  for (i = 0; i < n; ++i) {
    if (!isfinite(v[i])) return 0;
  }
  return 1;
}

void ampc_reset(ampc_controller* c) {
#if AMPC_OUTER_LOOP == AMPC_LOOP_PID
  ampc_pid_reset(&c->outer);
#else
  ampc_lqg_loop_reset(&c->outer, &ampc_outer_data);
#endif
#if AMPC_INNER_LOOP == AMPC_LOOP_PID
  ampc_pid_reset(&c->inner);
#elif AMPC_INNER_LOOP == AMPC_LOOP_LQG
  ampc_lqg_loop_reset(&c->inner, &ampc_inner_data);
#else
  ampc_mpc_reset(&c->inner);
#endif
  c->diagnostics.theta_ref = AMPC_R(0.0);
  c->diagnostics.qp_status = AMPC_QP_NOT_SOLVED;
  c->diagnostics.qp_iterations = 0;
  c->diagnostics.slack = AMPC_R(0.0);
  c->diagnostics.fallback = 0;
  c->diagnostics.rho_clamped = 0;
  c->diagnostics.steps = 0;
}

void ampc_init(ampc_controller* c) {
#if AMPC_INNER_LOOP == AMPC_LOOP_MPC
  ampc_mpc_init(&c->inner, &ampc_inner_data); /* binds the data, then resets */
#endif
  ampc_reset(c);
}

int ampc_step(ampc_controller* c, const ampc_real* measurement,
              const ampc_real* reference, const ampc_real* scheduling,
              ampc_real* output) {
  const ampc_real x = measurement[AMPC_MEASUREMENT_X];
  const ampc_real theta = measurement[AMPC_MEASUREMENT_THETA];
  const int finite = ampc_all_finite(measurement, AMPC_N_MEASUREMENT) &&
                     ampc_all_finite(reference, AMPC_N_REFERENCE) &&
                     ampc_all_finite(scheduling, AMPC_N_SCHEDULING);
  ampc_real theta_ref;
#if AMPC_OUTER_LOOP == AMPC_LOOP_PID
  theta_ref = AMPC_R(AMPC_OUTER_OUTPUT_SCALE) *
              ampc_pid_step(&c->outer, &ampc_outer_data, reference[0], x);
#else
  theta_ref = ampc_lqg_loop_step(&c->outer, &ampc_outer_data, reference[0], x);
#endif
#if AMPC_INNER_LOOP == AMPC_LOOP_PID
  output[0] = ampc_pid_step(&c->inner, &ampc_inner_data, theta_ref, theta);
  (void)scheduling;
#elif AMPC_INNER_LOOP == AMPC_LOOP_LQG
  output[0] = ampc_lqg_loop_step(&c->inner, &ampc_inner_data, theta_ref, theta);
  (void)scheduling;
#else
  {
    /* The MPC lean loop (ampc_mpc.h): the torque from theta, theta_ref (held over the
     * horizon) and rho, and its report. */
    const ampc_mpc_diagnostics* d;
#if AMPC_CONTROLLER_KIND == AMPC_KIND_MPC_LQG
    /* The fixed-model MPC runs on its one grid point whatever rho is (as the toolkit's
     * mpc_lqg): never clamped. */
    (void)scheduling;
    ampc_mpc_step(&c->inner, &theta, &theta_ref, ampc_inner_data.rho[0], output);
#else
    ampc_mpc_step(&c->inner, &theta, &theta_ref, scheduling[0], output);
#endif
    d = ampc_mpc_diag(&c->inner);
    c->diagnostics.qp_status = d->qp_status;
    c->diagnostics.qp_iterations = d->iterations;
    c->diagnostics.slack = d->slack;
    c->diagnostics.fallback = d->fallback != 0;
    c->diagnostics.rho_clamped = d->rho_clamped;
  }
#endif
  c->diagnostics.theta_ref = theta_ref;
  ++c->diagnostics.steps;
  return finite ? 0 : 1;
}

const ampc_diagnostics* ampc_get_diagnostics(const ampc_controller* c) {
  return &c->diagnostics;
}

size_t ampc_controller_size(void) { return sizeof(ampc_controller); }

int ampc_real_size(void) { return (int)sizeof(ampc_real); }

int ampc_controller_kind(void) { return AMPC_CONTROLLER_KIND; }

double ampc_sample_time(void) { return AMPC_TS; }

double ampc_torque_limit(void) { return AMPC_TORQUE_LIMIT; }

const char* ampc_controller_name(void) { return AMPC_CONTROLLER_NAME; }
