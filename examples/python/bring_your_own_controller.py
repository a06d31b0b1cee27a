"""A controller written in Python (decentralized PI: pump 1 -> level 1, pump 2 ->
level 2) on the built-in quadruple-tank process, run and autotuned by the toolkit.

    PYTHONPATH=build/release/python python3 examples/python/bring_your_own_controller.py
"""
import numpy as np

import ampc


class PI:
    def __init__(self, plant_name, settings):
        ctx = settings["context"]
        self.kp, self.ki, self.ts = settings["kp"], settings["ki"], ctx["ts"]
        self.u_eq, self.u_min, self.u_max = ctx["u_eq"], ctx["u_min"], ctx["u_max"]

    def reset(self):
        self.integral = np.zeros(2)

    def step(self, t, y, r, scheduling):
        e = r - y
        u = self.u_eq + self.kp * e + self.ki * (self.integral + e * self.ts)
        if np.all((u > self.u_min) & (u < self.u_max)):  # no wind-up at the limits
            self.integral += e * self.ts
        return np.clip(u, self.u_min, self.u_max)


ampc.register_controller("py_pi", PI, settings={"kp": (1.0, 0.1, 10.0, "log"),
                                               "ki": (0.05, 0.005, 1.0, "log")})
h1, h2 = ampc.plant_info("quadruple_tank")["equilibrium"][0][:2]  # the levels at rest
config = {"plant": {"model": "quadruple_tank"}, "controllers": ["py_pi"],
          "scenario": {"duration": 300.0, "ts": 1.0,
                       "references": {"h1": [[0, h1], [30, h1 + 1]], "h2": [[0, h2], [150, h2 - 1]]}}}
m = ampc.run_study(config)["metrics"]["py_pi"][0]
print("py_pi: IAE per level", {k: round(v, 2) for k, v in m["iae"].items()})
assert not m["failed"] and max(m["mae"].values()) < 1.5
