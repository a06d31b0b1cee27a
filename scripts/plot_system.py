#!/usr/bin/env python3
"""Figures of an `ampc study run` on any plant of the plant table.

Usage: plot_system.py STUDY_DIR [NAME=LABEL ...]

NAME=LABEL pairs give the controllers' labels (the toolkit passes those of its controller
table). Reads STUDY_DIR/metrics.json (the plant's output, input and scheduling names and
units, the seeds) and the trace of each controller's first seed,
STUDY_DIR/traces/NAME_seedS.csv, and writes PNG files into STUDY_DIR/figures/:
  - per controller, NAME.png: each output against its reference (one panel per output),
    then the inputs, then the scheduling parameters when the plant has any;
  - compare_outputs.png: every controller's outputs, one panel per output, the
    reference dashed.
Axes are labelled with the row's names and units. Prints the written file names, one
per line.
"""
import csv
import json
import os
import sys

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

COLORS = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown",
          "tab:pink", "tab:gray", "tab:olive", "tab:cyan"]
LINESTYLES = ["-", "--", "-.", ":"]


def label(name, unit):
    return f"{name} ({unit})" if unit else name


def read_trace(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    cols = {}
    for i, h in enumerate(header):
        cols[h] = np.array([float(r[i]) if r[i] != "" else np.nan for r in body])
    return cols


def plot_controller(out_dir, name, title, trace, meta):
    outputs, inputs, sched = meta["outputs"], meta["inputs"], meta["scheduling"]
    panels = len(outputs) + len(inputs) + len(sched)
    fig, axes = plt.subplots(panels, 1, sharex=True, figsize=(8, 1.9 * panels + 0.6),
                             squeeze=False)
    axes = axes[:, 0]
    t = trace["t"]
    k = 0
    for o in outputs:
        ax = axes[k]
        ax.plot(t, trace["y_" + o["name"]], color="tab:blue", label=o["name"])
        ax.plot(t, trace["r_" + o["name"]], color="black", linestyle="--", lw=0.9,
                label="reference")
        ax.set_ylabel(label(o["name"], o["unit"]))
        ax.legend(loc="best", fontsize=8)
        k += 1
    for u in inputs:
        ax = axes[k]
        ax.plot(t, trace["u_" + u["name"]], color="tab:red")
        ax.set_ylabel(label(u["name"], u["unit"]))
        k += 1
    for p in sched:
        ax = axes[k]
        ax.plot(t, trace["p_" + p["name"]], color="tab:green", drawstyle="steps-post")
        ax.set_ylabel(label(p["name"], p["unit"]))
        k += 1
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("t (s)")
    fig.suptitle(f"{title} on {meta['plant']}")
    fig.tight_layout()
    path = os.path.join(out_dir, name + ".png")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_compare(out_dir, traces, labels, meta):
    outputs = meta["outputs"]
    fig, axes = plt.subplots(len(outputs), 1, sharex=True,
                             figsize=(8, 2.2 * len(outputs) + 0.6), squeeze=False)
    axes = axes[:, 0]
    for i, o in enumerate(outputs):
        ax = axes[i]
        first = None
        for j, (name, trace) in enumerate(traces):
            ax.plot(trace["t"], trace["y_" + o["name"]], color=COLORS[j % len(COLORS)],
                    linestyle=LINESTYLES[j % len(LINESTYLES)], label=labels[name])
            first = first if first is not None else trace
        if first is not None:
            ax.plot(first["t"], first["r_" + o["name"]], color="black", linestyle="--",
                    lw=0.9, label="reference")
        ax.set_ylabel(label(o["name"], o["unit"]))
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    axes[-1].set_xlabel("t (s)")
    fig.suptitle(f"Outputs on {meta['plant']}")
    fig.tight_layout()
    path = os.path.join(out_dir, "compare_outputs.png")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main(argv):
    if len(argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    study = argv[1]
    labels = {}
    for a in argv[2:]:
        name, _, lab = a.partition("=")
        labels[name] = lab or name
    with open(os.path.join(study, "metrics.json")) as f:
        meta = json.load(f)
    out_dir = os.path.join(study, "figures")
    os.makedirs(out_dir, exist_ok=True)
    seed = meta["seeds"][0]
    written, traces = [], []
    for name in meta["controllers"]:
        labels.setdefault(name, name)
        path = os.path.join(study, "traces", f"{name}_seed{seed}.csv")
        trace = read_trace(path)
        if len(trace["t"]) == 0:
            continue  # a run that threw: nothing to draw
        traces.append((name, trace))
        written.append(plot_controller(out_dir, name, labels[name], trace, meta))
    if traces:
        written.append(plot_compare(out_dir, traces, labels, meta))
    for p in written:
        print(p)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
