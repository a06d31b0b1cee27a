#!/usr/bin/python3
"""Compare the QP backends on one problem: a benchmark file from data/ (default the
Maros–Meszaros HS118), or, with --random N, a random strictly convex QP built in numpy
and scipy.sparse. Prints status, objective, residuals, iterations and times per backend.

    PYTHONPATH=build/release/python /usr/bin/python3 examples/python/compare_qp_backends.py
    ... compare_qp_backends.py data/maros_meszaros/DUALC1.mat
    ... compare_qp_backends.py --random 200
"""

import argparse
import pathlib

import numpy as np
import scipy.sparse as sp

import ampc

ROOT = pathlib.Path(__file__).resolve().parents[2]


def random_qp(n, seed=1):
    rng = np.random.default_rng(seed)
    M = sp.random(n, n, density=0.05, random_state=rng)
    P = (M @ M.T + sp.identity(n)).tocsc()  # symmetric positive definite
    q = rng.standard_normal(n)
    A = sp.vstack([sp.random(n // 2, n, density=0.1, random_state=rng), sp.identity(n)])
    l = np.concatenate([-np.ones(n // 2), -0.5 * np.ones(n)])
    u = np.concatenate([np.ones(n // 2), 0.5 * np.ones(n)])
    return ampc.QpProblem(P, q, A.tocsc(), l, u, name=f"random{n}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("problem", nargs="?",
                        default=str(ROOT / "data" / "maros_meszaros" / "HS118.mat"))
    parser.add_argument("--random", type=int, metavar="N", help="a random QP of N variables")
    parser.add_argument("--tol", type=float, default=1e-6)
    args = parser.parse_args()

    problem = random_qp(args.random) if args.random else ampc.read_qp_mat(args.problem)
    settings = ampc.QpSettings()
    settings.eps_abs = args.tol
    print(f"{problem.name or 'problem'}: n = {problem.n}, m = {problem.m}, "
          f"{'sparse' if problem.is_sparse else 'dense'}")
    print(f"{'backend':<12}{'status':<18}{'objective':>16}{'primal':>10}{'dual':>10}"
          f"{'iter':>7}{'setup ms':>10}{'solve ms':>10}")
    objectives = {}
    for solver in ampc.solvers():
        r = ampc.solve_qp(problem, solver, settings)
        objectives[solver] = r.objective
        print(f"{solver:<12}{r.status.name:<18}{r.objective:>16.8g}{r.primal_residual:>10.1e}"
              f"{r.dual_residual:>10.1e}{r.iterations:>7}{1e3 * r.setup_time_s:>10.3f}"
              f"{1e3 * r.solve_time_s:>10.3f}")
        if r.status != ampc.QpStatus.solved:
            raise SystemExit(f"{solver}: {r.status} {r.message}")
    spread = max(objectives.values()) - min(objectives.values())
    print(f"objectives agree to {spread:.1e}")
    if spread > 1e-4 * max(1.0, abs(min(objectives.values()))):
        raise SystemExit("the backends disagree")


if __name__ == "__main__":
    main()
