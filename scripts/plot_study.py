#!/usr/bin/env python3
"""Figures of an `ampc study` run, in the manner of the paper's Figures 8-25.

Usage: plot_study.py STUDY_DIR [NAME=LABEL ...]

NAME=LABEL pairs give the controllers' labels (the toolkit passes those of its controller
table; a name without one is shown as it is). Reads STUDY_DIR/metrics.json and
STUDY_DIR/traces/NAME.csv and writes PNG files into STUDY_DIR/figures/:
  - per controller: its position and theta_cog tracking with the payload drawn below
    (paper Figs. 8, 11, 14, 17); a zoom on each payload change, from just before it to
    the next change of x_ref or of the payload (at most 20 s), position in cm (Figs. 9,
    12, 15, 18); its control signal (Figs. 10, 13, 16, 19); for MPC controllers the
    optimal cost per step (Fig. 24); for controllers that estimate the payload their
    estimate rho_hat(t) against the true rho;
  - comparisons: compare_tracking.png (all controllers, whole run) and
    compare_payload_step.png (over the first payload change's window: the position error
    e_x = x_ref - x in cm, its difference to AMPC/LQG's, and theta_cog);
  - model_error.png when STUDY_DIR/model_error.csv exists (columns model, rho_kg,
    unstable_pole_rad_s, input_gain): the unstable pole (rad/s) and the input gain
    d(theta_cog'')/d(tau_w) (rad/s^2 per N m) of the plant's and the design models'
    linearizations over rho (one line per model; a model given at one rho alone is drawn
    as a horizontal line).
Payload changes are dashed vertical lines labelled "payload -> VALUE kg". Prints the
written file names, one per line.
"""
import collections
import csv
import json
import multiprocessing
import os
import sys

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

LABELS = {}

# The longest a payload zoom runs after the change (s) and how much before it it shows.
PAYLOAD_WINDOW_CAP_S = 20.0
PAYLOAD_WINDOW_LEAD_S = 1.0

# One look per controller, by its place in the run order, the same in every figure:
# colour, line style and marker all differ, so lines that nearly coincide stay apart.
COLORS = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown",
          "tab:pink", "tab:gray", "tab:olive", "tab:cyan"]
LINESTYLES = ["-", "--", "-.", ":", (0, (5, 1, 1, 1, 1, 1)), (0, (8, 2))]
MARKERS = ["o", "s", "^", "D", "v", "x", "P", "*"]
STYLE_INDEX = {}

# The controller the payload comparison subtracts (the adaptive MPC of the paper's claim).
REFERENCE_CONTROLLER = "ampc_lqg"

MODEL_LABELS = {
    "plant": "plant (linearized)",
    "ampc_design": "AMPC design model",
    "mpc_design": "fixed-MPC design model",
}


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


def changes(trace, column):
    """(t, old, new) for every sample where `column` differs from the sample before."""
    v = trace.get(column, np.empty(0))
    if v.size < 2:
        return []
    idx = np.flatnonzero(v[1:] != v[:-1]) + 1
    return [(float(trace["t"][i]), float(v[i - 1]), float(v[i])) for i in idx]


PayloadWindow = collections.namedtuple(
    "PayloadWindow", "t_change start end old new next_event")


def payload_windows(trace, cap=PAYLOAD_WINDOW_CAP_S, lead=PAYLOAD_WINDOW_LEAD_S):
    """For each payload change its PayloadWindow: the change's time and kg values, and the
    window [start, end] (s) of its zoom.

    The window runs from `lead` s before the change (not before the event before it) to
    the next change of x_ref or of the payload after it (next_event, None if there is
    none within `cap`), stopping at the sample before it, and at most `cap` s after the
    change or to the trace's end.
    """
    t = trace["t"]
    if t.size == 0:
        return []
    events = sorted({c[0] for col in ("x_ref", "payload") for c in changes(trace, col)})
    windows = []
    for tc, old, new in changes(trace, "payload"):
        before = [e for e in events if e < tc]
        after = [e for e in events if e > tc]
        start = max(tc - lead, before[-1] if before else float(t[0]))
        end = min(tc + cap, float(t[-1]))
        next_event = None
        if after and after[0] <= end:
            # Stop at the last sample before the next event: that step is not in view.
            next_event = after[0]
            end = float(t[t < next_event][-1])
        windows.append(PayloadWindow(tc, start, end, old, new, next_event))
    return windows


def window_text(w):
    if w.next_event is not None:
        return f"{w.start:g} s to the next event at {w.next_event:g} s"
    return f"{w.start:g}–{w.end:g} s"


