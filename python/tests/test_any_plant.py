"""Any plant from Python: the plant table against an independent integrator (scipy's
solve_ivp), a plant and a controller written in Python run through run_study,
autotune and sweep, and bad Python definitions giving clear errors, never a crash."""

import subprocess
import sys
import textwrap

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg

import ampc


# --- The built-in plants against scipy -------------------------------------------------

def builtin_plants():
    """(name, fidelity) of every built-in row and fidelity."""
    rows = []
    for name in ampc.plants():
        info = ampc.plant_info(name)
        if not info["python"]:
            rows += [(name, f) for f in info["fidelities"] or [""]]
    return rows


@pytest.mark.parametrize("name, fidelity", builtin_plants())
def test_simulate_plant_matches_solve_ivp(name, fidelity):
    """5 s near the equilibrium, a small held input pattern: the toolkit's RK4
    (simulate_plant) against DOP853 at rtol 1e-11 on plant_derivative, sample by sample.
    The perturbation is scaled down by the fastest unstable mode, so that the run stays
    near the equilibrium, and the RK4 step by the fastest mode (the robot's flexible
    links are stiff); the error is relative to the excursion from the equilibrium."""
    info = ampc.plant_info(name, fidelity)
    x_eq, u_eq = (np.asarray(v) for v in info["equilibrium"])
    eig = np.linalg.eigvals(ampc.plant_linearization(name, fidelity=fidelity)["A"])
    growth = max(0.0, eig.real.max())
    eps = 1e-3 * min(1.0, np.exp(-5.0 * growth))
    ts, n = 0.01, 500
    dt = min(1e-3, 0.05 / max(np.abs(eig).max(), 1e-9))
    rng = np.random.default_rng(3)
    x0 = x_eq + eps * np.maximum(1.0, np.abs(x_eq)) * rng.uniform(-1, 1, x_eq.size)
    k = np.arange(n)[:, None]
    phase = np.arange(u_eq.size)[None, :]
    u = u_eq + eps * np.maximum(1.0, np.abs(u_eq)) * np.sin(0.05 * k + phase)

    xs = ampc.simulate_plant(name, x0, u, ts, dt, fidelity=fidelity)
    assert xs.shape == (n + 1, x_eq.size)

    # Each sample integrated by scipy from scipy's own previous state (the global error)
    # and from the toolkit's (the error of one sample). On a strongly unstable row
    # (e^(5 s * growth) > 1e9: the robot upright) the global difference is rounding
    # amplified by the unstable mode, not the integrator's: the per-sample check holds.
    def sample(j, x):
        sol = scipy.integrate.solve_ivp(
            lambda t, xx: ampc.plant_derivative(name, xx, u[j], fidelity=fidelity),
            (0.0, ts), x, method="DOP853", rtol=1e-11, atol=1e-12)
        assert sol.success
        return sol.y[:, -1]

    ref = [x0]
    for j in range(n):
        ref.append(sample(j, ref[-1]))
    ref = np.array(ref)
    excursion = np.abs(ref - x_eq).max()
    assert excursion > 0
    local = max(np.abs(xs[j + 1] - sample(j, xs[j])).max() for j in range(n)) / excursion
    assert local <= 1e-6, f"{name} {fidelity}: one sample: relative error {local:.2e}"
    if 5.0 * growth <= np.log(1e9):
        error = np.abs(xs - ref).max() / excursion
        assert error <= 1e-6, f"{name} {fidelity}: relative error {error:.2e}"


def test_plant_table_from_python():
    names = ampc.plants()
    assert {"cart_pole", "planar_quadrotor", "quadruple_tank"} <= set(names)
    info = ampc.plant_info("cart_pole")
    assert info["exact_jacobians"] and info["state_names"] and info["input_names"]
    assert set(info["defaults"]) == {p["name"] for p in info["parameters"]}
    x, u = info["equilibrium"]
    assert np.abs(ampc.plant_derivative("cart_pole", x, u)).max() < 1e-9
    with pytest.raises(ValueError, match="unknown plant 'no_such'"):
        ampc.plant_info("no_such")
    with pytest.raises(ValueError, match="x: 3 entries, plant 'cart_pole' has 4 states"):
        ampc.plant_derivative("cart_pole", np.zeros(3), u)


