#!/usr/bin/python3
"""Identify an LPV model from a simulated log: the rigid robot balanced by LQG/LQG while
its payload steps 0 → 0.1 → 0.2 kg and the position reference jumps at random (the
excitation), then a black-box second-order model u → θ_cog per payload from the arrays
(the log's true θ_cog, as `ampc identify` takes by default), printed with its one-step
fit and its unstable pole beside the analytic linearization's, and written as an LPV
model file.

    PYTHONPATH=build/release/python /usr/bin/python3 examples/python/identify_from_log.py \
        --out lpv.yaml
"""

import argparse

import numpy as np

import ampc


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--segment", type=float, default=40.0, help="s per payload")
    parser.add_argument("--out", default="identified_lpv.yaml")
    args = parser.parse_args()

    payloads = [0.0, 0.1, 0.2]
    duration = args.segment * len(payloads)
    rng = np.random.default_rng(1)
    scenario = ampc.Scenario.paper()
    scenario.plant = "rigid"
    scenario.initial_deg = [0.0, 10.0, 10.0, 10.0]
    scenario.duration = duration
    scenario.reference = [(t, float(rng.choice([-0.2, 0.2]))) for t in np.arange(0, duration, 2.0)]
    scenario.payload = [(i * args.segment, m) for i, m in enumerate(payloads)]
    run = ampc.run_controller("lqg_lqg", scenario, ampc.PlantParameters())
    log = run["trace"]
    print(f"log: {len(log['t'])} samples, fell: {run['metrics']['fell']}")

    rho = log["payload"] + ampc.PlantParameters().link_masses[-1]  # ρ = m_3 + m_p
    result = ampc.identify_lpv(log["t"], log["u"][:, None], log["theta_cog"][:, None], rho,
                               order=2, input_names=["u"], output_names=["theta_cog"])
    for p in result["points"]:
        fit = p["fit"]["theta_cog"]
        print(f"rho = {p['rho']:.2f} kg: one-step fit {fit['fit_percent']:.1f} %, "
              f"residual rms {fit['residual_rms']:.2e} rad")
    model = result["model"]
    analytic = ampc.lpv_grid("rigid", rho=model.grid, ts=0.01)
    for r, point in zip(model.grid, analytic.points):
        identified = max(abs(np.linalg.eigvals(model.at(r).A)))
        exact = max(abs(np.linalg.eigvals(point.discrete.A)))
        print(f"rho = {r:.2f} kg: unstable pole {identified:.4f} (analytic {exact:.4f})")
        if abs(identified - exact) > 1e-2:
            raise SystemExit("the identified pole is off the analytic one")
    with open(args.out, "w") as f:
        f.write(result["file"].to_yaml())
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
