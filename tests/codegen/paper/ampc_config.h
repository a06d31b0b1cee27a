/*
 * ampc_config.h for the tests: the sizes of the paper's AMPC/LQG inner loop
 * (ampc_lqg's defaults: the pendulum model [x, theta, dx, dtheta] plus one input
 * disturbance, torque in, theta_cog out, p = 10, m = 2, rho_grid {0.2, 0.3, 0.4}, soft
 * |theta| bound with one slack per stage, hard torque bounds), as a generated export
 * would write them. AMPC_REAL comes from the compiler command line (float build).
 */
#ifndef AMPC_CONFIG_H_
#define AMPC_CONFIG_H_

#define AMPC_MPC_NX 5
#define AMPC_MPC_NU 1
#define AMPC_MPC_NY 1
#define AMPC_MPC_P 10
#define AMPC_MPC_NB 2
#define AMPC_MPC_NGRID 3
#define AMPC_MPC_NS 10
#define AMPC_MPC_NC 32 /* 2 torque rows, 20 theta rows, 10 slack rows */

#endif /* AMPC_CONFIG_H_ */
