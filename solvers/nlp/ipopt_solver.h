#pragma once

/// @file
/// The `ipopt` QP backend: the QP posed as an Ipopt nonlinear program with a constant
/// Hessian (P) and a constant Jacobian (A), solved by Ipopt's primal-dual interior
/// point method with MUMPS.

#include <memory>

#include "ampc/solvers/qp/qp_solver.h"

namespace ampc {

/// Creates the `ipopt` backend (also reachable as MakeQpSolver("ipopt")).
///
/// The QP @f$\min \tfrac12 x^TPx + q^Tx + r@f$ s.t. @f$l \le Ax \le u@f$ is passed to
/// Ipopt with free variables and the rows of A as constraints g(x) = Ax (equalities
/// where l = u), exact Hessian P and no bound relaxation. Ipopt runs Mehrotra's
/// predictor-corrector first (up to 75 iterations); when that stops without a solution
/// (it has no infeasibility detection), Ipopt's monotone method with restoration phase
/// runs on with the iterations and time left. Settings used: eps_abs (Ipopt's tol,
/// constr_viol_tol and dual_inf_tol; compl_inf_tol = eps_abs / 100 so that the duality
/// gap meets eps_abs), max_iterations, time_limit_s (checked at every iteration on the
/// wall clock, so the first factorization may overrun it; also Ipopt's max_cpu_time),
/// warm_start (Ipopt's warm_start_init_point from the previous or given (x, y)),
/// verbose (print_level 5, else silent, no banner). The multipliers are returned with
/// the seam's sign, Px + q + Aᵀy = 0. Ipopt 3.11 has no max_wall_time option.
std::unique_ptr<QpSolver> MakeIpoptSolver();

}  // namespace ampc
