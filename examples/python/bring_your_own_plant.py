"""A plant written in Python, registered with the plant table and controlled by the
toolkit's generic LQG (Jacobians by central finite differences).

    PYTHONPATH=build/release/python python3 examples/python/bring_your_own_plant.py
"""
import numpy as np

import ampc


class PendulumCart:  # a damped point-mass pendulum on a cart, theta = 0 upright
    parameters = {"M": 1.0, "m": 0.2, "l": 0.5, "g": 9.81, "b": 0.1, "c": 0.01}
    state_names, input_names = ["x", "theta", "v", "omega"], ["F"]
    output_names, input_limits = ["x", "theta"], [(-30.0, 30.0)]

    def dynamics(self, x, u, p):
        _, th, v, w = x
        s, c = np.sin(th), np.cos(th)
        a = (u[0] - p["b"] * v + p["m"] * p["l"] * s * w * w - p["m"] * p["g"] * s * c
             + p["c"] * w * c / p["l"]) / (p["M"] + p["m"] * s * s)
        return np.array([v, w, a, (p["g"] * s - c * a) / p["l"] - p["c"] * w / (p["m"] * p["l"] ** 2)])

    def failure(self, x, p):
        return "fell" if abs(x[1]) > 1.0 else None


ampc.register_plant("pendulum_cart", PendulumCart())
print("poles at the top:", np.round(np.linalg.eigvals(ampc.plant_linearization("pendulum_cart")["A"]), 3))
config = {"plant": {"model": "pendulum_cart", "m": 0.25}, "controllers": ["lqg"],
          "scenario": {"duration": 8.0, "ts": 0.01, "initial": {"theta": 0.05},
                       "references": {"x": [[0.0, 0.0], [1.0, 0.5]]}}}
m = ampc.run_study(config)["metrics"]["lqg"][0]
print(f"lqg: IAE x = {m['iae']['x']:.3f} m s, failed: {m['failed']}")
assert not m["failed"] and not m["diverged"]
