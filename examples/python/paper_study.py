#!/usr/bin/python3
"""Run the paper study in memory and plot the position and lean traces of every
controller with matplotlib (what `ampc study paper` computes, without the files).

    PYTHONPATH=build/release/python /usr/bin/python3 examples/python/paper_study.py \
        --out paper.png                    # the whole 200 s study (a few minutes)
    ... paper_study.py --duration 30 --out short.png
"""

import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import ampc  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", help="a study configuration (default: the paper's)")
    parser.add_argument("--duration", type=float, help="shorten the scenario, s")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--out", default="paper_study.png")
    args = parser.parse_args()

    config = ampc.StudyConfig.load(args.config) if args.config else ampc.StudyConfig()
    if args.duration:
        scenario = config.scenario
        scenario.duration = args.duration
        config.scenario = scenario
    study = ampc.run_study(config, threads=args.threads)

    print(f"{'controller':<10}{'IAE_x m·s':>12}{'IAE_θ rad·s':>13}{'ISCI':>10}  fell")
    for name, m in study["metrics"]["controllers"].items():
        print(f"{name:<10}{m['iae_x']:>12.4f}{m['iae_theta']:>13.4f}{m['isci']:>10.2f}"
              f"  {m['fell']}")

    fig, (ax_x, ax_t) = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
    first = next(iter(study["traces"].values()))
    ax_x.plot(first["t"], first["x_ref"], "k--", label="x_ref")
    for name, trace in study["traces"].items():
        ax_x.plot(trace["t"], trace["x"], label=name)
        ax_t.plot(trace["t"], trace["theta_cog"], label=name)
    ax_x.set_ylabel("x (m)")
    ax_t.set_ylabel("θ_cog (rad)")
    ax_t.set_xlabel("t (s)")
    ax_x.legend(ncol=3, fontsize="small")
    fig.tight_layout()
    fig.savefig(args.out, dpi=100)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
