/*
 * ampc_config.h for the MIMO check (tests/codegen/mimo/mimo_runtime_check.cc): two
 * manipulated inputs and one disturbance on three plant states, two outputs, p = 8,
 * move blocks {1, 2, 5}, two grid points; u and du bounds on both inputs, output 0 soft
 * on both sides with one slack for all stages, output 1 hard above.
 */
#ifndef AMPC_CONFIG_H_
#define AMPC_CONFIG_H_

#define AMPC_MPC_NX 4
#define AMPC_MPC_NU 2
#define AMPC_MPC_NY 2
#define AMPC_MPC_P 8
#define AMPC_MPC_NB 3
#define AMPC_MPC_NGRID 2
#define AMPC_MPC_NS 1
#define AMPC_MPC_NC 37 /* 6 u rows, 6 du rows, 24 output rows, 1 slack row */

#endif /* AMPC_CONFIG_H_ */
