#pragma once

/// @file
/// The `ipopt` QP backend: the QP posed as an Ipopt nonlinear program with a constant
/// Hessian (P) and a constant Jacobian (A), solved by Ipopt's primal-dual interior
/// point method with MUMPS.

#include <memory>

#include "ampc/solvers/qp_solver.h"

namespace ampc {

/// Creates the `ipopt` backend (also reachable as MakeQpSolver("ipopt")).
///
/// The QP @f$\min \tfrac12 x^TPx + q^Tx + r@f$ s.t. @f$l \le Ax \le u@f$ is passed to
/// Ipopt with free variables and the rows of A as constraints g(x) = Ax (equalities
/// where l = u). Settings used: eps_abs (Ipopt's tol, constr_viol_tol, dual_inf_tol and
/// compl_inf_tol), max_iterations, time_limit_s (checked every iteration on the wall
/// clock, and as Ipopt's max_cpu_time), warm_start (Ipopt's warm_start_init_point from
/// the previous or given (x, y)), verbose (print_level 5, else silent). The multipliers
/// are returned with the seam's sign, Px + q + Aᵀy = 0.
std::unique_ptr<QpSolver> MakeIpoptSolver();

}  // namespace ampc