# --- A Python plant and a Python controller --------------------------------------------

class PendulumCart:
    """A damped point-mass pendulum on a cart (theta = 0 upright)."""
    parameters = {"M": 1.0, "m": 0.2, "l": 0.5, "g": 9.81, "b": 0.1, "c": 0.01}
    state_names = ["x", "theta", "v", "omega"]
    input_names = ["F"]
    output_names = ["x", "theta", "v", "omega"]
    input_limits = [(-30.0, 30.0)]
    units = {"x": "m", "theta": "rad", "v": "m/s", "omega": "rad/s", "F": "N"}

    def dynamics(self, x, u, p):
        _, th, v, w = x
        s, c = np.sin(th), np.cos(th)
        a = (u[0] - p["b"] * v + p["m"] * p["l"] * s * w * w - p["m"] * p["g"] * s * c
             + p["c"] * w * c / p["l"]) / (p["M"] + p["m"] * s * s)
        alpha = (p["g"] * s - c * a) / p["l"] - p["c"] * w / (p["m"] * p["l"] ** 2)
        return np.array([v, w, a, alpha])

    def failure(self, x, p):
        return "|theta| > 1 rad" if abs(x[1]) > 1.0 else None


class Lqr:
    """State feedback u = u_eq - K (y - r) from the plant's linearization (all states
    measured), K by the continuous Riccati equation with Q = diag(q, q_theta, 1, 1)."""

    def __init__(self, plant_name, settings):
        ctx = settings["context"]
        lin = ampc.plant_linearization(plant_name, p=ctx["parameters"])
        q = np.diag([settings["q"], settings["q_theta"], 1.0, 1.0])
        r = np.array([[settings["r"]]])
        p = scipy.linalg.solve_continuous_are(lin["A"], lin["B"], q, r)
        self.k = np.linalg.solve(r, lin["B"].T @ p)
        self.u_eq = ctx["u_eq"]

    def reset(self):
        pass

    def step(self, t, y, r, scheduling):
        return self.u_eq - self.k @ (y - r)


class Passive:
    def __init__(self, plant_name, settings):
        self.nu = len(ampc.plant_info(plant_name)["input_names"])

    def reset(self):
        pass

    def step(self, t, y, r, scheduling):
        return np.zeros(self.nu)


LQR_SETTINGS = {"q": (10.0, 0.1, 1000.0, "log"), "q_theta": (10.0, 0.1, 1000.0, "log"),
                "r": (0.1, 0.001, 10.0, "log")}


def study(controllers, **scenario):
    s = {"duration": 6.0, "ts": 0.01, "references": {"x": [[0.0, 0.0], [1.0, 0.5]]},
         "initial": {"theta": 0.05}}
    s.update(scenario)
    return {"plant": {"model": "pendulum_cart", "m": 0.25}, "controllers": controllers,
            "scenario": s}


@pytest.fixture(scope="module")
def python_rows():
    ampc.register_plant("pendulum_cart", PendulumCart())
    ampc.register_controller("py_lqr", Lqr, settings=LQR_SETTINGS, label="LQR (Python)")
    ampc.register_controller("py_passive", Passive)
    return "pendulum_cart"


