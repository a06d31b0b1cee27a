/* ampc_pid.h: one discrete PID loop with a filtered derivative and back-calculation
 * anti-windup, as the toolkit's PidController (core/loops/pid.h):
 *   u_k = kp e_k + I_k + D_k,  D_k = tf/(tf+ts) D_{k-1} + kd/(tf+ts) (s_k - s_{k-1}),
 *   I_{k+1} = I_k + ts (ki e_k + kt (sat(u_k) - u_k)),
 * with s = -y (derivative on the measurement) or s = e. */
#ifndef AMPC_PID_H
#define AMPC_PID_H

#include "ampc_real.h"

/* The constant data of one PID loop (ampc_data.c). */
typedef struct {
  ampc_real kp;         /* proportional gain */
  ampc_real ki;         /* integral gain */
  ampc_real kd;         /* derivative gain */
  ampc_real tf;         /* derivative filter time constant, s (>= 0) */
  ampc_real ts;         /* sample time, s */
  ampc_real kt;         /* back-calculation gain, 1/s */
  ampc_real output_min; /* output limits */
  ampc_real output_max;
  int derivative_on_measurement; /* 1: s = -y, 0: s = e */
} ampc_pid_data;

/* The state of one PID loop. */
typedef struct {
  ampc_real integral;
  ampc_real derivative;
  ampc_real previous_signal;
  int first;
  ampc_real unsaturated; /* output before saturation at the last step */
} ampc_pid_state;

/* Clears the integrator and the derivative filter. */
void ampc_pid_reset(ampc_pid_state* s);

/* One sample: reference r, measurement y; returns the saturated output. */
ampc_real ampc_pid_step(ampc_pid_state* s, const ampc_pid_data* d, ampc_real reference,
                        ampc_real measurement);

#endif /* AMPC_PID_H */
