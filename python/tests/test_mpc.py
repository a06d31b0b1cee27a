"""The MPC problem and controllers from Python: the step loop, offset-free tracking,
the plan, bad sizes."""

import sys
from pathlib import Path

import numpy as np
import pytest

import ampc

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tests" / "support"))
from two_mass import two_mass_lpv  # noqa: E402  (the shared fixture)


def controller(backend="active_set"):
    model = two_mass_lpv()
    s = ampc.AdaptiveMpcSettings.paper_table8()
    s.solver.backend = backend
    mpc = s.mpc
    mpc.u_min, mpc.u_max = np.array([-15.0]), np.array([15.0])
    s.mpc = mpc
    s.measurement_noise = np.array([[1e-4]])
    return model, ampc.AdaptiveMpcController(model, s)


@pytest.mark.parametrize("backend", ampc.solvers())
def test_adaptive_mpc_tracks_offset_free(backend):
    model, mpc = controller(backend)
    plant = ampc.discretize_zoh(model.at(0.3), 0.01)
    x = np.zeros(4)
    # Static gain 1/k = 0.05 m/N: y = 0.5 needs a force of 10 N, u = 9.5 N beside the
    # unmeasured 0.5 N; y = 1 would need u = 19.5 N, beyond |u| ≤ 15.
    for r, expected_y, expected_u in [(0.5, 0.5, 9.5), (1.0, 15.5 / 20.0, 15.0)]:
        for k in range(1500):
            y = plant.C @ x
            report = mpc.step(y, 0.3, np.array([[r]]))
            assert report.status in (ampc.QpStatus.solved, ampc.QpStatus.solved_inaccurate)
            assert abs(report.u[0]) <= 15.0 + 1e-6
            x = plant.A @ x + plant.B @ np.array([report.u[0], 0.5])  # with a disturbance
        assert (plant.C @ x)[0] == pytest.approx(expected_y, abs=2e-3)
        assert report.u[0] == pytest.approx(expected_u, abs=1e-2)
        assert mpc.state_estimate[-1] == pytest.approx(0.5, abs=1e-3)  # the disturbance
    assert mpc.state_estimate.shape == (5,)  # 4 plant states + 1 disturbance state


def test_report_is_a_view_and_sizes_are_checked():
    _, mpc = controller()
    report = mpc.step(np.zeros(1), 0.3, np.array([[1.0]]))
    assert report.u.shape == (1,) and report.iterations >= 0
    with pytest.raises(ValueError):
        mpc.step(np.zeros(3), 0.3, np.array([[1.0]]))
    with pytest.raises(ValueError, match="0.9"):
        mpc.step(np.zeros(1), 0.9, np.array([[1.0]]))  # ρ off the grid


def test_mpc_solver_on_one_problem():
    # A double integrator, one input bounded: the plan respects the bound.
    p = ampc.MpcProblem()
    p.nx, p.nu, p.ny = 2, 1, 1
    p.prediction_horizon, p.control_horizon = 20, 5
    p.output_weight = np.array([[1.0]])
    p.input_rate_weight = np.array([[0.1]])
    p.u_min, p.u_max = np.array([-0.5]), np.array([0.5])
    solver = ampc.MpcSolver(p)
    data = ampc.MpcStepData()
    ts = 0.1
    data.models = [ampc.MpcStageModel(np.array([[1.0, ts], [0.0, 1.0]]),
                                      np.array([[0.5 * ts * ts], [ts]]),
                                      np.array([[1.0, 0.0]]))]
    data.x0 = np.zeros(2)
    data.u_prev = np.zeros(1)
    data.y_ref = np.array([[1.0]])
    report = solver.solve(data)
    assert report.status == ampc.QpStatus.solved
    plan = solver.plan
    assert plan.u.shape == (1, 20)
    assert np.all(np.abs(plan.u) <= 0.5 + 1e-9)
    assert report.u[0] == pytest.approx(0.5)
    qp = solver.qp
    assert qp.n > 0
