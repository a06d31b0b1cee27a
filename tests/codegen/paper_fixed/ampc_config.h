/*
 * ampc_config.h for the tests: the sizes of the paper's MPC/LQG inner loop
 * (mpc_lqg's defaults: as ampc_lqg's in tests/codegen/paper/ampc_config.h, but one
 * model at the nominal rho, not scheduled).
 */
#ifndef AMPC_CONFIG_H_
#define AMPC_CONFIG_H_

#define AMPC_MPC_NX 5
#define AMPC_MPC_NU 1
#define AMPC_MPC_NY 1
#define AMPC_MPC_P 10
#define AMPC_MPC_NB 2
#define AMPC_MPC_NGRID 1
#define AMPC_MPC_NS 10
#define AMPC_MPC_NC 32 /* 2 torque rows, 20 theta rows, 10 slack rows */

#endif /* AMPC_CONFIG_H_ */
