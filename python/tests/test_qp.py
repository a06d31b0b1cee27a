"""The QP seam from Python: problems from numpy and scipy.sparse, every backend, the
results equal to the C++ command's (ampc qp-bench) on the same problem files."""

import json
import math

import numpy as np
import pytest
import scipy.sparse as sp

import ampc

PROBLEMS = ["HS21", "HS35", "HS118", "DUALC1"]


def test_solvers_lists_the_registry():
    ids = ampc.solvers()
    assert "active_set" in ids and "admm" in ids
    infos = {i["id"]: i for i in ampc.solver_info()}
    assert set(ids) == {k for k, v in infos.items() if v["available"]}
    assert set(ampc.solvers(available_only=False)) == set(infos)


def small_problem():
    # min ½(x0² + x1²) − x0 − x1  s.t.  x0 + x1 ≤ 1, 0 ≤ x ≤ 0.7: optimum x = (0.5, 0.5).
    P = np.eye(2)
    q = np.array([-1.0, -1.0])
    A = np.array([[1.0, 1.0], [1.0, 0.0], [0.0, 1.0]])
    l = np.array([-np.inf, 0.0, 0.0])
    u = np.array([1.0, 0.7, 0.7])
    return P, q, A, l, u


@pytest.mark.parametrize("solver", ampc.solvers())
@pytest.mark.parametrize("sparse", [False, True])
def test_small_qp_every_backend(solver, sparse):
    P, q, A, l, u = small_problem()
    if sparse:
        P, A = sp.csc_matrix(P), sp.csr_matrix(A)  # any scipy format is taken as CSC
    problem = ampc.QpProblem(P, q, A, l, u, r=1.0)
    assert problem.is_sparse == sparse
    s = ampc.QpSettings.high_accuracy()
    result = ampc.solve_qp(problem, solver, s)
    assert result.status == ampc.QpStatus.solved, result.message
    np.testing.assert_allclose(result.x, [0.5, 0.5], atol=1e-6)
    assert result.objective == pytest.approx(0.25 - 1.0 + 1.0, abs=1e-6)
    assert result.primal_residual < 1e-6 and result.dual_residual < 1e-6
    assert result.setup_time_s >= 0 and result.solve_time_s >= 0
    d = result.to_dict()
    assert d["status"] == "solved" and d["iterations"] == result.iterations


def test_solver_life_cycle_update_and_warm_start():
    P, q, A, l, u = small_problem()
    solver = ampc.make_solver("active_set")
    assert solver.id == "active_set"
    assert solver.setup(ampc.QpProblem(P, q, A, l, u)) == ampc.QpStatus.not_solved
    first = solver.solve()
    np.testing.assert_allclose(first.x, [0.5, 0.5], atol=1e-8)
    solver.update_vectors(np.array([-1.0, 0.0]), l, u)  # now x = (0.7, 0)
    solver.warm_start(first.x, first.y)
    second = solver.solve()
    assert second.status == ampc.QpStatus.solved
    np.testing.assert_allclose(second.x, [0.7, 0.0], atol=1e-8)
    # The first result is a copy: the solver's later solve did not change it.
    np.testing.assert_allclose(first.x, [0.5, 0.5], atol=1e-8)


def test_infeasible_is_a_status_not_an_exception():
    problem = ampc.QpProblem(np.eye(1), np.zeros(1), np.array([[1.0], [1.0]]),
                             np.array([1.0, -np.inf]), np.array([np.inf, 0.0]))
    result = ampc.solve_qp(problem, "admm")
    assert result.status == ampc.QpStatus.primal_infeasible


def test_bad_input_is_a_value_error_with_the_message():
    with pytest.raises(ValueError, match="unknown"):
        ampc.make_solver("no_such_backend")
    # Sizes are checked at construction (test_argument_checks.py); what only the whole
    # problem shows (l > u) is the backend's invalid_input.
    with pytest.raises(ValueError, match=r"P: shape \(2, 2\), expected \(3, 3\)"):
        ampc.QpProblem(np.eye(2), np.zeros(3))
    problem = ampc.QpProblem(np.eye(1), np.zeros(1), np.eye(1), np.ones(1), np.zeros(1))
    result = ampc.solve_qp(problem, "active_set")
    assert result.status == ampc.QpStatus.invalid_input
    s = ampc.QpSettings()
    s.eps_abs = -1.0
    with pytest.raises(ValueError, match="eps_abs"):
        s.validate()
    s = ampc.QpSettings()
    s.admm.rho = 0.0  # The backends' own settings, validated with the rest.
    with pytest.raises(ValueError, match=r"settings\.admm\.rho must be > 0"):
        s.validate()
    s = ampc.QpSettings()
    s.ipm.tau = 1.0
    with pytest.raises(ValueError, match=r"settings\.ipm\.tau"):
        s.validate()
    assert ampc.QpSettings.high_accuracy().active_set.proximal == 1e-10
    assert isinstance(s.admm, ampc.AdmmSettings) and isinstance(s.ipm, ampc.IpmSettings)
    assert isinstance(s.active_set, ampc.ActiveSetSettings)
    with pytest.raises(ValueError, match="HS21_missing"):
        ampc.read_qp_mat("HS21_missing.mat")


