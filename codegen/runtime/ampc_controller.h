/* ampc_controller.h: the API of a controller exported by `ampc export`.
 *
 * The runtime is plain C99: no heap, no recursion, no I/O, libm only. Every size is a
 * compile-time constant of ampc_config.h (written by `ampc export` with the controller's
 * data in ampc_data.c); the caller owns the one state struct, ampc_controller, whose size
 * is sizeof(ampc_controller). The precision is the macro AMPC_REAL (double or float),
 * defaulted by ampc_config.h to the exported precision and overridable with
 * -DAMPC_REAL=float.
 *
 * Use: ampc_init(&c) once, ampc_reset(&c) before a new run, then every sample
 * ampc_step(&c, measurement, reference, scheduling, output) and, if wanted,
 * ampc_get_diagnostics(&c). */
#ifndef AMPC_CONTROLLER_H
#define AMPC_CONTROLLER_H

#include <stddef.h>

/* Controller kinds (AMPC_CONTROLLER_KIND): the cascades the toolkit can export. */
#define AMPC_KIND_PID_PID 1  /* PID position loop, PID lean loop */
#define AMPC_KIND_LQG_LQG 2  /* LQG position loop, LQI + Kalman lean loop */
#define AMPC_KIND_AMPC_LQG 3 /* LQG position loop, adaptive (LPV) MPC lean loop */
#define AMPC_KIND_MPC_LQG 4  /* LQG position loop, fixed-model MPC lean loop */

/* Loop kinds (AMPC_OUTER_LOOP, AMPC_INNER_LOOP): the runtime unit each loop runs on. */
#define AMPC_LOOP_PID 1 /* ampc_pid.h */
#define AMPC_LOOP_LQG 2 /* ampc_lqg_loop.h */
#define AMPC_LOOP_MPC 3 /* ampc_mpc.h (the MPC lean loop of AMPC/LQG and MPC/LQG) */

/* QP statuses of ampc_diagnostics.qp_status, in the order of the toolkit's QpStatus. */
#define AMPC_QP_NOT_SOLVED 0
#define AMPC_QP_SOLVED 1
#define AMPC_QP_SOLVED_INACCURATE 2
#define AMPC_QP_PRIMAL_INFEASIBLE 3
#define AMPC_QP_DUAL_INFEASIBLE 4
#define AMPC_QP_MAX_ITERATIONS 5
#define AMPC_QP_TIME_LIMIT 6
#define AMPC_QP_NUMERICAL_ERROR 7

#include "ampc_real.h"

/* The signals of ampc_step, by index. */
#define AMPC_N_MEASUREMENT 2     /* measurement[]: */
#define AMPC_MEASUREMENT_X 0     /* position x, m */
#define AMPC_MEASUREMENT_THETA 1 /* lean angle theta, rad */
#define AMPC_N_REFERENCE 1       /* reference[0]: position reference x_ref, m */
#define AMPC_N_SCHEDULING 1      /* scheduling[0]: rho, kg (MPC lean loop; else unused) */
#define AMPC_N_OUTPUT 1          /* output[0]: wheel torque, N*m, within the limit */

/* What the last ampc_step did (before the loop units: an MPC unit fills it). */
typedef struct {
  ampc_real theta_ref; /* lean reference the position loop made, rad */
  int qp_status;       /* AMPC_QP_*; AMPC_QP_NOT_SOLVED for loops without a QP */
  int qp_iterations;   /* active-set iterations of the QP (0 without one) */
  ampc_real slack;     /* largest output-constraint slack (0 without a QP) */
  int fallback;        /* 1: the QP failed and the fallback torque was applied */
  int rho_clamped;     /* 1: the scheduling rho was clamped to the model's grid */
  int steps;           /* samples since the last reset */
} ampc_diagnostics;

#if AMPC_OUTER_LOOP == AMPC_LOOP_PID || AMPC_INNER_LOOP == AMPC_LOOP_PID
#include "ampc_pid.h"
#endif
#if AMPC_OUTER_LOOP == AMPC_LOOP_LQG || AMPC_INNER_LOOP == AMPC_LOOP_LQG
#include "ampc_lqg_loop.h"
#endif
#if AMPC_INNER_LOOP == AMPC_LOOP_MPC
#include "ampc_mpc.h"
#endif

/* The controller's whole state (the caller allocates it; no other memory is used). */
typedef struct {
#if AMPC_OUTER_LOOP == AMPC_LOOP_PID
  ampc_pid_state outer;
#elif AMPC_OUTER_LOOP == AMPC_LOOP_LQG
  ampc_lqg_loop_state outer;
#else
#error "ampc_controller.h: unknown AMPC_OUTER_LOOP"
#endif
#if AMPC_INNER_LOOP == AMPC_LOOP_PID
  ampc_pid_state inner;
#elif AMPC_INNER_LOOP == AMPC_LOOP_LQG
  ampc_lqg_loop_state inner;
#elif AMPC_INNER_LOOP == AMPC_LOOP_MPC
  ampc_mpc_state inner;
#else
#error "ampc_controller.h: unknown AMPC_INNER_LOOP"
#endif
  ampc_diagnostics diagnostics;
} ampc_controller;

/* Prepares c for its first run (the same as ampc_reset). */
void ampc_init(ampc_controller* c);

/* Back to the initial state: estimates, integrators and filters at zero. */
void ampc_reset(ampc_controller* c);

/* One control sample: measurement[AMPC_N_MEASUREMENT], reference[AMPC_N_REFERENCE],
 * scheduling[AMPC_N_SCHEDULING] in, output[AMPC_N_OUTPUT] out. Returns 0, or 1 when an
 * input was not finite (the output is then what the loops computed from it). */
int ampc_step(ampc_controller* c, const ampc_real* measurement,
              const ampc_real* reference, const ampc_real* scheduling, ampc_real* output);

/* What the last ampc_step did. */
const ampc_diagnostics* ampc_get_diagnostics(const ampc_controller* c);

/* For a program that loads the library at run time: sizeof(ampc_controller), bytes. */
size_t ampc_controller_size(void);

/* sizeof(ampc_real), bytes: 8 for double, 4 for float. */
int ampc_real_size(void);

/* AMPC_CONTROLLER_KIND. */
int ampc_controller_kind(void);

/* The sample time the controller was designed for, s (AMPC_TS). */
double ampc_sample_time(void);

/* The torque bound the lean loop was designed with, N*m (AMPC_TORQUE_LIMIT). */
double ampc_torque_limit(void);

/* The toolkit's name of the exported controller (AMPC_CONTROLLER_NAME). */
const char* ampc_controller_name(void);

#endif /* AMPC_CONTROLLER_H */
