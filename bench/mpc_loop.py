#!/usr/bin/python3
"""The Python side of the binding-overhead comparison: the loop of
bench/mpc_loop_bench.cc (1000 closed-loop samples of the adaptive MPC on the LPV
two-mass plant, ρ moving every sample) through the `ampc` module, the plant update in
numpy. Prints the median over --repeat runs of the 1000-sample loop (wall and CPU time of
the process, as Google Benchmark reports Time and CPU), in ms, and the
final output (the C++ benchmark's final_y counter: the same loop gives the same number).

Run: PYTHONPATH=build/release/python /usr/bin/python3 bench/mpc_loop.py [--repeat 10]
"""

import argparse
import math
import statistics
import time

import sys
from pathlib import Path

import numpy as np

import ampc

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests" / "support"))
from two_mass import two_mass_lpv  # noqa: E402  (the shared fixture)


def setup():
    model = two_mass_lpv()
    s = ampc.AdaptiveMpcSettings.paper_table8()
    s.mpc.u_min = np.array([-15.0])
    s.mpc.u_max = np.array([15.0])
    s.measurement_noise = np.array([[1e-4]])
    plant = ampc.discretize_zoh(model.at(0.3), s.ts)
    return model, s, plant


def loop(model, settings, plant, with_mpc=True):
    """The 1000-sample loop; with_mpc=False replaces the MPC by a constant input (the
    cost of the loop's own Python and numpy work)."""
    mpc = ampc.AdaptiveMpcController(model, settings)
    A, B, C = plant.A, plant.B, plant.C
    x = np.zeros(4)
    r = np.ones((1, 1))
    w = np.array([0.0, 0.5])
    start, cpu_start = time.perf_counter(), time.process_time()
    for k in range(1000):
        t = 0.01 * k
        rho = 0.3 + 0.1 * math.sin(0.5 * t)
        r[0, 0] = 1.0 if math.fmod(t, 4.0) < 2.0 else -1.0
        y = C @ x
        w[0] = mpc.step(y, rho, r).u[0] if with_mpc else 0.1
        x = A @ x + B @ w
    return time.perf_counter() - start, time.process_time() - cpu_start, x[1]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=10)
    args = parser.parse_args()
    model, settings, plant = setup()
    loop(model, settings, plant)  # warm-up
    runs = [loop(model, settings, plant) for _ in range(args.repeat)]
    wall = [w for w, _, _ in runs]
    cpu = [c for _, c, _ in runs]
    print(f"python loop of 1000 MPC steps: median {1e3 * statistics.median(wall):.3f} ms wall "
          f"(min {1e3 * min(wall):.3f}, max {1e3 * max(wall):.3f}), "
          f"{1e3 * statistics.median(cpu):.3f} ms CPU, {args.repeat} runs; "
          f"final_y {runs[-1][2]:.12g}")
    bare = [loop(model, settings, plant, with_mpc=False) for _ in range(args.repeat)]
    print(f"the same loop without the MPC step: median "
          f"{1e3 * statistics.median([w for w, _, _ in bare]):.3f} ms wall, "
          f"{1e3 * statistics.median([c for _, c, _ in bare]):.3f} ms CPU")


if __name__ == "__main__":
    main()