def in_window(t, window):
    return np.arange(len(t)) if window is None else np.flatnonzero(
        (window[0] <= t) & (t <= window[1]))


def style(name, n_points=0, markers=True):
    """Matplotlib keyword arguments of controller `name`'s line."""
    i = STYLE_INDEX.get(name, len(STYLE_INDEX))
    kw = {"color": COLORS[i % len(COLORS)], "ls": LINESTYLES[i % len(LINESTYLES)],
          "lw": 1.1, "label": LABELS.get(name, name)}
    if markers and n_points > 0:
        step = max(1, n_points // 10)
        kw.update(marker=MARKERS[i % len(MARKERS)], ms=5, mfc="none",
                  markevery=((i * step) // 5 % step, step))
    return kw


def legend_outside(ax, **kw):
    """A legend to the right of the axes, where it covers no data."""
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0,
              fontsize=8, **kw)


def mark_payload(axes, trace, payload_ax, window=None):
    """Dashed vertical lines at the payload changes in view, labelled in `payload_ax`."""
    t = trace["t"]
    lo, hi = (t[0], t[-1]) if window is None else window
    for tc, old, new in changes(trace, "payload"):
        if not lo <= tc <= hi:
            continue
        for a in axes:
            a.axvline(tc, color="0.35", lw=0.9, ls="--", zorder=0)
        payload_ax.annotate(f"payload → {new:g} kg", xy=(tc, 0.5 * (old + new)),
                            xytext=(4, 0), textcoords="offset points", ha="left",
                            va="center", fontsize=8)


def constant_payload_text(trace):
    """The payload in words for a title, when it does not change (no panel is drawn)."""
    p = trace.get("payload", np.empty(0))
    if p.size == 0 or changes(trace, "payload"):
        return ""
    return f" (payload {p[0]:g} kg throughout)"


def payload_panel(ax, trace, idx, window=None):
    t = trace["t"][idx]
    p = trace["payload"][idx]
    ax.plot(t, p, color="k", lw=1.0, drawstyle="steps-post")
    top = max(float(np.max(trace["payload"])), 1e-3)
    ax.set_ylim(-0.15 * top, 1.3 * top)
    ax.set_ylabel("payload (kg)")
    ax.grid(True, alpha=0.3)


def new_figure(rows, figsize, height_ratios=None):
    fig, ax = plt.subplots(rows, 1, figsize=figsize, sharex=True, layout="constrained",
                           squeeze=False,
                           gridspec_kw={"height_ratios": height_ratios} if height_ratios
                           else None)
    return fig, list(ax[:, 0])


def layout_problems(fig):
    """What a reader could not read: text cut by the figure's edge, a legend over data."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    box = fig.bbox

    def cut(e):
        return e.x0 < box.x0 - 1 or e.y0 < box.y0 - 1 or e.x1 > box.x1 + 1 or e.y1 > box.y1 + 1

    problems = []
    for text in fig.texts:
        if text.get_visible() and text.get_text().strip() and cut(
                text.get_window_extent(renderer)):
            problems.append(f"text {text.get_text()!r} cut by the figure's edge")
    for ax in fig.axes:
        # The drawn tick labels, axis labels, title and legend of the axes.
        if cut(ax.get_tightbbox(renderer)):
            problems.append(f"axes {ax.get_ylabel()!r}: labels cut by the figure's edge")
        legend = ax.get_legend()
        if legend is None:
            continue
        e = legend.get_window_extent(renderer)
        for other in fig.axes:
            if e.overlaps(other.get_window_extent(renderer)):
                problems.append("legend over the plotting area")
    return problems


def save(fig, out_dir, name, written):
    path = os.path.join(out_dir, name)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    written.append(path)


def tracking_figure(name, tr, out_dir, written, pw=None, suffix=""):
    """Tracking over the whole run, or over the payload window `pw` (PayloadWindow)."""
    label = LABELS.get(name, name)
    window = None if pw is None else (pw.start, pw.end)
    t = tr["t"]
    idx = in_window(t, window)
    ts = t[idx]
    with_payload = bool(changes(tr, "payload"))
    zoom = window is not None
    fig, ax = new_figure(3 if with_payload else 2, (9, 6.5 if with_payload else 5.5),
                         [3, 3, 1] if with_payload else None)
    # The reference (the outer loop's output, noisy where it differentiates x) under the
    # response, so that the response stays in view.
    ax[0].plot(ts, np.degrees(tr["theta_cog"][idx]), lw=1.0, label="θ_cog", zorder=3)
    if "theta_ref" in tr:
        ax[0].plot(ts, np.degrees(tr["theta_ref"][idx]), "--", lw=0.8, alpha=0.8,
                   label="θ_ref", zorder=2)
    ax[0].set_ylabel("θ (deg)")
    scale, unit = (100.0, "cm") if zoom else (1.0, "m")
    ax[1].plot(ts, scale * tr["x"][idx], lw=1.0, label="x")
    if "x_ref" in tr:
        ax[1].plot(ts, scale * tr["x_ref"][idx], "--", lw=1.0, label="x_ref")
    ax[1].set_ylabel(f"position ({unit})")
    for a in ax[:2]:
        a.grid(True, alpha=0.3)
        legend_outside(a)
    if with_payload:
        payload_panel(ax[2], tr, idx, window)
        mark_payload(ax, tr, ax[2], window)
    ax[-1].set_xlabel("time (s)")
    if ts.size > 1:
        ax[-1].set_xlim(ts[0], ts[-1])
    title = f"{label}: angular and positional tracking" + constant_payload_text(tr)
    if zoom:
        title += f", {window_text(pw)}"
    ax[0].set_title(title)
    save(fig, out_dir, f"{name}_tracking{suffix}.png", written)


def mark_payload_legend(ax, tr):
    """Payload changes as dashed vertical lines named in a legend beside the axes."""
    for tc, _, new in changes(tr, "payload"):
        ax.axvline(tc, color="0.35", lw=0.9, ls="--", zorder=0, label=f"payload → {new:g} kg")
    if tr["t"].size > 1:
        ax.set_xlim(tr["t"][0], tr["t"][-1])
    if ax.get_legend_handles_labels()[0]:
        legend_outside(ax)


def control_figure(name, tr, out_dir, written):
    fig, ax = plt.subplots(figsize=(9, 3.2), layout="constrained")
    ax.plot(tr["t"], tr["u"], lw=0.8, label="u")
    mark_payload_legend(ax, tr)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("wheel torque u (N·m)")
    ax.set_title(f"{LABELS.get(name, name)}: control signal")
    ax.grid(True, alpha=0.3)
    save(fig, out_dir, f"{name}_control.png", written)


def cost_figure(name, tr, out_dir, written):
    if "mpc_cost" not in tr:
        return
    fig, ax = plt.subplots(figsize=(9, 3.2), layout="constrained")
    ax.semilogy(tr["t"], np.maximum(tr["mpc_cost"], 1e-12), lw=0.8, label="J*")
    mark_payload_legend(ax, tr)
    ax.set_xlabel("time (s)")
    # J of the paper's eq. 23: a weighted sum of squares, its weights carry the units.
    ax.set_ylabel("optimal cost J* (dimensionless)")
    ax.set_title(f"{LABELS.get(name, name)}: MPC optimal cost per step (eq. 23)")
    ax.grid(True, alpha=0.3)
    save(fig, out_dir, f"{name}_cost.png", written)


def rho_figure(name, tr, out_dir, written):
    if "rho_hat" not in tr or "rho" not in tr:
        return
    fig, ax = plt.subplots(figsize=(9, 3.2), layout="constrained")
    ax.plot(tr["t"], tr["rho"], "k--", lw=1, label="ρ (true)")
    ax.plot(tr["t"], tr["rho_hat"], lw=0.9, label="ρ̂ (estimate)")
    ax.fill_between(tr["t"], 0.9 * tr["rho"], 1.1 * tr["rho"],
                    color="k", alpha=0.08, lw=0, label="±10 %")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("ρ (kg)")
    ax.set_title(f"{LABELS.get(name, name)}: estimated payload parameter")
    ax.grid(True, alpha=0.3)
    mark_payload_legend(ax, tr)
    save(fig, out_dir, f"{name}_rho_hat.png", written)


def longest(traces):
    """The trace that runs longest (one whose run fell stops early): its reference and
    payload are the scenario's."""
    return max(traces.values(), key=lambda tr: tr["t"].size)


def ends_early(tr, pw):
    """A note for a run whose trace stops before the window's end (it fell)."""
    t_last = float(tr["t"][-1]) if tr["t"].size else 0.0
    return f" (run ends at {t_last:g} s)" if t_last < pw.end else ""


def length_text(cm):
    return f"{cm / 100.0:.3g} m" if cm >= 100.0 else f"{cm:.2g} cm"


def compare_tracking_figure(traces, out_dir, written):
    first = longest(traces)
    with_payload = bool(changes(first, "payload"))
    fig, ax = new_figure(3 if with_payload else 2, (10, 7 if with_payload else 6),
                         [3, 3, 1] if with_payload else None)
    ax[1].plot(first["t"], first["x_ref"], "k--", lw=1, label="x_ref")
    for name, tr in traces.items():
        ax[0].plot(tr["t"], np.degrees(tr["theta_cog"]), **style(name, markers=False))
        ax[1].plot(tr["t"], tr["x"], **style(name, len(tr["t"])))
    ax[0].set_ylabel("θ_cog (deg)")
    ax[1].set_ylabel("position x (m)")
    for a in ax[:2]:
        a.grid(True, alpha=0.3)
        legend_outside(a)
    if with_payload:
        payload_panel(ax[2], first, np.arange(len(first["t"])))
        mark_payload(ax, first, ax[2])
    ax[-1].set_xlabel("time (s)")
    ax[-1].set_xlim(first["t"][0], first["t"][-1])
    ax[0].set_title("All controllers" + constant_payload_text(first))
    save(fig, out_dir, "compare_tracking.png", written)


def compare_payload_figure(traces, out_dir, written):
    first = longest(traces)
    windows = payload_windows(first)
    if not windows:
        return
    pw = windows[0]
    window = (pw.start, pw.end)
    ref = traces.get(REFERENCE_CONTROLLER)
    panels = 4 if ref is not None else 3
    fig, ax = new_figure(panels, (10, 8.5 if ref is not None else 6.5),
                         [3, 2, 2, 1] if ref is not None else [3, 2, 1])
    ex = {}
    for name, tr in traces.items():
        idx = in_window(tr["t"], window)
        ex[name] = (tr["t"][idx], 100.0 * (tr["x_ref"][idx] - tr["x"][idx]))
    # A run that runs away (a peak beyond 10 times the median peak) would squash the
    # others: the axis is scaled to the rest, and its line leaves the axis, named with
    # its peak.
    peaks = {name: float(np.max(np.abs(e))) if e.size else 0.0 for name, (_, e) in ex.items()}
    median = float(np.median(list(peaks.values())))
    near = [n for n, p in peaks.items() if median == 0.0 or p <= 10.0 * median]
    for name, (t, e) in ex.items():
        kw = style(name, t.size)
        kw["label"] += ends_early(traces[name], pw)
        if name not in near:
            kw["label"] += f": leaves the axis, peak {length_text(peaks[name])}"
        ax[0].plot(t, e, **kw)
    shown = [ex[n][1] for n in near if ex[n][1].size]
    if len(near) < len(ex) and shown:
        lo = min(float(np.min(e)) for e in shown)
        hi = max(float(np.max(e)) for e in shown)
        pad = 0.08 * max(hi - lo, 1e-6)
        ax[0].set_ylim(lo - pad, hi + pad)
    ax[0].axhline(0.0, color="k", lw=0.6)
    ax[0].set_ylabel("e_x = x_ref − x (cm)")
    k = 1
    if ref is not None:
        ref_label = LABELS.get(REFERENCE_CONTROLLER, REFERENCE_CONTROLLER)
        t_ref, e_ref = ex[REFERENCE_CONTROLLER]
        # Over the samples both runs have (a run that fell stops early).
        diffs = {}
        for name, (t, e) in ex.items():
            n = min(t.size, t_ref.size)
            if name != REFERENCE_CONTROLLER and n > 0:
                diffs[name] = (t[:n], e[:n] - e_ref[:n])
        peaks = {name: float(np.max(np.abs(d))) for name, (_, d) in diffs.items()}
        # The panel is scaled to the controllers near the reference (peak difference
        # within 10 times the smallest one): those that differ by much more are read in
        # the panel above, and named here with their peak difference.
        small = min([p for p in peaks.values() if p > 0.0], default=0.0)
        for name, (t, d) in diffs.items():
            if small > 0.0 and peaks[name] > 10.0 * small:
                kw = style(name, t.size)
                kw["label"] += f": off scale, peak {length_text(peaks[name])}"
                ax[1].plot([], [], **kw)
            else:
                kw = style(name, t.size)
                kw["label"] += ends_early(traces[name], pw)
                ax[1].plot(t, d, **kw)
        ax[1].axhline(0.0, color=style(REFERENCE_CONTROLLER)["color"], lw=1.0,
                      label=f"{ref_label} (zero)")
        ax[1].set_ylabel(f"e_x − e_x({ref_label})\n(cm)")
        k = 2
    for name, tr in traces.items():
        idx = in_window(tr["t"], window)
        kw = style(name, idx.size)
        kw["label"] += ends_early(tr, pw)
        ax[k].plot(tr["t"][idx], np.degrees(tr["theta_cog"][idx]), **kw)
    ax[k].set_ylabel("θ_cog (deg)")
    for a in ax[:-1]:
        a.grid(True, alpha=0.3)
        legend_outside(a)
    idx = in_window(first["t"], window)
    payload_panel(ax[-1], first, idx, window)
    mark_payload(ax, first, ax[-1], window)
    ax[-1].set_xlabel("time (s)")
    ax[-1].set_xlim(pw.start, pw.end)
    ax[0].set_title(f"Payload {pw.old:g} → {pw.new:g} kg at {pw.t_change:g} s: position "
                    f"error e_x, {window_text(pw)}")
    save(fig, out_dir, "compare_payload_step.png", written)


def read_model_error(path):
    """{model: (rho_kg, unstable_pole_rad_s, input_gain) arrays sorted by rho}."""
    rows = {}
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            rows.setdefault(r["model"], []).append(
                (float(r["rho_kg"]), float(r["unstable_pole_rad_s"]),
                 float(r["input_gain"])))
    return {m: tuple(np.array(c) for c in zip(*sorted(v))) for m, v in rows.items()}


def model_error_figure(study, out_dir, written):
    path = os.path.join(study, "model_error.csv")
    if not os.path.exists(path):
        return
    models = read_model_error(path)
    if not models:
        return
    rho_all = np.concatenate([v[0] for v in models.values()])
    fig, ax = new_figure(2, (9, 6))
    for i, (model, (rho, pole, gain)) in enumerate(models.items()):
        kw = {"color": COLORS[i % len(COLORS)], "ls": LINESTYLES[i % len(LINESTYLES)],
              "marker": MARKERS[i % len(MARKERS)], "mfc": "none", "lw": 1.2,
              "label": MODEL_LABELS.get(model, model)}
        for a, y in ((ax[0], pole), (ax[1], gain)):
            if rho.size == 1:  # One design point: the model the controller keeps for all ρ.
                a.plot([rho_all.min(), rho_all.max()], [y[0], y[0]],
                       **{**kw, "marker": None})
                a.plot(rho, y, ls="none", marker=kw["marker"], color=kw["color"],
                       mfc="none")
            else:
                a.plot(rho, y, **kw)
    ax[0].set_ylabel("unstable pole (rad/s)")
    # model_error.csv's input gain: C_θ A B, ∂θ̈_cog/∂τ_w at upright.
    ax[1].set_ylabel("input gain $\\partial\\ddot\\theta_{cog}/\\partial\\tau_w$\n"
                     "(rad/s² per N·m)")
    ax[1].set_xlabel("$\\rho = m_{n-1} + m_p$ (kg)")
    for a in ax:
        a.grid(True, alpha=0.3)
        legend_outside(a)
    ax[0].set_title("Design models against the plant's linearization over ρ")
    save(fig, out_dir, "model_error.png", written)


def comparison_figures(traces, out_dir, written):
    compare_tracking_figure(traces, out_dir, written)
    compare_payload_figure(traces, out_dir, written)


# The traces, read once in the parent; the figure jobs run in forked workers that share
# them (each job draws and writes its own files; the list of written files keeps the
# order of the jobs, whatever the number of workers).
TRACES = {}


def controller_figures(name):
    tr = TRACES[name]
    written = []
    tracking_figure(name, tr, OUT_DIR[0], written)
    for k, pw in enumerate(payload_windows(tr)):
        tracking_figure(name, tr, OUT_DIR[0], written, pw,
                        "_payload" if k == 0 else f"_payload_{k + 1}")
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


def main(argv=None):
    argv = sys.argv if argv is None else argv
    if len(argv) < 2 or any("=" not in a for a in argv[2:]):
        print(__doc__, file=sys.stderr)
        return 2
    study = argv[1]
    LABELS.clear()
    LABELS.update(a.split("=", 1) for a in argv[2:])
    with open(os.path.join(study, "metrics.json")) as f:
        metrics = json.load(f)
    OUT_DIR[0] = os.path.join(study, "figures")
    os.makedirs(OUT_DIR[0], exist_ok=True)
    TRACES.clear()
    STYLE_INDEX.clear()
    for name in metrics["controllers"]:
        path = os.path.join(study, "traces", name + ".csv")
        if os.path.exists(path):
            TRACES[name] = read_trace(path)
            STYLE_INDEX[name] = len(STYLE_INDEX)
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
    written = []
    model_error_figure(study, OUT_DIR[0], written)
    results.append(written)
    for written in results:
        for path in written:
            print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