def test_python_plant_row(python_rows):
    assert "pendulum_cart" in ampc.plants()
    info = ampc.plant_info("pendulum_cart")
    assert info["python"] and not info["exact_jacobians"]
    assert info["defaults"]["m"] == 0.2 and info["input_limits"] == [(-30.0, 30.0)]
    assert [s["unit"] for s in info["states"]] == ["m", "rad", "m/s", "rad/s"]
    x, u = info["equilibrium"]  # no equilibrium(): the origin, checked
    assert not x.any() and not u.any()
    # The finite-difference Jacobian against the analytic one at the upright position.
    lin = ampc.plant_linearization("pendulum_cart")
    M, m, l, g, b, c = (PendulumCart.parameters[k] for k in ("M", "m", "l", "g", "b", "c"))
    a_exact = np.array([
        [0, 0, 1, 0], [0, 0, 0, 1],
        [0, -m * g / M, -b / M, c / (l * M)],
        [0, g / l + m * g / (M * l), b / (M * l), -c / (l * l * M) - c / (m * l * l)]])
    b_exact = np.array([[0], [0], [1 / M], [-1 / (M * l)]])
    assert np.allclose(lin["A"], a_exact, rtol=1e-7, atol=1e-8)
    assert np.allclose(lin["B"], b_exact, rtol=1e-7, atol=1e-8)
    assert ampc.controller_info("py_lqr")["label"] == "LQR (Python)"
    assert [p["name"] for p in ampc.parameter_space("py_lqr")] == ["q", "q_theta", "r"]


def test_python_plant_and_controller_run_study(python_rows):
    out = ampc.run_study(study(["py_lqr", "py_passive"]), traces=True)
    assert out["plant"] == "pendulum_cart"
    lqr = out["metrics"]["py_lqr"][0]
    assert not lqr["failed"] and not lqr["diverged"] and lqr["error"] == ""
    assert lqr["samples"] == 600
    trace = out["traces"]["py_lqr"][0]
    assert trace["x"].shape == (600, 4) and trace["u"].shape == (600, 1)
    assert abs(trace["y"][-1, 0] - 0.5) < 0.02 and abs(trace["y"][-1, 1]) < 0.01
    assert np.abs(trace["u"]).max() <= 30.0
    # Without feedback the pendulum falls: the row's failure predicate ends the run.
    passive = out["metrics"]["py_passive"][0]
    assert passive["failed"] and passive["failure"] == "|theta| > 1 rad"
    assert passive["failed_at"] < 3.0


def test_python_rows_on_threads_give_the_same_metrics(python_rows):
    config = study(["py_lqr", "py_passive"], noise={"theta": 1e-3})
    config["seeds"] = [1, 2, 3]
    one = ampc.run_study(config, threads=1)["metrics"]
    two = ampc.run_study(config, threads=2)["metrics"]
    strip = lambda m: {c: [{k: v for k, v in r.items() if k != "wall_time_s"} for r in runs]
                       for c, runs in m.items()}
    assert strip(one) == strip(two)
    assert one["py_lqr"][0]["iae_total"] != one["py_lqr"][1]["iae_total"]


def test_python_controller_settings_reach_the_factory(python_rows):
    config = study(["py_lqr"])
    config["py_lqr"] = {"q": 100.0}
    stiff = ampc.run_study(config)["metrics"]["py_lqr"][0]
    soft = ampc.run_study(study(["py_lqr"]))["metrics"]["py_lqr"][0]
    assert stiff["iae"]["x"] < soft["iae"]["x"]


def test_autotune_on_a_python_plant_and_controller(python_rows, tmp_path):
    """autotune searches the Python controller's declared space on the Python plant: the
    tuned cost is no worse than the hand-tuned start, every candidate logged."""
    config = study(["py_lqr"], duration=4.0)
    config["py_lqr"] = {"q": 1.0, "q_theta": 1.0, "r": 1.0}
    config["tuning"] = {"budget_per_parameter": 5, "restarts": 1, "seeds": [1],
                        "evaluation_seeds": [2]}
    log = tmp_path / "log.csv"
    r = ampc.autotune(config, "py_lqr", str(log))
    assert r["parameters"] == ["q", "q_theta", "r"]
    assert r["evaluations"] >= 3 and r["tuned_cost"] <= r["hand_cost"]
    assert r["tuned"]["q"] != 1.0 or r["tuned"]["r"] != 1.0
    assert len(log.read_text().splitlines()) > r["evaluations"] // 2
    assert "py_lqr" in r["yaml"]


