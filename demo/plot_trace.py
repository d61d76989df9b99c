#!/usr/bin/python3
"""Convergence plot of eucsbademo --trace files: the cost per measurement
and the gradient's max norm against the elapsed time, one line per file.

    demo/plot_trace.py OUT.svg|OUT.png TRACE.csv[=LABEL] ...

Needs matplotlib (Debian: python3-matplotlib, for /usr/bin/python3).
The CSV columns are described in docs/formats.md.
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")  # no display needed
import matplotlib.pyplot as plt  # noqa: E402


def read(path):
    rows = list(csv.DictReader(open(path, newline="")))
    if not rows:
        sys.exit(f"plot_trace.py: {path}: no rows")
    need = {"seconds", "cost_per_measurement", "grad_inf", "accepted"}
    if not need <= rows[0].keys():
        sys.exit(f"plot_trace.py: {path}: not an eucsbademo --trace file")
    return rows


def main(argv):
    if len(argv) < 3:
        sys.exit(__doc__)
    out = argv[1]
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
    for arg in argv[2:]:
        path, _, label = arg.partition("=")
        rows = read(path)
        t = [float(r["seconds"]) for r in rows]
        c = [float(r["cost_per_measurement"]) for r in rows]
        g = [max(float(r["grad_inf"]), 1e-300) for r in rows]
        line, = ax1.plot(t, c, marker=".", label=label or path)
        rej = [(ti, ci) for ti, ci, r in zip(t, c, rows)
               if r["iteration"] != "0" and r["accepted"] == "0"]
        if rej:
            ax1.plot(*zip(*rej), "x", color=line.get_color())
        ax2.plot(t, g, marker=".", color=line.get_color())
    ax1.set_yscale("log")
    ax1.set_ylabel("cost per measurement (px$^2$)")
    ax1.set_title("eucsbademo --trace (x: an iteration with no step accepted)")
    ax1.legend()
    ax1.grid(True, which="both", alpha=0.3)
    ax2.set_yscale("log")
    ax2.set_ylabel("$||J^T e||_\\infty$")
    ax2.set_xlabel("seconds since the adjustment began")
    ax2.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(out)


if __name__ == "__main__":
    main(sys.argv)
