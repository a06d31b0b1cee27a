"""Array arguments checked where they enter (type, shape, finiteness; TypeError or
ValueError naming the argument), non-finite measurements refused without touching the
controller's state, and thread counts outside 1..256 refused before any work."""

import sys
import time
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp

import ampc

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tests" / "support"))
from two_mass import two_mass_lpv  # noqa: E402  (the shared fixture)


def raises(kind, name):
    """pytest.raises for `kind` whose message begins with the argument's name."""
    return pytest.raises(kind, match=rf"^{name}: ")


# --- QpProblem -----------------------------------------------------------------------

Q = np.zeros(2)


@pytest.mark.parametrize("P, kind", [
    (None, TypeError),
    (np.eye(3), ValueError),                                      # wrong shape
    (np.ones((2, 2, 2)), ValueError),                             # 3-D
    (np.array([[1, None], [None, 1]], dtype=object), TypeError),  # object array
    (np.eye(2) * (1 + 1j), TypeError),                            # complex: not cast to real
    (np.array([["a", "b"], ["c", "d"]]), TypeError),              # strings
    ("P", TypeError),
    (np.array([[1.0, np.nan], [np.nan, 1.0]]), ValueError),
    (np.array([[np.inf, 0.0], [0.0, 1.0]]), ValueError),
    (sp.csc_matrix(np.eye(3)), ValueError),                       # sparse, wrong shape
    (sp.csc_matrix(np.eye(2) * 1j), TypeError),                   # sparse complex
    (sp.csc_matrix(np.array([[np.nan, 0.0], [0.0, 1.0]])), ValueError),
])
def test_qp_problem_refuses_a_bad_P_naming_it(P, kind):
    with raises(kind, "P"):
        ampc.QpProblem(P, Q)


def test_qp_problem_checks_every_other_argument():
    with raises(TypeError, "q"):
        ampc.QpProblem(np.eye(2), None)
    with raises(ValueError, "q"):
        ampc.QpProblem(np.eye(2), np.array([0.0, np.nan]))
    with raises(ValueError, "A"):
        ampc.QpProblem(np.eye(2), Q, np.ones((1, 3)))
    with raises(ValueError, "l"):
        ampc.QpProblem(np.eye(2), Q, np.ones((1, 2)), np.zeros(2), np.ones(1))
    with raises(ValueError, "u"):
        ampc.QpProblem(np.eye(2), Q, np.ones((1, 2)), np.zeros(1), np.array([np.nan]))
    with raises(ValueError, "r"):
        ampc.QpProblem(np.eye(2), Q, r=float("nan"))
    # ±inf is a bound, not an error; lists are arrays.
    p = ampc.QpProblem([[2.0, 0.0], [0.0, 2.0]], [1.0, 1.0], [[1.0, 1.0]], [-np.inf], [np.inf])
    assert ampc.solve_qp(p).status == ampc.QpStatus.solved
    with raises(TypeError, "P"):
        p.P = np.eye(2) * 1j
    with raises(ValueError, "l"):
        p.l = np.array([np.nan])
    with raises(ValueError, "x"):
        p.objective(np.zeros(3))


def test_a_huge_declared_sparse_shape_is_refused_at_once():
    start = time.monotonic()
    with raises(ValueError, "P"):
        ampc.QpProblem(sp.csc_matrix((10**9, 10**9)), np.zeros(3))
    with raises(ValueError, "A"):
        ampc.QpProblem(np.eye(3), np.zeros(3), sp.csc_matrix((10**9, 4)))
    assert time.monotonic() - start < 2.0


def test_solver_updates_are_checked():
    s = ampc.make_solver("active_set")
    s.setup(ampc.QpProblem(np.eye(2), Q, np.ones((1, 2)), np.zeros(1), np.ones(1)))
    with raises(ValueError, "q"):
        s.update_vectors(np.array([np.nan, 0.0]), np.zeros(1), np.ones(1))
    with raises(TypeError, "P"):
        s.update_matrices(P=np.array([["a", "b"], ["c", "d"]]))
    with raises(ValueError, "x"):
        s.warm_start(np.array([np.inf, 0.0]), np.zeros(1))


# --- Other constructors and functions taking arrays -----------------------------------

def test_linear_systems_and_mpc_arguments():
    with raises(ValueError, "A"):
        ampc.StateSpace(np.ones((2, 3)), np.ones((2, 1)), np.ones((1, 2)))
    with raises(ValueError, "B"):
        ampc.StateSpace(np.eye(2), np.ones((3, 1)), np.ones((1, 2)))
    with raises(TypeError, "C"):
        ampc.StateSpace(np.eye(2), np.ones((2, 1)), None)
    with raises(ValueError, "D"):
        ampc.StateSpace(np.eye(2), np.ones((2, 1)), np.ones((1, 2)), np.ones((2, 2)))
    with raises(ValueError, "Q"):
        ampc.lqr(np.eye(2), np.ones((2, 1)), np.eye(3), np.eye(1))
    with raises(TypeError, "R"):
        ampc.lqr(np.eye(2), np.ones((2, 1)), np.eye(2), np.eye(1) * 1j)
    model = ampc.StateSpace(np.eye(2), np.ones((2, 1)), np.ones((1, 2)))
    with raises(ValueError, "x_op"):
        ampc.LpvPoint(0.3, model, x_op=np.zeros(3))
    with raises(ValueError, "rho"):
        ampc.LpvPoint(float("nan"), model)
    with raises(ValueError, "Bu"):
        ampc.MpcStageModel(np.eye(2), np.ones((3, 1)), np.ones((1, 2)))
    with raises(TypeError, "A"):
        model.A = np.eye(2) * 1j
    with raises(ValueError, "B"):
        model.B = np.full((2, 1), np.nan)
    np.testing.assert_array_equal(model.A, np.eye(2))  # unchanged by the refusals
    problem = ampc.MpcProblem()
    with raises(TypeError, "u_min"):
        problem.u_min = np.array([1j])
    with raises(ValueError, "output_weight"):
        problem.output_weight = np.array([[np.nan]])
    problem.u_max = np.array([np.inf])  # a bound may be infinite
    data = ampc.MpcStepData()
    data.x0 = np.array([np.nan])  # non-finite data: the solver's status, not an error
    with raises(TypeError, "x0"):
        data.x0 = None


