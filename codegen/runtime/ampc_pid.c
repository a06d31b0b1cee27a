/* ampc_pid.c: the PID loop of ampc_pid.h, in the toolkit's order of operations. */
#include "ampc_pid.h"

void ampc_pid_reset(ampc_pid_state* s) {
  s->integral = AMPC_R(0.0);
  s->derivative = AMPC_R(0.0);
  s->previous_signal = AMPC_R(0.0);
  s->first = 1;
  s->unsaturated = AMPC_R(0.0);
}

ampc_real ampc_pid_step(ampc_pid_state* s, const ampc_pid_data* d, ampc_real reference,
                        ampc_real measurement) {
  const ampc_real error = reference - measurement;
  const ampc_real signal = d->derivative_on_measurement ? -measurement : error;
  ampc_real output;
  if (s->first) {
    s->previous_signal = signal;
    s->first = 0;
  }
  s->derivative = (d->tf / (d->tf + d->ts)) * s->derivative +
                  d->kd / (d->tf + d->ts) * (signal - s->previous_signal);
  s->previous_signal = signal;
  s->unsaturated = d->kp * error + s->integral + s->derivative;
  output = AMPC_CLAMP(s->unsaturated, d->output_min, d->output_max);
  s->integral += d->ts * (d->ki * error + d->kt * (output - s->unsaturated));
  return output;
}
