#!/usr/bin/env python3
"""Figures of an `ampc study` run, in the manner of the paper's Figures 8-25.

Usage: plot_study.py STUDY_DIR [NAME=LABEL ...]

NAME=LABEL pairs give the controllers' labels (the toolkit passes those of its controller
table; a name without one is shown as it is). Reads STUDY_DIR/metrics.json and STUDY_DIR/traces/NAME.csv and writes PNG files into
STUDY_DIR/figures/: for each controller its position and theta_cog tracking (paper Figs.
8, 11, 14, 17), a zoom on the payload step (Figs. 9, 12, 15, 18), its control signal
(Figs. 10, 13, 16, 19), for MPC controllers the optimal cost per step (Fig. 24), for
controllers that estimate the payload their estimate rho_hat(t) against the true rho;
and comparisons of all controllers. Prints the written file names, one per line.
"""
import json
import multiprocessing
import os
import sys

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

LABELS = {}


def read_trace(path):
    """The trace's columns as numpy arrays (a field that is not a number reads as NaN)."""
    with open(path, newline="") as f:
        names = f.readline().strip().split(",")
        try:
            data = np.loadtxt(f, delimiter=",", dtype=float, ndmin=2)
        except ValueError:  # an empty or non-numeric field: the slower, forgiving reader
            f.seek(0)
            f.readline()
            data = np.genfromtxt(f, delimiter=",", dtype=float, ndmin=2)
    if data.size == 0:
        data = np.empty((0, len(names)))
    return {name: data[:, j] for j, name in enumerate(names)}


def payload_step_time(trace):
    p = trace.get("payload", np.empty(0))
    steps = np.flatnonzero(p[1:] != p[:-1])
    return float(trace["t"][steps[0] + 1]) if steps.size else None


def save(fig, out_dir, name, written):
    path = os.path.join(out_dir, name)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    written.append(path)


def tracking_figure(name, tr, out_dir, written, window=None, suffix=""):
    label = LABELS.get(name, name)
    t = tr["t"]
    idx = np.arange(len(t))
    if window is not None:
        idx = np.flatnonzero((window[0] <= t) & (t <= window[1]))
    ts = t[idx]
    fig, ax = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    ax[0].plot(ts, np.degrees(tr["theta_cog"][idx]), label="θ_cog")
    if "theta_ref" in tr:
        ax[0].plot(ts, np.degrees(tr["theta_ref"][idx]), "--", label="θ_ref")
    ax[0].set_ylabel("angle (deg)")
    ax[0].legend(loc="upper right")
    ax[0].grid(True, alpha=0.3)
    ax[1].plot(ts, tr["x"][idx], label="x")
    if "x_ref" in tr:
        ax[1].plot(ts, tr["x_ref"][idx], "--", label="x_ref")
    ax[1].set_ylabel("position (m)")
    ax[1].set_xlabel("time (s)")
    ax[1].legend(loc="upper right")
    ax[1].grid(True, alpha=0.3)
    title = f"{label}: angular and positional tracking"
    if window is not None:
        title += f" ({window[0]:g}–{window[1]:g} s)"
    ax[0].set_title(title)
    save(fig, out_dir, f"{name}_tracking{suffix}.png", written)


def control_figure(name, tr, out_dir, written):
    fig, ax = plt.subplots(figsize=(8, 3.2))
    ax.plot(tr["t"], tr["u"], lw=0.8)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("wheel torque (N·m)")
    ax.set_title(f"{LABELS.get(name, name)}: control signal")
    ax.grid(True, alpha=0.3)
    save(fig, out_dir, f"{name}_control.png", written)


def cost_figure(name, tr, out_dir, written):
    if "mpc_cost" not in tr:
        return
    fig, ax = plt.subplots(figsize=(8, 3.2))
    ax.semilogy(tr["t"], np.maximum(tr["mpc_cost"], 1e-12), lw=0.8)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("optimal cost")
    ax.set_title(f"{LABELS.get(name, name)}: MPC cost per step")
    ax.grid(True, alpha=0.3)
    save(fig, out_dir, f"{name}_cost.png", written)


