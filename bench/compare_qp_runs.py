#!/usr/bin/env python3
"""Compare two `ampc qp-bench` JSON files problem by problem.

Usage:
    bench/compare_qp_runs.py BASE.json NEW.json [--solver ipm] [--tol EPS]
                             [--field time_s] [--list]

For one solver (default: the only one both files share) it prints:
- the problems solved in each file and the status changes between them;
- the solved problems whose objectives differ by more than tol*max(1, |f_base|)
  (tol: the files' own tolerance unless given);
- the ratios NEW/BASE of a time field (time_s, setup_time_s or solve_time_s) over the
  problems both solved: median, p10, p90 and the extremes;
- the iteration counts' median ratio over the same problems.
With --list every common solved problem is printed with both times and iterations.
"""

import argparse
import json
import math
import statistics
import sys


def load(path):
    with open(path, encoding="utf-8") as f:
        return json.load(f)


def records(report, solver):
    return {r["problem"]: r for r in report["results"] if r["solver"] == solver}


def solved(r):
    return r is not None and r["status"] == "solved"


def quantile(values, q):
    """Linear interpolation between the order statistics (numpy's default)."""
    v = sorted(values)
    if not v:
        return math.nan
    pos = q * (len(v) - 1)
    lo = math.floor(pos)
    hi = math.ceil(pos)
    return v[lo] + (v[hi] - v[lo]) * (pos - lo)


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("base")
    ap.add_argument("new")
    ap.add_argument("--solver", help="backend id (default: the only common one)")
    ap.add_argument("--tol", type=float, help="objective tolerance (default: the files')")
    ap.add_argument("--field", default="time_s",
                    choices=["time_s", "setup_time_s", "solve_time_s"])
    ap.add_argument("--list", action="store_true", help="print every common problem")
    a = ap.parse_args(argv)
    base, new = load(a.base), load(a.new)
    solvers = sorted({r["solver"] for r in base["results"]} &
                     {r["solver"] for r in new["results"]})
    solver = a.solver
    if solver is None:
        if len(solvers) != 1:
            sys.exit(f"compare_qp_runs: give --solver (common: {', '.join(solvers)})")
        solver = solvers[0]
    tol = a.tol if a.tol is not None else max(base.get("tolerance", 1e-6),
                                              new.get("tolerance", 1e-6))
    rb, rn = records(base, solver), records(new, solver)
    problems = sorted(set(rb) | set(rn))
    nb = sum(solved(rb.get(p)) for p in problems)
    nn = sum(solved(rn.get(p)) for p in problems)
    print(f"solver {solver}: {len(problems)} problems; solved base {nb}, new {nn}")

    changes = [(p, rb[p]["status"] if p in rb else "-", rn[p]["status"] if p in rn else "-")
               for p in problems
               if (rb.get(p) or {}).get("status") != (rn.get(p) or {}).get("status")]
    print(f"status changes: {len(changes)}")
    for p, sb, sn in changes:
        print(f"  {p}: {sb} -> {sn}")

    common = [p for p in problems if solved(rb.get(p)) and solved(rn.get(p))]
    moved = []
    for p in common:
        fb, fn = rb[p]["objective"], rn[p]["objective"]
        if abs(fn - fb) > tol * max(1.0, abs(fb)):
            moved.append((p, fb, fn))
    print(f"objectives apart by more than {tol:g}*max(1,|f|): {len(moved)}")
    for p, fb, fn in moved:
        print(f"  {p}: {fb:.10g} -> {fn:.10g}")

    ratios = []
    for p in common:
        tb, tn = rb[p][a.field], rn[p][a.field]
        if tb > 0 and tn > 0:
            ratios.append((tn / tb, p))
    if not ratios:
        print("no common solved problem with times")
        return 0
    rs = [r for r, _ in ratios]
    print(f"{a.field} ratio new/base over {len(rs)} problems both solved: "
          f"median {statistics.median(rs):.3f} (p10 {quantile(rs, 0.1):.3f}, "
          f"p90 {quantile(rs, 0.9):.3f}); geomean "
          f"{math.exp(statistics.fmean(math.log(r) for r in rs)):.3f}")
    ratios.sort()
    lo = ", ".join(f"{p} {r:.2f}" for r, p in ratios[:3])
    hi = ", ".join(f"{p} {r:.2f}" for r, p in ratios[-3:])
    print(f"  lowest: {lo}; highest: {hi}")
    tb = statistics.median(rb[p][a.field] for p in common)
    tn = statistics.median(rn[p][a.field] for p in common)
    print(f"  medians of {a.field} over them: base {tb * 1e6:.1f} us, new {tn * 1e6:.1f} us")
    its = [rn[p]["iterations"] / rb[p]["iterations"] for p in common
           if rb[p]["iterations"] > 0]
    if its:
        print(f"iterations new/base: median {statistics.median(its):.3f}, "
              f"total {sum(rn[p]['iterations'] for p in common)} vs "
              f"{sum(rb[p]['iterations'] for p in common)}")
    if a.list:
        for p in common:
            b, n = rb[p], rn[p]
            print(f"  {p:12s} {b[a.field] * 1e3:10.3f} ms {n[a.field] * 1e3:10.3f} ms "
                  f"{n[a.field] / b[a.field]:6.3f}  it {b['iterations']:4d} "
                  f"{n['iterations']:4d}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