def test_ipm_engines_agree_and_riccati_needs_stages():
    P = sp.csc_matrix(np.array([[4.0, 1.0, 0.0], [1.0, 2.0, 0.0], [0.0, 0.0, 1.0]]))
    A = sp.csc_matrix(np.array([[1.0, 1.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]))
    problem = ampc.QpProblem(P, np.array([1.0, 1.0, -1.0]), A, np.array([1.0, 0.0, 0.0]),
                             np.array([1.0, 0.7, 0.7]))
    settings = ampc.QpSettings.high_accuracy()
    assert settings.ipm.engine == ampc.IpmEngine.auto
    results = []
    for engine in (ampc.IpmEngine.kkt, ampc.IpmEngine.normal, ampc.IpmEngine.dense):
        settings.ipm.engine = engine
        r = ampc.solve_qp(problem, "ipm", settings)
        assert r.status == ampc.QpStatus.solved, (engine, r.message)
        results.append(np.array(r.x))
    for x in results[1:]:
        assert np.max(np.abs(x - results[0])) < 1e-6
    settings.ipm.engine = ampc.IpmEngine.riccati
    r = ampc.solve_qp(problem, "ipm", settings)
    assert r.status == ampc.QpStatus.unsupported
    assert "riccati" in r.message


def test_ipm_modes_reach_the_same_optimum():
    """ipm's two modes (settings.ipm.mode) from Python: robust is the default, speed
    solves the same QP (a full P without equality rows: the dense engine) alike."""
    M = np.cos(1.0 + 0.7 * np.arange(6)[:, None] + 1.3 * np.arange(6)[None, :])
    P = sp.csc_matrix(M.T @ M + np.eye(6))
    A = sp.csc_matrix(np.vstack([np.eye(6), np.ones((1, 6))]))
    problem = ampc.QpProblem(P, np.linspace(-3.0, 2.0, 6), A, np.full(7, -0.5),
                             np.full(7, 0.4))
    settings = ampc.QpSettings.high_accuracy()
    assert settings.ipm.mode == ampc.IpmMode.robust
    objectives = []
    for mode in (ampc.IpmMode.robust, ampc.IpmMode.speed):
        settings.ipm.mode = mode
        r = ampc.solve_qp(problem, "ipm", settings)
        assert r.status == ampc.QpStatus.solved, (mode, r.message)
        objectives.append(r.objective)
    assert abs(objectives[0] - objectives[1]) < 1e-8 * (1.0 + abs(objectives[0]))


def test_qp_equals_the_cpp_result(ampc_cli, source_dir, tmp_path):
    """Every backend on Maros–Meszaros problems: the result from Python, with the problem
    rebuilt from numpy/scipy.sparse arrays, is the one `ampc qp-bench` reports."""
    suite = source_dir / "data" / "maros_meszaros"
    out = tmp_path / "bench.json"
    solvers = ampc.solvers()
    ampc_cli("qp-bench", "--suite", suite, "--problems", ",".join(PROBLEMS), "--solvers",
             ",".join(solvers), "--tol", "1e-6", "--time-limit", "10", "--quiet",
             "--out", out)
    cli = {(r["problem"], r["solver"]): r for r in json.loads(out.read_text())["results"]}
    settings = ampc.QpSettings()
    settings.eps_abs = 1e-6
    settings.time_limit_s = 10
    settings.warm_start = False
    for name in PROBLEMS:
        original = ampc.read_qp_mat(str(suite / f"{name}.mat"))
        assert original.is_sparse
        # Through scipy.sparse (COO, converted) and numpy vectors: the same data.
        P = sp.coo_matrix(original.P)
        A = sp.coo_matrix(original.A)
        problem = ampc.QpProblem(P, np.array(original.q), A, np.array(original.l),
                                 np.array(original.u), r=original.r, name=name)
        for solver in solvers:
            c = cli[(name, solver)]
            r = ampc.solve_qp(problem, solver, settings)
            assert r.status.name == c["backend_status"], (name, solver)
            assert r.iterations == c["iterations"], (name, solver)
            for key in ["objective", "primal_residual", "dual_residual", "duality_gap"]:
                mine, theirs = getattr(r, key), c[key]
                if theirs is None:
                    assert math.isnan(mine)
                else:
                    assert mine == pytest.approx(theirs, rel=1e-12, abs=1e-300), (name, solver, key)


def test_dense_and_sparse_agree(source_dir):
    original = ampc.read_qp_mat(str(source_dir / "data" / "maros_meszaros" / "HS118.mat"))
    dense = ampc.QpProblem(original.P.toarray(), original.q, original.A.toarray(),
                           original.l, original.u, r=original.r)
    assert not dense.is_sparse
    a = ampc.solve_qp(dense, "active_set", ampc.QpSettings.high_accuracy())
    b = ampc.solve_qp(original, "active_set", ampc.QpSettings.high_accuracy())
    assert a.status == b.status == ampc.QpStatus.solved
    assert a.objective == pytest.approx(b.objective, rel=1e-9)
    assert dense.residuals(b.x, b.y)["primal"] < 1e-6


def test_results_are_views_without_copies():
    P, q, A, l, u = small_problem()
    result = ampc.solve_qp(ampc.QpProblem(P, q, A, l, u))
    x = result.x
    assert not x.flags.owndata and not x.flags.writeable  # the C++ vector, read-only
    assert x.base is not None
    del result  # the view keeps the result alive
    np.testing.assert_allclose(x, [0.5, 0.5], atol=1e-6)


def test_import_and_solvers_need_no_numpy():
    # `python3 -c "import ampc; print(ampc.solvers())"` works with an interpreter that has
    # no numpy (arrays need it, the import and the registry do not).
    import subprocess
    import sys

    code = "import sys; sys.modules['numpy'] = None; import ampc; print(ampc.solvers())"
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True,
                         text=True).stdout
    assert "active_set" in out
