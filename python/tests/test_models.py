"""Plant parameters, the three fidelities simulated from Python, linearization and LPV
models."""

import numpy as np
import pytest

import ampc


def test_parameters_yaml_round_trip_and_errors():
    p = ampc.PlantParameters()
    assert p.num_links == 4 and p.rho == pytest.approx(0.2)
    p.payload = 0.1
    assert ampc.PlantParameters.from_yaml(p.to_yaml()) == p
    with pytest.raises(ValueError, match="base_mass"):
        ampc.PlantParameters.from_yaml("base_mass: -1\n", "plant.yaml")
    with pytest.raises(ValueError, match="plant.yaml"):
        ampc.PlantParameters.from_yaml("no_such_key: 1\n", "plant.yaml")


@pytest.mark.parametrize("plant", ["rigid", "pendulum"])
def test_upright_with_zero_torque_stays(plant):
    # The upright equilibrium (θ_cog = 0; for the rigid model θ₀ = −β, the arm locked at
    # its set points) stays put under zero torque.
    if plant == "rigid":
        initial = [np.rad2deg(ampc.linearize(plant).x_op[1]), 10.0, 10.0, 10.0]
    else:
        initial = [0.0] * 4  # the pendulum takes θ_cog of these angles: 0
    trace = ampc.simulate(plant, duration=1.0, initial_deg=initial)
    assert trace["t"].shape == (101,)
    assert set(["x", "theta0", "theta3", "x_dot", "theta_cog", "payload", "u"]) <= set(trace)
    np.testing.assert_allclose(trace["theta_cog"], 0.0, atol=1e-12)
    np.testing.assert_allclose(trace["x"], 0.0, atol=1e-12)


def test_full_plant_servos_hold_the_arm_at_its_set_points():
    # The rigid model's upright state (arm at its set points) is not the full model's
    # equilibrium (the servos deflect under gravity), but the arm's joints stay near their
    # set points while the base falls.
    trace = ampc.simulate("full", duration=0.3, initial_deg=[-10.0, 10.0, 10.0, 10.0])
    assert trace["t"].shape == (31,)
    for joint in ["theta1", "theta2"]:
        np.testing.assert_allclose(trace[joint], np.deg2rad(10.0), atol=np.deg2rad(3.0))


def test_open_loop_falls_and_stops():
    trace = ampc.simulate("rigid", duration=10.0, initial_deg=[5.0, 10.0, 10.0, 10.0], torque=0.0)
    assert abs(trace["theta_cog"][-1]) > np.deg2rad(60.0)
    assert trace["t"][-1] < 10.0


def test_torque_table_and_bad_input():
    trace = ampc.simulate("pendulum", duration=0.5, torque=[[0.0, 1.0], [0.2, -100.0]])
    assert trace["u"][0] == 1.0
    assert trace["u"][-1] == -15.0  # saturated at the torque limit
    with pytest.raises(ValueError, match="initial_deg"):
        ampc.simulate("full", initial_deg=[1.0, 2.0])
    with pytest.raises(ValueError):
        ampc.simulate("no_such_plant")


def test_simulator_step_loop():
    sim = ampc.PlantSimulator("rigid", initial_deg=[-2.0, 10.0, 10.0, 10.0], noise_seed=3)
    t, x, theta = sim.measure()
    assert t == 0.0
    sim.step(1.0)
    assert sim.time == pytest.approx(0.01)
    assert sim.sample()["q"].shape == (5,)


def test_linearization_and_lpv_grid():
    lin = ampc.linearize("pendulum", ts=0.01)
    c, d = lin.continuous, lin.discrete
    assert c.nx == 4 and c.nu == 1 and c.ny == 2 and d.ts == 0.01
    assert max(np.linalg.eigvals(c.A).real) > 0  # upright is unstable
    zoh = ampc.discretize_zoh(c, 0.01)
    np.testing.assert_allclose(zoh.A, d.A, atol=1e-12)
    grid = ampc.lpv_grid("pendulum", rho=[0.2, 0.3, 0.4])
    assert grid.discrete.grid == [0.2, 0.3, 0.4]
    mid = grid.discrete.at(0.25)
    a, b = grid.points[0].discrete.A, grid.points[1].discrete.A
    np.testing.assert_allclose(mid.A, 0.5 * (a + b), atol=1e-12)
    with pytest.raises(ValueError, match="0.5"):
        grid.discrete.at(0.5)
    np.testing.assert_allclose(grid.discrete.at(0.5, ampc.Extrapolation.clamp).A,
                               grid.points[2].discrete.A)


def test_state_space_sizes_are_checked():
    with pytest.raises(ValueError, match="B"):
        ampc.StateSpace(np.eye(2), np.ones((3, 1)), np.ones((1, 2)))
    k = ampc.lqr(np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]), np.eye(2),
                 np.eye(1))
    np.testing.assert_allclose(k.K, [[1.0, np.sqrt(3.0)]], atol=1e-9)  # double integrator


def test_lpv_file_round_trip(tmp_path):
    grid = ampc.lpv_grid("pendulum", rho=[0.2, 0.4])
    text = ampc.parse_lpv_file(
        "format: ampc-lpv-model\nversion: 2\nparameter: rho\ngrid: [0.2]\nts: 0.01\n"
        "points:\n  - rho: 0.2\n    discrete: {A: [[1]], B: [[1]], C: [[1]], D: [[0]]}\n")
    assert text.points[0].discrete.A.shape == (1, 1)
    assert grid.discrete.nx == 4
    with pytest.raises(ValueError, match="lpv.yaml"):
        ampc.read_lpv_file(str(tmp_path / "lpv.yaml"))
