#!/usr/bin/env python3
"""Held-out validation figures of identified LPV models: measured against predicted.

Usage: plot_validation.py DIR NAME [NAME ...]

Reads DIR/validation_NAME.csv (`ampc identify --validation-csv`: rho, output, k, y,
one_step, k_step per held-out sample) and writes DIR/figures/validation_NAME.png: one
row of panels per output, one panel per payload point, the measured output with the
one-step and k-step predictions over the first 600 held-out samples. Prints the written
file names, one per line.
"""
import csv
import os
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

SAMPLES = 600


def main(argv):
    if len(argv) < 3:
        print(__doc__, file=sys.stderr)
        return 2
    folder = argv[1]
    figdir = os.path.join(folder, "figures")
    os.makedirs(figdir, exist_ok=True)
    for name in argv[2:]:
        series = defaultdict(lambda: {"k": [], "y": [], "one": [], "ks": []})
        with open(os.path.join(folder, f"validation_{name}.csv"), newline="") as f:
            for row in csv.DictReader(f):
                s = series[(row["output"], float(row["rho"]))]
                if len(s["k"]) >= SAMPLES or int(row["k"]) < len(s["k"]):
                    continue  # the first held-out segment of each point only
                s["k"].append(int(row["k"]))
                s["y"].append(float(row["y"]))
                s["one"].append(float(row["one_step"]))
                s["ks"].append(float(row["k_step"]))
        outputs = sorted({o for o, _ in series})
        rhos = sorted({r for _, r in series})
        fig, axes = plt.subplots(len(outputs), len(rhos), squeeze=False,
                                 figsize=(4.2 * len(rhos), 2.8 * len(outputs)))
        for i, out in enumerate(outputs):
            for j, rho in enumerate(rhos):
                ax = axes[i][j]
                s = series.get((out, rho))
                if s is None:
                    ax.axis("off")
                    continue
                ax.plot(s["k"], s["y"], color="black", lw=1.0, label="measured")
                ax.plot(s["k"], s["one"], color="tab:blue", lw=0.8, label="one-step")
                ax.plot(s["k"], s["ks"], color="tab:orange", lw=0.8, ls="--",
                        label="k-step")
                ax.set_title(f"{name}: {out}, ρ = {rho:g} kg", fontsize=9)
                ax.set_xlabel("held-out sample", fontsize=8)
                ax.grid(True, alpha=0.3)
                if i == 0 and j == 0:
                    ax.legend(fontsize=7)
        fig.tight_layout()
        path = os.path.join(figdir, f"validation_{name}.png")
        fig.savefig(path, dpi=110)
        plt.close(fig)
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