def test_sweep_on_a_python_plant_and_controller(python_rows):
    """run_sweep runs a grid over the Python controller's setting and a parameter of the
    Python plant: one row per cell in grid order, the same rows on 1 and 2 threads, the
    stiffer gain tracking better."""
    config = study(["py_lqr"], duration=4.0)
    config["grid"] = {"py_lqr.q": [1.0, 100.0], "plant.m": [0.2, 0.3]}
    sweep = ampc.run_sweep(config, threads=2)
    rows = ampc.sweep_table(sweep)
    assert [(float(x["py_lqr.q"]), float(x["plant.m"])) for x in rows] == [
        (1.0, 0.2), (1.0, 0.3), (100.0, 0.2), (100.0, 0.3)]
    assert all(x["failed"] == "false" and x["error"] == "" for x in rows)
    assert float(rows[2]["iae.x"]) < float(rows[0]["iae.x"])
    strip = lambda rs: [{k: v for k, v in r.items() if "time" not in k} for r in rs]
    assert strip(ampc.sweep_table(ampc.run_sweep(config, threads=1))) == strip(rows)


def test_reregistering_replaces_and_builtin_names_are_refused(python_rows):
    class Heavier(PendulumCart):
        parameters = dict(PendulumCart.parameters, M=2.0)
    ampc.register_plant("pendulum_cart2", PendulumCart())
    ampc.register_plant("pendulum_cart2", Heavier())
    assert ampc.plant_info("pendulum_cart2")["defaults"]["M"] == 2.0
    assert ampc.plants().count("pendulum_cart2") == 1
    ampc.register_controller("py_twice", Passive, label="first")
    ampc.register_controller("py_twice", Passive, settings={"k": 2.0}, label="second")
    assert ampc.controllers().count("py_twice") == 1
    assert ampc.controller_info("py_twice")["label"] == "second"
    assert [s["key"] for s in ampc.controller_info("py_twice")["settings"]] == ["k"]
    with pytest.raises(ValueError, match="'cart_pole' is a plant of the toolkit"):
        ampc.register_plant("cart_pole", PendulumCart())
    with pytest.raises(ValueError, match="'pid_pid' is a controller of the toolkit"):
        ampc.register_controller("pid_pid", Lqr)


# --- Bad Python definitions -------------------------------------------------------------

def plant_with(**members):
    return type("Bad", (PendulumCart,), members)()


@pytest.mark.parametrize("members, error, message", [
    ({"dynamics": lambda self, x, u, p: np.zeros(3)}, ValueError,
     r"plant 'bad': dynamics\(x, u, p\) returned shape \(3,\), expected \(4,\)"),
    ({"dynamics": lambda self, x, u, p: np.zeros((4, 1))}, ValueError,
     r"plant 'bad': dynamics\(x, u, p\) returned shape \(4, 1\), expected \(4,\)"),
    ({"dynamics": lambda self, x, u, p: np.full(4, np.nan)}, ValueError,
     r"plant 'bad': dynamics\(x, u, p\) returned a non-finite value \(nan at index 0\)"),
    ({"dynamics": lambda self, x, u, p: None}, ValueError,
     r"plant 'bad': dynamics\(x, u, p\) returned None"),
    ({"dynamics": lambda self, x, u, p: "fast"}, ValueError,
     r"plant 'bad': dynamics\(x, u, p\) returned 'fast', not an array of numbers"),
    ({"dynamics": lambda self, x, u, p: 1 / 0}, RuntimeError,
     r"plant 'bad': dynamics\(x, u, p\) raised ZeroDivisionError: division by zero"),
    ({"dynamics": lambda self, x, u, p: p["missing"]}, RuntimeError,
     r"plant 'bad': dynamics\(x, u, p\) raised KeyError: 'missing'"),
    ({"dynamics": None}, ValueError, r"plant 'bad': missing method dynamics\(x, u, p\)"),
    ({"state_names": "x"}, ValueError, r"plant 'bad': state_names must be a list"),
    ({"output_names": ["x", "energy"]}, ValueError,
     r"plant 'bad': output 'energy' is not a state and there is no outputs\(x, p\)"),
    ({"input_limits": [(1.0, -1.0)]}, ValueError, r"input_limits of 'F' must have low < high"),
    ({"parameters": {"M": "heavy"}}, ValueError, r"parameter 'M' = 'heavy', not a number"),
    ({"equilibrium": lambda self, p: (np.zeros(4), np.zeros(2))}, ValueError,
     r"plant 'bad': equilibrium\(p\) returned u of shape \(2,\), expected \(1,\)"),
    ({"dynamics": lambda self, x, u, p: np.ones(4)}, ValueError,
     r"plant 'bad': no equilibrium\(p\) method and x = 0, u = 0 is no equilibrium"),
])
def test_bad_plant_definitions_are_refused_at_registration(members, error, message):
    with pytest.raises(error, match=message):
        ampc.register_plant("bad", plant_with(**members))
    assert "bad" not in ampc.plants()


