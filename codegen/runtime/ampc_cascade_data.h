/* ampc_cascade_data.h: the constant data of the two loops, defined in the generated
 * ampc_data.c (private to the runtime). */
#ifndef AMPC_CASCADE_DATA_H
#define AMPC_CASCADE_DATA_H

#include "ampc_controller.h"

#if AMPC_OUTER_LOOP == AMPC_LOOP_PID
extern const ampc_pid_data ampc_outer_data; /* position loop */
#elif AMPC_OUTER_LOOP == AMPC_LOOP_LQG
extern const ampc_lqg_loop_data ampc_outer_data; /* position loop */
#endif

#if AMPC_INNER_LOOP == AMPC_LOOP_PID
extern const ampc_pid_data ampc_inner_data; /* lean loop */
#elif AMPC_INNER_LOOP == AMPC_LOOP_LQG
extern const ampc_lqg_loop_data ampc_inner_data; /* lean loop */
#elif AMPC_INNER_LOOP == AMPC_LOOP_MPC
extern const ampc_mpc_data ampc_inner_data; /* lean loop */
#endif

#endif /* AMPC_CASCADE_DATA_H */
