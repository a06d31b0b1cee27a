#!/usr/bin/env python3
"""MPC scaling figure: QP time against the horizon, per backend and formulation.

Usage: plot_scaling.py JSON PNG [--nu NU]
       plot_scaling.py JSON --table [--time | --update] [--nx NX] [--nu NU]

Reads the JSON of `ampc qp-bench --mpc-scaling --out JSON` and writes PNG: one panel
per nx (columns), median set-up + solve time (top row) and solve time per iteration
(bottom row) against the horizon p, log-log, one line per backend × formulation
(× ipm engine), for one nu (--nu, default the smallest in the file). Only solved runs
are drawn. Prints, per panel and line, the log-log slope of the time for p ≥ 20 (a
least-squares fit of log t against log p; about 1 for a method linear in p, 2–3 for
a dense condensed one). Prints the written file name.

With --table, prints instead a Markdown table of the median solve time per iteration
(µs) for nx = NX (default 16) and nu = NU (default 2): one row per backend ×
formulation (× engine), one column per p ("—" where it did not solve), and the slope
of the line for p ≥ 20 as above. With --time, the median set-up + solve time (ms) and
the iterations instead; with --update, the median model update + set-up + solve time
(ms): what one sample of an adaptive MPC costs when its model moved (the formulation's
MpcQpBuilder::Update, `model_update_time_s`, then a fresh solver's set-up and solve).
"""
import json
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def usage():
    print(__doc__, file=sys.stderr)
    return 2


def line_name(r):
    name = f"{r['backend']} / {r['formulation']}"
    return name + (f" / {r['engine']}" if r.get("engine") else "")


def slope(points):
    """Least-squares slope of log t against log p over the points with p >= 20."""
    pts = [(math.log(p), math.log(t)) for p, t in points if p >= 20 and t > 0]
    if len(pts) < 2:
        return None
    mx = sum(x for x, _ in pts) / len(pts)
    my = sum(y for _, y in pts) / len(pts)
    sxx = sum((x - mx) ** 2 for x, _ in pts)
    if sxx == 0:
        return None
    return sum((x - mx) * (y - my) for x, y in pts) / sxx


def parse_flags(args, allowed):
    flags = {}
    rest = []
    i = 0
    while i < len(args):
        a = args[i]
        if a in ("--table", "--update", "--time"):
            flags[a[2:]] = True
        elif a in allowed:
            if i + 1 >= len(args):
                raise ValueError(f"{a} needs a value")
            flags[a] = int(args[i + 1])
            i += 1
        elif a.startswith("--"):
            raise ValueError(f"unknown option {a}")
        else:
            rest.append(a)
        i += 1
    return flags, rest


def value(r, mode):
    """The table's quantity for record r (s), or None where it did not solve."""
    if not r or r["status"] != "solved":
        return None
    if mode == "update":
        if r.get("model_update_time_s") is None or r["time_s"] is None:
            return None
        return r["model_update_time_s"] + r["time_s"]
    key = "time_s" if mode == "time" else "time_per_iteration_s"
    return r[key]


def cell(r, mode, v):
    """The table cell of record r, v = value(r, mode) ("—" where it did not solve)."""
    if v is None:
        return "—"
    if mode == "update":
        return f"{1e3 * v:.3g}"
    if mode == "time":
        return f"{1e3 * v:.3g} ({r['iterations']})"
    return f"{1e6 * v:.1f}"


TITLES = {
    "iteration": "Median solve time per iteration (µs)",
    "time": "Median set-up + solve time (ms; iterations)",
    "update": "Median model update + set-up + solve time (ms)",
}


