/* export_replay.c: replays a recorded input sequence through an exported controller
 * (scripts/export-targets builds it for the host and for aarch64 under qemu).
 *
 * Reads lines "x theta x_ref rho" from standard input; for each, one ampc_step; prints
 * "torque theta_ref" with 17 significant digits. Built with the export's sources:
 *   cc -std=c99 -I DIR scripts/export_replay.c DIR/*.c -lm */
#include <stdio.h>

#include "ampc_controller.h"

int main(void) {
  static ampc_controller c;
  double x, theta, x_ref, rho;
  ampc_init(&c);
  while (scanf("%lf %lf %lf %lf", &x, &theta, &x_ref, &rho) == 4) {
    ampc_real measurement[AMPC_N_MEASUREMENT], reference[AMPC_N_REFERENCE];
    ampc_real scheduling[AMPC_N_SCHEDULING], output[AMPC_N_OUTPUT];
    measurement[AMPC_MEASUREMENT_X] = (ampc_real)x;
    measurement[AMPC_MEASUREMENT_THETA] = (ampc_real)theta;
    reference[0] = (ampc_real)x_ref;
    scheduling[0] = (ampc_real)rho;
    ampc_step(&c, measurement, reference, scheduling, output);
    printf("%.17g %.17g\n", (double)output[0],
           (double)ampc_get_diagnostics(&c)->theta_ref);
  }
  return 0;
}
