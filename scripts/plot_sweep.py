#!/usr/bin/env python3
"""Figures of an `ampc sweep` run.

Usage: plot_sweep.py SWEEP_DIR [NAME=LABEL ...]

Reads SWEEP_DIR/summary.json (and results.csv for the distributions) and writes PNG
files into SWEEP_DIR/figures/:
  - two grid axes: fall_map.png, one panel per controller, the share of runs that fell
    (or failed) in each cell; iae_x_map.png, the mean IAE_x of the runs that completed
    (blank where none did);
  - one grid axis: fall_rate.png and iae_x.png against the axis, one line per controller;
  - Monte Carlo draws (more than one run per cell): distributions.png, per controller the
    distribution of IAE_x, IAE_theta and ISCI over the runs that completed, with the fall
    rate.
Prints the written file names, one per line.
"""
import csv
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.colors import ListedColormap  # noqa: E402


def save(fig, figdir, fname):
    """Writes `fig` as figdir/fname and closes it; the path."""
    fig.tight_layout()
    path = os.path.join(figdir, fname)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def label_of(labels, name):
    return labels.get(name, name)


def cell_grid(summary):
    """The summary's cells as a 2-D list [i][j] (first axis rows, second columns)."""
    a, b = summary["grid"]
    na, nb = len(a["values"]), len(b["values"])
    out = [[None] * nb for _ in range(na)]
    for k, cell in enumerate(summary["cells"]):
        out[k // nb][k % nb] = cell
    return out


def value_of(tally, what):
    if what == "fall_rate":
        return tally["fall_rate"]
    m = tally["metrics"].get(what)
    return None if m is None else m["mean"]


def two_axis_maps(summary, labels, figdir):
    written = []
    a, b = summary["grid"]
    cells = cell_grid(summary)
    names = summary["controllers"]
    for what, title, fname in (("fall_rate", "share of runs that fell", "fall_map.png"),
                               ("iae_x", "mean IAE_x of completed runs (m·s)",
                                "iae_x_map.png")):
        n = len(names)
        cols = min(n, 3)
        rows = (n + cols - 1) // cols
        fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.6 * rows),
                                 squeeze=False)
        values = [[[value_of(c["controllers"][name], what) for c in row] for row in cells]
                  for name in names]
        finite = [v for grid in values for row in grid for v in row if v is not None]
        vmax = 1.0 if what == "fall_rate" else (max(finite) if finite else 1.0)
        cmap = (ListedColormap(["#2c7bb6", "#abd9e9", "#fdae61", "#d7191c"])
                if what == "fall_rate" else plt.get_cmap("viridis"))
        for idx, name in enumerate(names):
            ax = axes[idx // cols][idx % cols]
            grid = [[math.nan if v is None else v for v in row] for row in values[idx]]
            im = ax.imshow(grid, origin="lower", aspect="auto", cmap=cmap, vmin=0.0,
                           vmax=vmax)
            ax.set_xticks(range(len(b["values"])))
            ax.set_xticklabels([str(v) for v in b["values"]], rotation=45, fontsize=7)
            ax.set_yticks(range(len(a["values"])))
            ax.set_yticklabels([str(v) for v in a["values"]], fontsize=7)
            ax.set_xlabel(b["key"], fontsize=8)
            ax.set_ylabel(a["key"], fontsize=8)
            ax.set_title(label_of(labels, name), fontsize=10)
            if what == "fall_rate":
                for i, row in enumerate(grid):
                    for j, v in enumerate(row):
                        if not math.isnan(v) and v > 0:
                            ax.text(j, i, "F" if v >= 1 else f"{v:.2f}", ha="center",
                                    va="center", fontsize=6, color="white")
            fig.colorbar(im, ax=ax, fraction=0.046, pad=0.04)
        for idx in range(n, rows * cols):
            axes[idx // cols][idx % cols].axis("off")
        fig.suptitle(title)
        written.append(save(fig, figdir, fname))
    return written


def one_axis_lines(summary, labels, figdir):
    written = []
    (a,) = summary["grid"]
    xs = list(range(len(a["values"])))
    for what, ylabel, fname in (("fall_rate", "share of runs that fell", "fall_rate.png"),
                                ("iae_x", "mean IAE_x (m·s)", "iae_x.png")):
        fig, ax = plt.subplots(figsize=(6.4, 4.0))
        for name in summary["controllers"]:
            ys = [value_of(c["controllers"][name], what) for c in summary["cells"]]
            ax.plot(xs, [math.nan if y is None else y for y in ys], marker="o",
                    label=label_of(labels, name))
        ax.set_xticks(xs)
        ax.set_xticklabels([str(v) for v in a["values"]], rotation=45)
        ax.set_xlabel(a["key"])
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        written.append(save(fig, figdir, fname))
    return written


def distributions(sweep_dir, summary, labels, figdir):
    runs = {name: {"iae_x": [], "iae_theta": [], "isci": []}
            for name in summary["controllers"]}
    with open(os.path.join(sweep_dir, "results.csv"), newline="") as f:
        for row in csv.DictReader(f):
            if row["error"] or row["fell"] != "false":
                continue
            for m in runs[row["controller"]]:
                runs[row["controller"]][m].append(float(row[m]))
    names = summary["controllers"]
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.2))
    for ax, (m, title) in zip(axes, (("iae_x", "IAE_x (m·s)"),
                                     ("iae_theta", "IAE_θ (rad·s)"),
                                     ("isci", "ISCI (N²·m²·s)"))):
        data = [runs[n][m] if runs[n][m] else [math.nan] for n in names]
        ax.boxplot(data, showfliers=True)
        ax.set_xticks(range(1, len(names) + 1))
        ax.set_xticklabels(
            [f"{label_of(labels, n).replace(' (', chr(10) + '(')}\nfell {summary['overall'][n]['fall_rate'] or 0:.0%}"
             for n in names], fontsize=7)
        ax.set_title(title)
        ax.grid(True, axis="y", alpha=0.3)
    fig.suptitle(f"{summary['draws']} Monte Carlo draws per cell: runs that completed")
    return [save(fig, figdir, "distributions.png")]


def main(argv):
    if len(argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    sweep_dir = argv[1]
    labels = dict(a.split("=", 1) for a in argv[2:] if "=" in a)
    with open(os.path.join(sweep_dir, "summary.json")) as f:
        summary = json.load(f)
    figdir = os.path.join(sweep_dir, "figures")
    os.makedirs(figdir, exist_ok=True)
    written = []
    if len(summary["grid"]) == 2:
        written += two_axis_maps(summary, labels, figdir)
    elif len(summary["grid"]) == 1:
        written += one_axis_lines(summary, labels, figdir)
    if summary["draws"] > 1:
        written += distributions(sweep_dir, summary, labels, figdir)
    for path in written:
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