def rho_figure(name, tr, out_dir, written):
    if "rho_hat" not in tr or "rho" not in tr:
        return
    fig, ax = plt.subplots(figsize=(8, 3.2))
    ax.plot(tr["t"], tr["rho"], "k--", lw=1, label="ρ (true)")
    ax.plot(tr["t"], tr["rho_hat"], lw=0.9, label="ρ̂ (estimate)")
    ax.fill_between(tr["t"], 0.9 * tr["rho"], 1.1 * tr["rho"],
                    color="k", alpha=0.08, lw=0, label="±10 %")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("ρ (kg)")
    ax.set_title(f"{LABELS.get(name, name)}: estimated payload parameter")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    save(fig, out_dir, f"{name}_rho_hat.png", written)


def comparison_figures(traces, out_dir, written):
    fig, ax = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    first = next(iter(traces.values()))
    ax[1].plot(first["t"], first["x_ref"], "k--", lw=1, label="x_ref")
    for name, tr in traces.items():
        ax[0].plot(tr["t"], np.degrees(tr["theta_cog"]), lw=0.8,
                   label=LABELS.get(name, name))
        ax[1].plot(tr["t"], tr["x"], lw=0.9, label=LABELS.get(name, name))
    ax[0].set_ylabel("θ_cog (deg)")
    ax[1].set_ylabel("x (m)")
    ax[1].set_xlabel("time (s)")
    for a in ax:
        a.grid(True, alpha=0.3)
        a.legend(loc="upper right", fontsize=8)
    ax[0].set_title("All controllers")
    save(fig, out_dir, "compare_tracking.png", written)

    t_step = payload_step_time(first)
    if t_step is not None:
        fig, ax = plt.subplots(figsize=(9, 3.5))
        for name, tr in traces.items():
            idx = np.flatnonzero((t_step - 2 <= tr["t"]) & (tr["t"] <= t_step + 20))
            ax.plot(tr["t"][idx], np.degrees(tr["theta_cog"][idx]),
                    lw=0.9, label=LABELS.get(name, name))
        ax.axvline(t_step, color="k", lw=0.8, ls=":")
        ax.set_xlabel("time (s)")
        ax.set_ylabel("θ_cog (deg)")
        ax.set_title(f"Payload step at {t_step:g} s")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        save(fig, out_dir, "compare_payload_step.png", written)


# The traces, read once in the parent; the figure jobs run in forked workers that share
# them (each job draws and writes its own files; the list of written files keeps the
# order of the jobs, whatever the number of workers).
TRACES = {}


def controller_figures(name):
    tr = TRACES[name]
    written = []
    tracking_figure(name, tr, OUT_DIR[0], written)
    t_step = payload_step_time(tr)
    if t_step is not None:
        tracking_figure(name, tr, OUT_DIR[0], written, (t_step - 5, t_step + 25), "_payload")
    control_figure(name, tr, OUT_DIR[0], written)
    cost_figure(name, tr, OUT_DIR[0], written)
    rho_figure(name, tr, OUT_DIR[0], written)
    return written


def all_figures(_):
    written = []
    comparison_figures(TRACES, OUT_DIR[0], written)
    return written


OUT_DIR = [""]


def run_job(job):
    kind, arg = job
    return controller_figures(arg) if kind == "controller" else all_figures(arg)


def main():
    if len(sys.argv) < 2 or any("=" not in a for a in sys.argv[2:]):
        print(__doc__, file=sys.stderr)
        return 2
    study = sys.argv[1]
    LABELS.update(a.split("=", 1) for a in sys.argv[2:])
    with open(os.path.join(study, "metrics.json")) as f:
        metrics = json.load(f)
    OUT_DIR[0] = os.path.join(study, "figures")
    os.makedirs(OUT_DIR[0], exist_ok=True)
    for name in metrics["controllers"]:
        path = os.path.join(study, "traces", name + ".csv")
        if os.path.exists(path):
            TRACES[name] = read_trace(path)
    jobs = [("controller", name) for name in TRACES]
    if TRACES:
        jobs.insert(0, ("all", None))  # The longest job first.
    workers = min(len(jobs), os.cpu_count() or 1)
    if workers > 1 and "fork" in multiprocessing.get_all_start_methods():
        with multiprocessing.get_context("fork").Pool(workers) as pool:
            results = pool.map(run_job, jobs, chunksize=1)
    else:
        results = [run_job(job) for job in jobs]
    # The comparison figures were listed last before the workers: keep that order.
    if TRACES:
        results = results[1:] + results[:1]
    for written in results:
        for path in written:
            print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