def test_missing_attribute():
    class NoStates:
        parameters = {}
        input_names = ["u"]
        output_names = ["x"]

        def dynamics(self, x, u, p):
            return -x
    with pytest.raises(ValueError, match="plant 'nostates': missing attribute 'state_names'"):
        ampc.register_plant("nostates", NoStates())


def test_errors_during_a_run_name_the_plant_and_the_call(python_rows):
    class Fragile(PendulumCart):
        def dynamics(self, x, u, p):
            if abs(x[1]) > 0.04:
                raise ArithmeticError("too far")
            return super().dynamics(x, u, p)
    ampc.register_plant("fragile", Fragile())
    config = study(["py_lqr"])
    config["plant"] = {"model": "fragile"}
    for threads in (1, 2):
        with pytest.raises(RuntimeError,
                           match=r"plant 'fragile': dynamics\(x, u, p\) raised "
                                 r"ArithmeticError: too far"):
            ampc.run_study(config, threads=threads)

    class Wide:
        def __init__(self, plant_name, settings):
            pass

        def reset(self):
            pass

        def step(self, t, y, r, scheduling):
            return np.zeros(2)
    ampc.register_controller("py_wide", Wide)
    with pytest.raises(ValueError, match=r"controller 'py_wide': step\(t, y, r, scheduling\) "
                                         r"returned shape \(2,\), expected \(1,\)"):
        ampc.run_study(study(["py_wide"]))
    ampc.register_controller("py_nostep", lambda plant, settings: object())
    with pytest.raises(ValueError, match=r"controller 'py_nostep': the factory's object .* "
                                         r"has no method reset"):
        ampc.run_study(study(["py_nostep"]))


def test_bad_definitions_never_crash_the_interpreter(source_dir):
    """In a subprocess: errors on worker threads, Python rows alive at exit."""
    script = textwrap.dedent("""
        import numpy as np, ampc
        class P:
            parameters = {"a": 1.0}
            state_names, input_names, output_names = ["x"], ["u"], ["x"]
            def dynamics(self, x, u, p):
                if x[0] > 0.5:
                    return np.array([np.inf])
                return np.array([-p["a"] * x[0] + u[0]])
        class C:
            def __init__(self, plant, settings): pass
            def reset(self): pass
            def step(self, t, y, r, s): return np.array([5.0])
        ampc.register_plant("p", P())
        ampc.register_controller("c", lambda plant, settings: C(plant, settings))
        config = {"plant": {"model": "p"}, "controllers": ["c"], "seeds": [1, 2, 3, 4],
                  "scenario": {"duration": 2.0, "ts": 0.01}}
        try:
            ampc.run_study(config, threads=2)
        except ValueError as e:
            print("error:", e)
        print("alive")
    """)
    r = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    assert "plant 'p': dynamics(x, u, p) returned a non-finite value (inf at index 0)" \
        in r.stdout
    assert r.stdout.strip().endswith("alive")
