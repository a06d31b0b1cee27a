/* ampc_real.h: the number type of every exported runtime unit.
 *
 * ampc_config.h (written by `ampc export`) sets AMPC_REAL to the exported precision
 * unless the build already defines it (-DAMPC_REAL=float), and carries the sizes and
 * kinds of the controller as macros. */
#ifndef AMPC_REAL_H
#define AMPC_REAL_H

#include "ampc_config.h"

#ifndef AMPC_REAL
#define AMPC_REAL double
#endif

/* double or float, by the one macro AMPC_REAL. */
typedef AMPC_REAL ampc_real;

/* A constant of the generated data in the chosen precision. */
#define AMPC_R(x) ((ampc_real)(x))

/* sat(v) to [lo, hi] as std::clamp does it (a NaN passes through). */
#define AMPC_CLAMP(v, lo, hi) ((v) < (lo) ? (lo) : ((hi) < (v) ? (hi) : (v)))

#endif /* AMPC_REAL_H */
