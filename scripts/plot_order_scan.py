#!/usr/bin/env python3
"""Order selection figure of a black-box identification: fit and residuals per order.

Usage: plot_order_scan.py CSV PNG

Reads the order scan `ampc identify --model blackbox --order-scan N --order-scan-csv CSV`
writes (order, parameters, fit_percent, residual_rms, held_out_one_step_fit,
held_out_k_step_fit, held_out_residual_rms, lags_outside, k_steps) and writes PNG: on
the left the one-step fit on the fitted data and the one-step and k-step fit on the
held-out data against the order; on the right the one-step residual RMS (fitted and
held-out) and the number of residual autocorrelation lags outside the whiteness bound.
Prints the written file name.
"""
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

FLOOR = 0.0  # lowest fit % drawn to scale


def main(argv):
    if len(argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    with open(argv[1], newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        print(f"{argv[1]}: no rows", file=sys.stderr)
        return 2
    order = [int(r["order"]) for r in rows]
    col = {k: [float(r[k]) for r in rows] for k in rows[0] if k != "order"}
    k_steps = int(col["k_steps"][0])
    fig, (left, right) = plt.subplots(1, 2, figsize=(9.5, 3.4))
    left.plot(order, col["fit_percent"], "o-", label="fitted data, one-step")
    left.plot(order, col["held_out_one_step_fit"], "s-", label="held out, one-step")
    left.plot(order, col["held_out_k_step_fit"], "^-", label=f"held out, {k_steps}-step")
    # A collapsed order (fit far below zero) would flatten the rest: the axis stops at
    # FLOOR and such points are drawn on it with their value written beside.
    fits = col["fit_percent"] + col["held_out_one_step_fit"] + col["held_out_k_step_fit"]
    low = min(fits)
    bottom = max(low, FLOOR) - 5.0
    left.set_ylim(bottom, 102.0)
    for i, key in enumerate(("fit_percent", "held_out_one_step_fit",
                             "held_out_k_step_fit")):
        for o, v in zip(order, col[key]):
            if v < bottom:
                left.annotate(f"{v:.0f} %", (o, bottom), textcoords="offset points",
                              xytext=(-40, 6 + 10 * i), fontsize=7)
                left.plot([o], [bottom], "v", color="k", markersize=5)
    left.set_xlabel("model order")
    left.set_ylabel("fit (NRMSE) %")
    left.set_xticks(order)
    left.grid(True, alpha=0.3)
    left.legend(fontsize=8)
    right.plot(order, col["residual_rms"], "o-", label="fitted data")
    right.plot(order, col["held_out_residual_rms"], "s-", label="held out")
    right.set_xlabel("model order")
    right.set_ylabel("one-step residual RMS")
    right.set_yscale("log")
    right.set_xticks(order)
    right.grid(True, alpha=0.3)
    lags = right.twinx()
    lags.bar(order, col["lags_outside"], width=0.3, alpha=0.25, color="gray",
             label="lags outside whiteness bound")
    lags.set_ylabel("autocorrelation lags outside bound")
    h1, l1 = right.get_legend_handles_labels()
    h2, l2 = lags.get_legend_handles_labels()
    right.legend(h1 + h2, l1 + l2, fontsize=8)
    fig.suptitle("Black-box order selection")
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(argv[2])), exist_ok=True)
    fig.savefig(argv[2], dpi=110)
    print(argv[2])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
