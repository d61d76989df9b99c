#!/usr/bin/python3
"""Time to within a fraction of the best cost, from --trace files of
eucsbademo and ceres_compare (tests/bench/converge.sh, issue 15).

    converge_report.py [--within F[,F2...]] [--best-its N] [--title T]
                       [--plot OUT.svg|png] [--cpu-axis]
                       TRACE.csv[=NAME] ...

For each trace, the best cost reached so far (the start and the accepted
steps only: Ceres' rows of rejected steps carry the rejected candidate's
cost) against the seconds since the adjustment began.  The best cost over
all traces (over their first N iterations with --best-its N, so that a
longer run can show when it gets there) sets the threshold (1 + F) * best
(one table per F; the plot shows the first); the table gives, per trace,
the time, iteration and linear systems to reach it, its final cost, the
wall/CPU time and peak RSS of its process (NAME.rusage beside the trace,
from sba_bench_rusage, when there), and the ratio of each trace's time to
that of the fastest trace whose name starts with "ceres", in wall time
and scaled by each process's CPU / wall time (a loaded machine stretches
the wall times).  A trace that never reached the threshold shows "> T"
(its last row's time).  --cpu-axis plots the times scaled by CPU / wall
too.
"""
import csv
import os
import sys


def load(path):
    rows = list(csv.DictReader(open(path, newline="")))
    if not rows or "cost_per_measurement" not in rows[0]:
        sys.exit(f"converge_report.py: {path}: not a --trace file")
    t, best, its, solves, cur, nls = [], [], [], [], float("inf"), 0
    for r in rows:
        nls += int(r["solves"] or 0)
        if r["iteration"] == "0" or r["accepted"] == "1":
            cur = min(cur, float(r["cost_per_measurement"]))
        t.append(float(r["seconds"]))
        best.append(cur)
        its.append(int(r["iteration"]))
        solves.append(nls)
    return t, best, its, solves


def rusage(path):
    try:
        wall, cpu, rss, status = open(path).read().split()[:4]
        return float(wall), float(cpu), int(rss) / 1024.0, int(status)
    except (OSError, ValueError):
        return None


def main(argv):
    withins, title, plot, args, best_its = [0.01], "", None, [], None
    cpu_axis = "--cpu-axis" in argv
    argv = [a for a in argv if a != "--cpu-axis"]
    i = 1
    while i < len(argv):
        if (argv[i] in ("--within", "--title", "--plot", "--best-its")
                and i + 1 < len(argv)):
            if argv[i] == "--within":
                withins = [float(w) for w in argv[i + 1].split(",")]
            elif argv[i] == "--best-its":
                best_its = int(argv[i + 1])
            elif argv[i] == "--title":
                title = argv[i + 1]
            else:
                plot = argv[i + 1]
            i += 2
        else:
            args.append(argv[i])
            i += 1
    if not args:
        sys.exit(__doc__)
    runs = []
    for a in args:
        path, _, name = a.partition("=")
        if not os.path.exists(path):
            print(f"({name or path}: no trace, left out)")
            continue
        runs.append((name or os.path.basename(path), path, load(path)))
    if not runs:
        sys.exit("converge_report.py: no traces")
    best = min(min(v for v, k in zip(r[2][1], r[2][2])
                   if best_its is None or k <= best_its) for r in runs)
    for within in withins:
        thr = (1.0 + within) * best
        reach, frac = {}, {}
        for name, path, (t, b, its, nls) in runs:
            k = next((k for k, v in enumerate(b) if v <= thr), None)
            reach[name] = (t[k], its[k], nls[k]) if k is not None else None
            ru = rusage(os.path.splitext(path)[0] + ".rusage")
            # on a loaded machine the wall times stretch; the process's CPU
            # over its wall time scales them back (assuming a steady load)
            frac[name] = min(1.0, ru[1] / ru[0]) if ru and ru[0] > 0 else 1.0
        ceres = [(reach[n][0], reach[n][0] * frac[n]) for n, _, _ in runs
                 if n.startswith("ceres") and reach[n]]
        cbest = min(ceres, default=None)
        clast = max(((r[2][0][-1], r[2][0][-1] * frac[r[0]]) for r in runs
                     if r[0].startswith("ceres")), default=None)
        print(f"\n{title}: best cost per measurement {best:.6g}"
              + (f" (in {best_its} iterations)" if best_its else "")
              + f", threshold {thr:.6g} (+{100 * within:g} %)\n")
        print("| run | time to threshold | iterations / lin. systems to it | "
              "final cost (iterations, time) | process wall / CPU, peak RSS | "
              "ratio to the best Ceres |")
        print("|---|---|---|---|---|---|")
        for name, path, (t, b, its, nls) in runs:
            r = reach[name]
            ru = rusage(os.path.splitext(path)[0] + ".rusage")
            rus = (f"{ru[0]:.1f} / {ru[1]:.1f} s, {ru[2]:.0f} MiB"
                   + ("" if ru[3] == 0 else f" (status {ru[3]})")) if ru else "-"
            if r and cbest:
                ratio = (f"{r[0] / cbest[0]:.2f} (CPU-scaled "
                         f"{r[0] * frac[name] / cbest[1]:.2f})")
            elif r and clast:
                ratio = (f"< {r[0] / clast[0]:.2f} (CPU-scaled < "
                         f"{r[0] * frac[name] / clast[1]:.2f}; no Ceres run "
                         "reached it)")
            else:
                ratio = "-"
            print(f"| {name} | " + (f"{r[0]:.1f} s" if r else f"> {t[-1]:.1f} s")
                  + " | " + (f"{r[1]} / {r[2]}" if r else "-")
                  + f" | {b[-1]:.6g} ({its[-1]}, {t[-1]:.1f} s) | {rus} | {ratio} |")
    within = withins[0]
    thr = (1.0 + within) * best
    if plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(7, 4.5))
        for name, path, (t, b, its, nls) in runs:
            f = frac[name] if cpu_axis else 1.0
            ax.plot([x * f for x in t], b, label=name, drawstyle="steps-post")
        ax.axhline(thr, color="gray", linestyle=":",
                   label=f"best + {100 * within:g} %")
        ax.set_yscale("log")
        ax.set_ylim(best / 1.003, best * 1.15)
        ax.set_xlabel("seconds since the adjustment began (one thread)"
                      + (", x CPU / wall of the run" if cpu_axis else ""))
        ax.set_ylabel("best cost per measurement so far")
        ax.set_title(title)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
        fig.tight_layout()
        fig.savefig(plot)
        print(f"\nplot: {plot}")


if __name__ == "__main__":
    main(sys.argv)
