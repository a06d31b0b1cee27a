#!/usr/bin/env python3
"""Figures of an `ampc study fair` run.

Usage: plot_fair.py FAIR_DIR [NAME=LABEL ...]

Reads FAIR_DIR/fair.json and writes FAIR_DIR/figures/tuning_curves.png: per cascade the
best-so-far tuning cost J of every restart (and of the widened-box searches, dashed)
against the evaluations, on a log scale, with the last improvement of each marked.
Prints the written file names, one per line.
"""
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(argv):
    if len(argv) < 2:
        sys.exit("usage: plot_fair.py FAIR_DIR [NAME=LABEL ...]")
    out = argv[1]
    labels = dict(a.split("=", 1) for a in argv[2:] if "=" in a)
    with open(os.path.join(out, "fair.json")) as f:
        fair = json.load(f)
    cascades = fair["cascades"]
    names = list(cascades)
    if not names:
        return
    cols = min(len(names), 3)
    rows = (len(names) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(4.6 * cols, 3.7 * rows), squeeze=False)
    for idx, name in enumerate(names):
        ax = axes[idx // cols][idx % cols]
        c = cascades[name]
        searches = [("", c["search"], "-")]
        if c.get("widened"):
            searches.append(("widened, ", c["widened"], "--"))
        for prefix, search, style in searches:
            for r in search["restarts"]:
                curve = r["best_so_far"]
                if not curve:
                    continue
                x = list(range(1, len(curve) + 1))
                line, = ax.plot(x, curve, style, lw=1.3,
                                label=f"{prefix}restart {r['restart']}: "
                                      f"J = {r['tuned_cost']:.4g}")
                k = r["last_improvement"]
                if 1 <= k <= len(curve):
                    ax.plot([k], [curve[k - 1]], "o", color=line.get_color(), ms=5)
        values = [v for _, s, _ in searches for r in s["restarts"] for v in r["best_so_far"]
                  if v > 0 and math.isfinite(v)]
        if values and max(values) / min(values) > 20:
            ax.set_yscale("log")
        spread = c["search"]["spread"] * 100.0
        verdict = "converged" if c["converged"] else "NOT converged"
        ax.set_title(f"{labels.get(name, name)} ({c['parameters']} parameters)\n"
                     f"spread {spread:.3g} %: {verdict}", fontsize=10)
        ax.set_xlabel("evaluation (count)")
        ax.set_ylabel(fair.get("cost_label", "best-so-far J (m·s)"))
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    for idx in range(len(names), rows * cols):
        axes[idx // cols][idx % cols].axis("off")
    fig.suptitle("Tuning cost, best so far (dot: last improvement)", fontsize=11)
    fig.tight_layout()
    figdir = os.path.join(out, "figures")
    os.makedirs(figdir, exist_ok=True)
    path = os.path.join(figdir, "tuning_curves.png")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print(path)


if __name__ == "__main__":
    main(sys.argv)