def test_plants_simulation_and_identification_arguments():
    with raises(TypeError, "x"):
        ampc.plant_derivative("cart_pole", np.zeros(4) * 1j, np.zeros(1))
    with raises(ValueError, "u"):
        ampc.plant_derivative("cart_pole", np.zeros(4), np.array([np.nan]))
    with raises(ValueError, "x"):
        ampc.plant_linearization("cart_pole", x=np.zeros((4, 4)))
    with raises(TypeError, "u"):
        ampc.simulate_plant("cart_pole", np.zeros(4), np.array([["a"]]), 0.01, 0.001)
    with raises(ValueError, "torque"):
        ampc.simulate("rigid", duration=0.1, torque=float("nan"))
    with raises(TypeError, "payload"):
        ampc.simulate("rigid", duration=0.1, payload=None)
    with raises(ValueError, "initial_deg"):
        ampc.simulate("rigid", duration=0.1, initial_deg=[float("inf")] * 3)
    with raises(ValueError, "torque"):
        ampc.PlantSimulator("rigid").step(float("nan"))
    t = 0.01 * np.arange(100)
    u = np.ones((100, 1))
    y = np.zeros((100, 1))
    y[50, 0] = np.nan
    with raises(ValueError, "y"):
        ampc.identify_lpv(t, u, y, np.full(100, 0.3))
    with raises(TypeError, "u"):
        ampc.identify_lpv(t, u.astype(complex), np.zeros((100, 1)), np.full(100, 0.3))


# --- Non-finite measurements -----------------------------------------------------------

def adaptive_mpc():
    s = ampc.AdaptiveMpcSettings.paper_table8()
    mpc = s.mpc
    mpc.u_min, mpc.u_max = np.array([-15.0]), np.array([15.0])
    s.mpc = mpc
    s.measurement_noise = np.array([[1e-4]])
    return ampc.AdaptiveMpcController(two_mass_lpv(), s)


@pytest.mark.parametrize("y, rho, reference, name", [
    (np.array([np.nan]), 0.3, np.array([[1.0]]), "y"),
    (np.array([np.inf]), 0.3, np.array([[1.0]]), "y"),
    (np.zeros(1), float("nan"), np.array([[1.0]]), "rho"),
    (np.zeros(1), 0.3, np.array([[np.inf]]), "reference"),
])
def test_a_non_finite_measurement_is_refused_and_leaves_the_controller_as_it_was(
        y, rho, reference, name):
    fresh, tested = adaptive_mpc(), adaptive_mpc()
    good = (np.array([0.1]), 0.3, np.array([[1.0]]))
    for c in (fresh, tested):  # both in the same state: one good sample behind them
        c.step(*good)
    with raises(ValueError, name):
        tested.step(y, rho, reference)
    expected = np.array(fresh.step(*good).u)
    assert np.all(np.isfinite(tested.state_estimate))
    np.testing.assert_array_equal(tested.step(*good).u, expected)
    np.testing.assert_array_equal(tested.state_estimate, fresh.state_estimate)


@pytest.mark.parametrize("name", ["t", "x_ref", "x", "theta", "rho"])
def test_a_cascade_refuses_a_non_finite_measurement(name):
    plant = ampc.PlantParameters()
    fresh = ampc.ControllerSettings("pid_pid").build(plant, ts=0.01)
    tested = ampc.ControllerSettings("pid_pid").build(plant, ts=0.01)
    good = dict(t=0.0, x_ref=0.1, x=0.0, theta=0.01, rho=plant.rho)
    with raises(ValueError, name):
        tested.step(**{**good, name: float("nan")})
    with raises(ValueError, name):
        tested.torque(**{**good, name: float("inf")})
    assert tested.torque(**good) == fresh.torque(**good)


# --- Thread counts ---------------------------------------------------------------------

BAD_THREADS = [0, -5, 257, 200000, 2**40]


@pytest.mark.parametrize("threads", BAD_THREADS)
def test_thread_counts_outside_1_to_256_are_refused_before_any_work(threads, tmp_path):
    config = ampc.StudyConfig()
    calls = [
        lambda: ampc.run_study(config, threads=threads),
        lambda: ampc.run_study({"plant": {"model": "cart_pole"}}, threads=threads),
        lambda: ampc.write_study(config, tmp_path / "study", threads=threads),
        lambda: ampc.tuning_cost(config, ampc.ControllerSettings("pid_pid"), threads=threads),
        lambda: ampc.autotune(config, "pid_pid", tmp_path / "log.csv", threads=threads),
        lambda: ampc.autotune({}, "pid", tmp_path / "log.csv", threads=threads),
        lambda: ampc.run_sweep("grid: {}", tmp_path, threads=threads),
        lambda: ampc.run_sweep({}, tmp_path, threads=threads),
    ]
    for call in calls:
        with pytest.raises(ValueError, match=rf"^threads: is {threads}: must be in 1\.\.256"):
            call()
    assert list(tmp_path.iterdir()) == []  # nothing written