def table(results, nx, nu, mode):
    rows = [r for r in results if r["nx"] == nx and r["nu"] == nu]
    if not rows:
        print(f"no results for nx = {nx}, nu = {nu}", file=sys.stderr)
        return 2
    ps = sorted({r["p"] for r in rows})
    names = []
    for r in rows:
        if line_name(r) not in names:
            names.append(line_name(r))
    print(f"{TITLES[mode]}, nx = {nx}, nu = {nu}; slope: log-log fit for p ≥ 20:\n")
    print(
        "| backend / formulation | " + " | ".join(f"p = {p}" for p in ps) + " | slope |"
    )
    print("|---|" + "---:|" * (len(ps) + 1))
    for name in names:
        cells, points = [], []
        for p in ps:
            hit = [r for r in rows if line_name(r) == name and r["p"] == p]
            r = hit[0] if hit else None
            v = value(r, mode)
            cells.append(cell(r, mode, v))
            if v is not None:
                points.append((p, v))
        s = slope(points)
        cells.append(f"{s:.2f}" if s is not None else "—")
        print(f"| {name} | " + " | ".join(cells) + " |")
    return 0


def main(argv):
    try:
        flags, rest = parse_flags(argv[1:], {"--nu", "--nx"})
    except ValueError as e:
        print(f"plot_scaling.py: {e}", file=sys.stderr)
        return usage()
    if not rest:
        return usage()
    with open(rest[0]) as f:
        data = json.load(f)
    results = data.get("results", [])
    if not results:
        print(f"{rest[0]}: no results", file=sys.stderr)
        return 2
    if flags.get("table"):
        if len(rest) != 1:
            return usage()
        if flags.get("update") and flags.get("time"):
            return usage()
        mode = "iteration"
        if flags.get("update") or flags.get("time"):
            mode = "update" if flags.get("update") else "time"
        return table(results, flags.get("--nx", 16), flags.get("--nu", 2), mode)
    if len(rest) != 2 or "--nx" in flags or "update" in flags or "time" in flags:
        return usage()
    nu = flags.get("--nu", min(r["nu"] for r in results))
    rows = [r for r in results if r["nu"] == nu]
    if not rows:
        print(f"no results for nu = {nu}", file=sys.stderr)
        return 2
    nxs = sorted({r["nx"] for r in rows})
    names = []
    for r in rows:
        if line_name(r) not in names:
            names.append(line_name(r))
    fig, axes = plt.subplots(2, len(nxs), figsize=(4.2 * len(nxs), 7.0), squeeze=False)
    markers = "os^vD<>ph*x+"
    for col, nx in enumerate(nxs):
        top, bottom = axes[0][col], axes[1][col]
        for k, name in enumerate(names):
            pts = sorted(
                (r["p"], r["time_s"], r["time_per_iteration_s"])
                for r in rows
                if r["nx"] == nx and line_name(r) == name and r["status"] == "solved"
            )
            if not pts:
                continue
            m = markers[k % len(markers)]
            top.plot([p for p, _, _ in pts], [t for _, t, _ in pts], m + "-", label=name)
            per = [(p, t) for p, _, t in pts if t is not None]
            if per:
                bottom.plot([p for p, _ in per], [t for _, t in per], m + "-", label=name)
            s = slope([(p, t) for p, t, _ in pts])
            s_it = slope(per)
            print(
                f"nx {nx} nu {nu} {name}: slope {s:.2f}" if s is not None
                else f"nx {nx} nu {nu} {name}: slope n/a",
                end="",
            )
            print(f", per iteration {s_it:.2f}" if s_it is not None else "")
        for ax in (top, bottom):
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.grid(True, which="both", alpha=0.3)
            ax.set_xlabel("horizon p")
        top.set_title(f"nx = {nx}, nu = {nu}")
        top.set_ylabel("set-up + solve (s)")
        bottom.set_ylabel("solve time per iteration (s)")
    axes[0][0].legend(fontsize=7, loc="upper left")
    machine = data.get("machine", {})
    fig.suptitle(
        f"MPC scaling (mass chain) — {machine.get('cpu', '?')}, "
        f"{machine.get('cores', '?')} cores",
        fontsize=9,
    )
    fig.tight_layout()
    fig.savefig(rest[1], dpi=120)
    print(rest[1])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
